//! [`Real`]: the arithmetic that `f64` and every lane type share, so that a computation is
//! written once and runs in the scalar walker and in every packet kernel. With `f64`
//! lanes it computes bit for bit what it computes in `f64`: every operation here rounds
//! the same way in both (IEEE addition, multiplication, division and square root; the
//! same minimum and maximum on ties and NaN; a multiply-add fused in both or in neither).

use super::Table;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// A number type the families compute in: `f64` (one ray) or a lane type (one ray per
/// lane). Comparisons give a [`Real::Mask`]: `bool` for `f64`, a lane mask for lanes.
/// Bins and ring positions are held as whole numbers of this type.
pub(crate) trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// The result of a comparison, per lane.
    type Mask: Copy
        + BitAnd<Output = Self::Mask>
        + BitOr<Output = Self::Mask>
        + Not<Output = Self::Mask>;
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
    /// Whether `mask` holds in any lane.
    fn any(mask: Self::Mask) -> bool;
    /// The mask that holds in every lane.
    fn all_lanes() -> Self::Mask;
    /// `table[idx]` (`idx` a whole number; any other value, such as an unused lane's,
    /// reads some entry of the table, never out of bounds).
    fn lookup(table: &Table, idx: Self) -> Self;
}

impl Real for f64 {
    type Mask = bool;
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
    fn any(mask: bool) -> bool {
        mask
    }
    #[inline(always)]
    fn all_lanes() -> bool {
        true
    }
    #[inline(always)]
    fn lookup(table: &Table, idx: Self) -> Self {
        // Float-to-integer casts saturate: negative and NaN read entry 0.
        table[(idx as usize).min(table.len() - 1)]
    }
}

impl Table {
    /// `self[idx]` for a whole number `idx` in `f64` or in lanes ([`Real::lookup`]).
    #[inline(always)]
    pub fn at<R: Real>(&self, idx: R) -> R {
        R::lookup(self, idx)
    }
}
