//! The lane types a packet kernel can run on: a trait over `wide`'s `f64x4`,
//! `f32x8` (available everywhere), `f64x8` and `f32x16` (one register with AVX-512, two
//! halves elsewhere).
//!
//! A mask is a vector of the same type whose lanes are all ones (true) or all zeros.

use super::Table;
use super::gather::{
    gather_f32_as_f64x4, gather_f32_as_f64x8, gather_f32x8, gather_f32x16, gather_f64x4,
    gather_f64x8, gather_where_f32x16, gather_where_f64x8, lane_by_lane,
};
use super::real::{Int, IntTable, Real, search};
use std::ops::{BitAnd, BitOr, Not};
use wide::{f32x8, f32x16, f64x4, f64x8};

/// The `f64` lanes of one vector register in this build: 8 with AVX-512, else 4.
#[cfg(target_feature = "avx512f")]
pub(crate) type RegisterF64 = f64x8;
/// The `f64` lanes of one vector register in this build: 8 with AVX-512, else 4.
#[cfg(not(target_feature = "avx512f"))]
pub(crate) type RegisterF64 = f64x4;
/// The `f32` lanes of one vector register in this build: 16 with AVX-512, else 8.
#[cfg(target_feature = "avx512f")]
pub(crate) type RegisterF32 = f32x16;
/// The `f32` lanes of one vector register in this build: 16 with AVX-512, else 8.
#[cfg(not(target_feature = "avx512f"))]
pub(crate) type RegisterF32 = f32x8;

/// Largest lane count of any lane type.
pub(crate) const MAX_LANES: usize = 16;

/// A vector of `WIDTH` floating-point lanes: a [`Real`] whose masks are vectors of the
/// same type, plus what only lanes have (width, loads and stores, gathers, bit masks).
pub(crate) trait Lanes:
    Real<Mask = Self>
    + Send
    + Sync
    + 'static
    + BitAnd<Output = Self>
    + BitOr<Output = Self>
    + Not<Output = Self>
{
    /// Lanes from the first `WIDTH` values of `x` (rounded to the lane precision).
    fn load(x: &[f64]) -> Self;
    /// A lane's number type (`f64` or `f32`).
    type Scalar: Copy + Default + Send + Sync + 'static + std::ops::Neg<Output = Self::Scalar>;
    /// `x` rounded to a lane's number type.
    fn scalar(x: f64) -> Self::Scalar;
    /// `table[idx]` for every lane (indices clamped into the table, as [`Real::lookup`]).
    fn gather(table: &[Self::Scalar], idx: Self) -> Self;
    /// `table[idx]` in the lanes set in `mask`, `src` in the others.
    #[inline(always)]
    fn gather_where(table: &[Self::Scalar], idx: Self, mask: Self, src: Self) -> Self {
        Self::select(mask, Self::gather(table, idx), src)
    }
    /// `table[idx]` from an `f32` table, for every lane.
    fn gather_f32(table: &[f32], idx: Self) -> Self;
    /// `table[idx]` from an `f64` table, for every lane.
    fn gather_f64(table: &[f64], idx: Self) -> Self;
    /// Writes the lanes to the first `WIDTH` values of `out`.
    fn store(self, out: &mut [f64]);
    /// Writes the lanes, whole numbers within `i32`, to the first `WIDTH` values of `out`.
    fn store_ints(self, out: &mut [i32]);
    /// Bit `i` set where lane `i` of `mask` is set.
    fn bits(mask: Self) -> u32;
    /// The mask with lane `i` set where bit `i` of `bits` is.
    fn mask(bits: u32) -> Self;
    /// Writes the lanes set in `mask` to the first `WIDTH` values of `out`, leaving the
    /// others as they are.
    #[inline(always)]
    fn store_where(self, mask: Self, out: &mut [f64]) {
        Self::select(mask, self, Self::load(out)).store(out);
    }
    /// Lane `i`'s value.
    #[inline]
    fn lane(self, i: usize) -> f64 {
        let mut a = [0.0; MAX_LANES];
        self.store(&mut a);
        a[i]
    }
    /// Whether lane `i` of the mask `self` is set.
    #[inline]
    fn lane_set(self, i: usize) -> bool {
        Self::bits(self) & (1 << i) != 0
    }
}

macro_rules! impl_lanes {
    ($t:ty, $s:ty, $i:ty, $is:ty, $w:expr, $double:expr, $g64:expr, $g32:expr, $own:expr, $own_where:expr) => {
        impl Real for $t {
            const WIDTH: usize = $w;
            const DOUBLE: bool = $double;
            type Mask = Self;
            type Int = Self;
            #[inline(always)]
            fn splat(x: f64) -> Self {
                <$t>::splat(x as $s)
            }
            #[inline(always)]
            fn sqrt(self) -> Self {
                <$t>::sqrt(self)
            }
            #[inline(always)]
            fn mul_add(self, a: Self, b: Self) -> Self {
                <$t>::mul_add(self, a, b)
            }
            #[inline(always)]
            fn floor(self) -> Self {
                <$t>::floor(self)
            }
            #[inline(always)]
            fn abs(self) -> Self {
                <$t>::abs(self)
            }
            #[inline(always)]
            fn copysign(self, sign: Self) -> Self {
                <$t>::abs(self) | (sign & <$t>::splat(-0.0))
            }
            #[inline(always)]
            fn is_finite(self) -> Self {
                <$t>::is_finite(self)
            }
            #[inline(always)]
            fn min(self, other: Self) -> Self {
                <$t>::fast_min(self, other)
            }
            #[inline(always)]
            fn max(self, other: Self) -> Self {
                <$t>::fast_max(self, other)
            }
            #[inline(always)]
            fn lt(self, other: Self) -> Self {
                self.simd_lt(other)
            }
            #[inline(always)]
            fn le(self, other: Self) -> Self {
                self.simd_le(other)
            }
            #[inline(always)]
            fn eq(self, other: Self) -> Self {
                self.simd_eq(other)
            }
            #[inline(always)]
            fn select(mask: Self, if_true: Self, if_false: Self) -> Self {
                wide::Select::select(mask, if_true, if_false)
            }
            #[inline(always)]
            fn select_mask(mask: Self, if_true: Self, if_false: Self) -> Self {
                <Self as Real>::select(mask, if_true, if_false)
            }
            #[inline(always)]
            fn any(mask: Self) -> bool {
                mask.to_bitmask() != 0
            }
            #[inline(always)]
            fn all(mask: Self) -> bool {
                mask.to_bitmask() as u32 == (1u32 << $w) - 1
            }
            #[inline(always)]
            fn all_lanes() -> Self {
                <$t>::splat(0.0).simd_eq(<$t>::splat(0.0))
            }
            #[inline(always)]
            fn to_int(self) -> Self {
                self
            }
            #[inline(always)]
            fn lookup(table: &Table, idx: Self) -> Self {
                if $double {
                    $g64(table.f64s(), idx)
                } else {
                    $g32(table.f32s(), idx)
                }
            }
            #[inline(always)]
            fn lookup_pair(table: &Table, idx: Self) -> (Self, Self) {
                let i = idx + idx;
                (<Self as Real>::lookup(table, i), <Self as Real>::lookup(table, i + <$t>::splat(1.0)))
            }
            #[inline(always)]
            fn per_lane(self, f: impl Fn(f64) -> f64) -> Self {
                <$t>::new(self.to_array().map(|x| f(x as f64) as $s))
            }
            #[inline(always)]
            fn exp2_whole(self) -> Self {
                // Adding 2^52 + 1023 (2^23 + 127 in f32) leaves n + 1023 in the low bits
                // of the mantissa; shifted to the exponent's place, they are 2^n.
                let (bias, shift) = if $double {
                    (4503599627370496.0 + 1023.0, 52)
                } else {
                    (8388608.0 + 127.0, 23)
                };
                let biased: $i = bytemuck::cast(self + <$t>::splat(bias as $s));
                bytemuck::cast(biased << shift)
            }
            #[inline(always)]
            fn per_lane2(self, other: Self, f: impl Fn(f64, f64) -> f64) -> Self {
                let (a, b) = (self.to_array(), other.to_array());
                <$t>::new(std::array::from_fn(|k| f(a[k] as f64, b[k] as f64) as $s))
            }
            #[inline(always)]
            fn search(edges: &[f64], x: Self, live: Self) -> Self {
                // One lane at a time (a binary search's loads depend on each other).
                let (x, mut bins) = (x.to_array(), [0.0 as $s; $w]);
                for j in lanes_of(live.to_bitmask() as u32) {
                    bins[j] = search(edges, x[j] as f64) as $s;
                }
                <$t>::new(bins)
            }
        }
        // Whole numbers in lanes are the lanes' own numbers.
        impl Int for $t {
            type Real = Self;
            #[inline(always)]
            fn splat(i: i32) -> Self {
                <$t>::splat(i as $s)
            }
            #[inline(always)]
            fn lt(self, other: Self) -> Self {
                <Self as Real>::lt(self, other)
            }
            #[inline(always)]
            fn eq(self, other: Self) -> Self {
                <Self as Real>::eq(self, other)
            }
            #[inline(always)]
            fn select(mask: Self, if_true: Self, if_false: Self) -> Self {
                <Self as Real>::select(mask, if_true, if_false)
            }
            #[inline(always)]
            fn at_least(self, lo: Self) -> Self {
                <Self as Real>::max(self, lo)
            }
            #[inline(always)]
            fn at_most(self, hi: Self) -> Self {
                <Self as Real>::min(self, hi)
            }
            #[inline(always)]
            fn midpoint(self, other: Self) -> Self {
                ((self + other) * <$t>::splat(0.5)).floor()
            }
            #[inline(always)]
            fn to_real(self) -> Self {
                self
            }
            #[inline(always)]
            fn lookup(table: &IntTable, idx: Self) -> Self {
                <$t as Real>::lookup(table.reals(), idx)
            }
        }
        impl Lanes for $t {
            type Scalar = $s;
            #[inline(always)]
            fn scalar(x: f64) -> $s {
                x as $s
            }
            #[inline(always)]
            fn gather(table: &[$s], idx: Self) -> Self {
                $own(table, idx)
            }
            #[inline(always)]
            fn gather_where(table: &[$s], idx: Self, mask: Self, src: Self) -> Self {
                $own_where(table, idx, mask, src)
            }
            #[inline(always)]
            fn gather_f32(table: &[f32], idx: Self) -> Self {
                $g32(table, idx)
            }
            #[inline(always)]
            fn gather_f64(table: &[f64], idx: Self) -> Self {
                $g64(table, idx)
            }
            #[inline(always)]
            fn load(x: &[f64]) -> Self {
                let mut a = [0.0 as $s; $w];
                for (d, s) in a.iter_mut().zip(&x[..$w]) {
                    *d = *s as $s;
                }
                <$t>::new(a)
            }
            #[inline(always)]
            fn store(self, out: &mut [f64]) {
                for (d, s) in out[..$w].iter_mut().zip(self.to_array()) {
                    *d = s as f64;
                }
            }
            #[inline(always)]
            fn store_ints(self, out: &mut [i32]) {
                // Without AVX-512DQ `wide` converts f64 lanes to integers one by one;
                // there, adding 1.5 * 2^52 leaves a whole number below 2^31 in magnitude,
                // in two's complement, in the low 32 bits of the mantissa: exact, a vector
                // addition and a shuffle. With AVX-512DQ the conversion instruction is a
                // little faster.
                let by_bias = !cfg!(all(
                    target_feature = "avx512dq",
                    target_feature = "avx512vl"
                ));
                if $double && by_bias {
                    let biased = (self + <$t>::splat(6755399441055744.0 as $s)).to_array();
                    for (d, b) in out[..$w].iter_mut().zip(biased) {
                        *d = b.to_bits() as i32;
                    }
                } else {
                    for (d, s) in out[..$w].iter_mut().zip(self.fast_trunc_int().to_array()) {
                        *d = s as i32;
                    }
                }
            }
            #[inline(always)]
            fn bits(mask: Self) -> u32 {
                mask.to_bitmask() as u32
            }
            #[inline(always)]
            fn mask(bits: u32) -> Self {
                const LANE: [$is; $w] = {
                    let mut a = [0; $w];
                    let mut i = 0;
                    while i < $w {
                        a[i] = 1 << i;
                        i += 1;
                    }
                    a
                };
                // Lane i is set iff bit i of `bits` is: one AND and one comparison in
                // integer lanes of the same width (all ones where set).
                let set = <$i>::splat(bits as $is) & <$i>::new(LANE);
                bytemuck::cast(!set.simd_eq(<$i>::ZERO))
            }
        }
    };
}

/// Lane by lane from a table of the other precision (not used in the step loops, whose
/// tables are kept in the lanes' own precision).
macro_rules! other_precision {
    ($t:ty, $s:ty) => {
        |table: &[_], idx: $t| {
            <$t>::new(lane_by_lane(
                table,
                idx.to_array(),
                |k| k as usize,
                |v| v as $s,
            ))
        }
    };
}

impl_lanes!(
    f64x4,
    f64,
    wide::i64x4,
    i64,
    4,
    true,
    gather_f64x4,
    gather_f32_as_f64x4,
    gather_f64x4,
    |t: &[f64], i, m, s| <f64x4 as Real>::select(m, gather_f64x4(t, i), s)
);
impl_lanes!(
    f64x8,
    f64,
    wide::i64x8,
    i64,
    8,
    true,
    gather_f64x8,
    gather_f32_as_f64x8,
    gather_f64x8,
    gather_where_f64x8
);
impl_lanes!(
    f32x8,
    f32,
    wide::i32x8,
    i32,
    8,
    false,
    other_precision!(f32x8, f32),
    gather_f32x8,
    gather_f32x8,
    |t: &[f32], i, m, s| <f32x8 as Real>::select(m, gather_f32x8(t, i), s)
);
impl_lanes!(
    f32x16,
    f32,
    wide::i32x16,
    i32,
    16,
    false,
    other_precision!(f32x16, f32),
    gather_f32x16,
    gather_f32x16,
    gather_where_f32x16
);

/// Iterates over the set bits of `m`, lowest first.
#[inline(always)]
pub(crate) fn lanes_of(mut m: u32) -> impl Iterator<Item = usize> {
    std::iter::from_fn(move || {
        if m == 0 {
            None
        } else {
            let i = m.trailing_zeros() as usize;
            m &= m - 1;
            Some(i)
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check<L: Lanes>() {
        let x: Vec<f64> = (0..L::WIDTH).map(|i| i as f64 - 1.5).collect();
        let v = L::load(&x);
        let mut out = [0.0; MAX_LANES];
        v.store(&mut out);
        assert_eq!(&out[..L::WIDTH], &x[..]);
        let zero = L::splat(0.0);
        let neg = L::bits(v.lt(zero));
        assert_eq!(neg, 0b11);
        assert_eq!(L::bits(v.le(L::splat(-0.5))), 0b11);
        assert_eq!(L::bits(L::mask(0b101)), 0b101);
        let all_bits = ((1u64 << L::WIDTH) - 1) as u32;
        for m in [0, 1, 0b1010, all_bits, all_bits & 0xaaaa, all_bits >> 1] {
            assert_eq!(L::bits(L::mask(m)), m);
        }
        let table = [10.0, 11.0, 12.0];
        // From a table in both precisions (f32 lanes read its f32 copy).
        let idx = L::load(&[
            2.0, -1.0, 7.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        ]);
        let g: L = Table::new(table.to_vec()).at(idx.to_int());
        g.store(&mut out);
        assert_eq!(&out[..4], &[12.0, 10.0, 12.0, 11.0]);
        assert_eq!(L::bits(v.eq(L::splat(0.5))), 0b100);
        assert_eq!(L::bits(!L::mask(0b1) & L::mask(0b11)), 0b10);
        assert_eq!(L::bits(L::mask(0b1) | L::mask(0b100)), 0b101);
        let sel = L::select(L::mask(0b1), L::splat(7.0), v);
        sel.store(&mut out);
        assert_eq!(out[0], 7.0);
        assert_eq!(out[1], -0.5);
        let mut ints = [0; MAX_LANES];
        L::splat(-3.0).store_ints(&mut ints);
        assert_eq!(ints[..L::WIDTH].iter().sum::<i32>(), -3 * L::WIDTH as i32);
        // Whole numbers across the range the walker stores (bins, -1 for outside), exact
        // in both precisions.
        let wholes: [f64; MAX_LANES] = std::array::from_fn(|k| match k % 4 {
            0 => -1.0,
            1 => k as f64,
            2 => -(1 << 20) as f64 - k as f64,
            _ => (1 << 24) as f64 - k as f64,
        });
        L::load(&wholes).store_ints(&mut ints);
        for k in 0..L::WIDTH {
            assert_eq!(ints[k] as f64, wholes[k], "lane {k}");
        }
        (v * v).sqrt().store(&mut out);
        assert_eq!(out[2], 0.5);
        v.mul_add(L::splat(2.0), L::splat(1.0))
            .floor()
            .store(&mut out);
        assert_eq!(&out[..3], &[-2.0, 0.0, 2.0]);
        (v * v).sqrt().store(&mut out);
        assert_eq!(out[2], 0.5);
        v.min(zero).max(L::splat(-1.0)).store(&mut out);
        assert_eq!(&out[..3], &[-1.0, -0.5, 0.0]);
        v.abs().store(&mut out);
        assert_eq!(&out[..3], &[1.5, 0.5, 0.5]);
        L::splat(2.0).copysign(v).store(&mut out);
        assert_eq!(&out[..3], &[-2.0, -2.0, 2.0]);
        let signed_zeros = L::load(&[-0.0; MAX_LANES]);
        L::splat(3.0).copysign(signed_zeros).store(&mut out);
        assert_eq!(out[0], -3.0);
        let odd = L::load(&[
            f64::INFINITY,
            f64::NAN,
            -f64::INFINITY,
            1e30,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ]);
        assert_eq!(L::bits(odd.is_finite()) & 0b1111, 0b1000);
        let all = (1u64 << L::WIDTH) - 1;
        assert_eq!(lanes_of(all as u32).count(), L::WIDTH);
        assert_eq!(v.lane(1), -0.5);
        assert!(L::mask(0b10).lane_set(1) && !L::mask(0b10).lane_set(0));
    }

    #[test]
    fn every_lane_type_behaves() {
        check::<f64x4>();
        check::<f64x8>();
        check::<f32x8>();
        check::<f32x16>();
    }
}
