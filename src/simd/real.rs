//! [`Real`]: the arithmetic that `f64` and every lane type share, so that a computation is
//! written once and runs in the scalar walker and in every packet kernel. With `f64`
//! lanes it computes bit for bit what it computes in `f64`: every operation here rounds
//! the same way in both (IEEE addition, multiplication, division and square root; the
//! same minimum and maximum on ties and NaN; a multiply-add fused in both or in neither).

use super::Table;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// A number type the families compute in: `f64` (one ray) or a lane type (one ray per
/// lane). Comparisons give a [`Real::Mask`]: `bool` for `f64`, a lane mask for lanes.
/// Bins and ring positions are its [`Real::Int`]: `i32` for `f64`, whole numbers in the
/// lanes themselves for lanes (so that indices and times share the lanes' registers).
pub(crate) trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// Number of lanes (1 for `f64`).
    const WIDTH: usize;
    /// Whether the numbers are `f64` (else `f32`).
    const DOUBLE: bool;
    /// The result of a comparison, per lane.
    type Mask: Copy
        + BitAnd<Output = Self::Mask>
        + BitOr<Output = Self::Mask>
        + Not<Output = Self::Mask>;
    /// Whole numbers (bins, ring positions) of the same lanes.
    type Int: Int<Real = Self>;
    /// `x` (in every lane; rounded to the lane precision).
    fn splat(x: f64) -> Self;
    /// Square root.
    fn sqrt(self) -> Self;
    /// `self * a + b`, fused (one rounding) where the build has FMA, else two roundings.
    fn mul_add(self, a: Self, b: Self) -> Self;
    /// Largest whole number not above `self`.
    fn floor(self) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
    /// The magnitude of `self` with the sign bit of `sign`.
    fn copysign(self, sign: Self) -> Self;
    /// x86's minimum: `self < other ? self : other`, so `other` on a tie (of `0.0` and
    /// `-0.0`, say) or where either is NaN.
    fn min(self, other: Self) -> Self;
    /// x86's maximum: `self > other ? self : other`.
    fn max(self, other: Self) -> Self;
    /// `self < other`.
    fn lt(self, other: Self) -> Self::Mask;
    /// `self <= other`.
    fn le(self, other: Self) -> Self::Mask;
    /// `self == other`.
    fn eq(self, other: Self) -> Self::Mask;
    /// Finite (neither infinite nor NaN).
    fn is_finite(self) -> Self::Mask;
    /// `if_true` where `mask` holds, `if_false` elsewhere.
    fn select(mask: Self::Mask, if_true: Self, if_false: Self) -> Self;
    /// [`Real::select`] of masks.
    fn select_mask(mask: Self::Mask, if_true: Self::Mask, if_false: Self::Mask) -> Self::Mask;
    /// Whether `mask` holds in any lane.
    fn any(mask: Self::Mask) -> bool;
    /// Whether `mask` holds in every lane.
    fn all(mask: Self::Mask) -> bool;
    /// The mask that holds in every lane.
    fn all_lanes() -> Self::Mask;
    /// `self`, a whole number, as an [`Int`].
    fn to_int(self) -> Self::Int;
    /// `table[idx]` (an index outside the table, such as an unused lane's, reads some
    /// entry of the table, never out of bounds).
    fn lookup(table: &Table, idx: Self::Int) -> Self;
    /// `(table[2 idx], table[2 idx + 1])`, a pair of an interleaved table (as
    /// [`Real::lookup`] outside it).
    fn lookup_pair(table: &Table, idx: Self::Int) -> (Self, Self);
    /// `f` of every lane (lane by lane: for the rare cases, such as `atan2` or a
    /// remainder, that lanes have no instruction for).
    fn per_lane(self, f: impl Fn(f64) -> f64) -> Self;
    /// `2^n` for lanes holding whole numbers `n` of the normal range (`-1022..=1023`,
    /// `-126..=127` in `f32`), exactly, from the bits.
    fn exp2_whole(self) -> Self;
    /// `f(self, other)` of every lane, lane by lane.
    fn per_lane2(self, other: Self, f: impl Fn(f64, f64) -> f64) -> Self;
    /// The bin of `x` among the sorted `edges` by binary search, in the lanes of `live`
    /// (others unspecified): the largest `j` with `edges[j] <= x`, `-1` below the first
    /// edge (and for NaN), `edges.len() - 1` at or above the last.
    fn search(edges: &[f64], x: Self, live: Self::Mask) -> Self::Int;
}

/// The mask type of an [`Int`].
pub(crate) type MaskOf<I> = <<I as Int>::Real as Real>::Mask;

/// Whole numbers (bins, ring positions, edge numbers) of a [`Real`]: `i32` for `f64`, the
/// lane type itself for lanes. Comparisons give the [`Real`]'s masks.
pub(crate) trait Int:
    Copy + Add<Output = Self> + Sub<Output = Self> + Neg<Output = Self>
{
    /// The numbers of the same lanes.
    type Real: Real<Int = Self>;
    /// `i` (in every lane).
    fn splat(i: i32) -> Self;
    /// `self < other`.
    fn lt(self, other: Self) -> MaskOf<Self>;
    /// `self == other`.
    fn eq(self, other: Self) -> MaskOf<Self>;
    /// `if_true` where `mask` holds, `if_false` elsewhere.
    fn select(mask: MaskOf<Self>, if_true: Self, if_false: Self) -> Self;
    /// `self`, or `lo` where that is larger (or `self` is not a number, in unused lanes).
    fn at_least(self, lo: Self) -> Self;
    /// `self`, or `hi` where that is smaller.
    fn at_most(self, hi: Self) -> Self;
    /// `floor((self + other) / 2)`, for `self` and `other` not negative.
    fn midpoint(self, other: Self) -> Self;
    /// The same whole number as a [`Real`].
    fn to_real(self) -> Self::Real;
    /// `table[idx]` (as [`Real::lookup`]).
    fn lookup(table: &IntTable, idx: Self) -> Self;
}

/// A table of whole numbers, for [`Int::lookup`]: as `i32` for `f64`, as numbers (a
/// [`Table`]) for lanes.
#[derive(Clone, Debug)]
pub(crate) struct IntTable {
    ints: Vec<i32>,
    reals: Table,
}

impl IntTable {
    /// The table of `values`.
    pub fn new(values: Vec<i32>) -> Self {
        IntTable {
            reals: Table::new(values.iter().map(|&v| v as f64).collect()),
            ints: values,
        }
    }

    /// `self[idx]` in `i32` or in lanes.
    #[inline(always)]
    pub fn at<I: Int>(&self, idx: I) -> I {
        I::lookup(self, idx)
    }

    /// The values as numbers, for lanes.
    #[inline(always)]
    pub fn reals(&self) -> &Table {
        &self.reals
    }
}

/// [`Real::search`] of one value.
#[inline]
pub(crate) fn search(edges: &[f64], x: f64) -> i32 {
    edges.partition_point(|&e| e <= x) as i32 - 1
}

/// `i` clamped into a table of `len` entries (a negative `i` to the last).
#[inline(always)]
fn clamped(i: i32, len: usize) -> usize {
    (i as u32 as usize).min(len - 1)
}

impl Int for i32 {
    type Real = f64;
    #[inline(always)]
    fn splat(i: i32) -> Self {
        i
    }
    #[inline(always)]
    fn lt(self, other: Self) -> bool {
        self < other
    }
    #[inline(always)]
    fn eq(self, other: Self) -> bool {
        self == other
    }
    #[inline(always)]
    fn select(mask: bool, if_true: Self, if_false: Self) -> Self {
        if mask { if_true } else { if_false }
    }
    #[inline(always)]
    fn at_least(self, lo: Self) -> Self {
        Ord::max(self, lo)
    }
    #[inline(always)]
    fn at_most(self, hi: Self) -> Self {
        Ord::min(self, hi)
    }
    #[inline(always)]
    fn midpoint(self, other: Self) -> Self {
        (self + other) / 2
    }
    #[inline(always)]
    fn to_real(self) -> f64 {
        self as f64
    }
    #[inline(always)]
    fn lookup(table: &IntTable, idx: Self) -> Self {
        table.ints[clamped(idx, table.ints.len())]
    }
}

impl Real for f64 {
    const WIDTH: usize = 1;
    const DOUBLE: bool = true;
    type Mask = bool;
    type Int = i32;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        // Without FMA `f64::mul_add` is a slow library call; lanes are unfused there too.
        if cfg!(target_feature = "fma") {
            f64::mul_add(self, a, b)
        } else {
            self * a + b
        }
    }
    #[inline(always)]
    fn floor(self) -> Self {
        f64::floor(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        f64::copysign(self, sign)
    }
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        if self < other { self } else { other }
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        if self > other { self } else { other }
    }
    #[inline(always)]
    fn lt(self, other: Self) -> bool {
        self < other
    }
    #[inline(always)]
    fn le(self, other: Self) -> bool {
        self <= other
    }
    #[inline(always)]
    fn eq(self, other: Self) -> bool {
        self == other
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
    #[inline(always)]
    fn select(mask: bool, if_true: Self, if_false: Self) -> Self {
        if mask { if_true } else { if_false }
    }
    #[inline(always)]
    fn select_mask(mask: bool, if_true: bool, if_false: bool) -> bool {
        if mask { if_true } else { if_false }
    }
    #[inline(always)]
    fn any(mask: bool) -> bool {
        mask
    }
    #[inline(always)]
    fn all(mask: bool) -> bool {
        mask
    }
    #[inline(always)]
    fn all_lanes() -> bool {
        true
    }
    #[inline(always)]
    fn to_int(self) -> i32 {
        self as i32
    }
    #[inline(always)]
    fn lookup(table: &Table, idx: i32) -> Self {
        table[clamped(idx, table.len())]
    }
    #[inline(always)]
    fn lookup_pair(table: &Table, idx: i32) -> (Self, Self) {
        let i = clamped(idx, table.len() / 2) * 2;
        (table[i], table[i + 1])
    }
    #[inline(always)]
    fn exp2_whole(self) -> Self {
        f64::from_bits(((self as i64 + 1023) as u64) << 52)
    }
    #[inline(always)]
    fn per_lane(self, f: impl Fn(f64) -> f64) -> Self {
        f(self)
    }
    #[inline(always)]
    fn per_lane2(self, other: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        f(self, other)
    }
    #[inline(always)]
    fn search(edges: &[f64], x: Self, _live: bool) -> i32 {
        search(edges, x)
    }
}

impl Table {
    /// `self[idx]` in `f64` or in lanes ([`Real::lookup`]).
    #[inline(always)]
    pub fn at<I: Int>(&self, idx: I) -> I::Real {
        I::Real::lookup(self, idx)
    }

    /// Pair `idx` of an interleaved table ([`Real::lookup_pair`]).
    #[inline(always)]
    pub fn pair_at<I: Int>(&self, idx: I) -> (I::Real, I::Real) {
        I::Real::lookup_pair(self, idx)
    }
}
