//! The lane types a packet kernel can run on: a sealed trait over `wide`'s `f64x4`,
//! `f32x8` (available everywhere), `f64x8` and `f32x16` (one register with AVX-512, two
//! halves elsewhere).
//!
//! A mask is a vector of the same type whose lanes are all ones (true) or all zeros.

use std::ops::{Add, Div, Mul, Neg, Sub};
use wide::{f32x8, f32x16, f64x4, f64x8};

/// Largest lane count of any lane type.
pub(crate) const MAX_LANES: usize = 16;

mod sealed {
    pub trait Sealed {}
}

/// A vector of `WIDTH` floating-point lanes.
pub trait Lanes:
    sealed::Sealed
    + Copy
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// Number of lanes.
    const WIDTH: usize;
    /// Whether the lanes are `f64` (else `f32`).
    const DOUBLE: bool;
    /// Every lane `x` (rounded to the lane precision).
    fn splat(x: f64) -> Self;
    /// Lanes from the first `WIDTH` values of `x` (rounded to the lane precision).
    fn load(x: &[f64]) -> Self;
    /// Writes the lanes to the first `WIDTH` values of `out`.
    fn store(self, out: &mut [f64]);
    /// Lane-wise square root.
    fn sqrt(self) -> Self;
    /// Lane-wise minimum (for values that are never NaN).
    fn min(self, other: Self) -> Self;
    /// Lane-wise maximum (for values that are never NaN).
    fn max(self, other: Self) -> Self;
    /// Mask of `self < other`.
    fn lt(self, other: Self) -> Self;
    /// Mask of `self <= other`.
    fn le(self, other: Self) -> Self;
    /// `if_true` where `mask` is set, `if_false` elsewhere.
    fn select(mask: Self, if_true: Self, if_false: Self) -> Self;
    /// Bit `i` set where lane `i` of `mask` is set.
    fn bits(mask: Self) -> u32;
    /// The mask with lane `i` set where bit `i` of `bits` is.
    fn mask(bits: u32) -> Self;
}

macro_rules! impl_lanes {
    ($t:ty, $s:ty, $w:expr, $double:expr) => {
        impl sealed::Sealed for $t {}
        impl Lanes for $t {
            const WIDTH: usize = $w;
            const DOUBLE: bool = $double;
            #[inline(always)]
            fn splat(x: f64) -> Self {
                <$t>::splat(x as $s)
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
            fn sqrt(self) -> Self {
                <$t>::sqrt(self)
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
            fn select(mask: Self, if_true: Self, if_false: Self) -> Self {
                wide::Select::select(mask, if_true, if_false)
            }
            #[inline(always)]
            fn bits(mask: Self) -> u32 {
                mask.to_bitmask() as u32
            }
            #[inline(always)]
            fn mask(bits: u32) -> Self {
                let mut a = [0.0 as $s; $w];
                for (i, v) in a.iter_mut().enumerate() {
                    if bits & (1 << i) != 0 {
                        *v = 1.0;
                    }
                }
                <$t>::new(a).simd_gt(<$t>::splat(0.5))
            }
        }
    };
}

impl_lanes!(f64x4, f64, 4, true);
impl_lanes!(f64x8, f64, 8, true);
impl_lanes!(f32x8, f32, 8, false);
impl_lanes!(f32x16, f32, 16, false);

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
        let sel = L::select(L::mask(0b1), L::splat(7.0), v);
        sel.store(&mut out);
        assert_eq!(out[0], 7.0);
        assert_eq!(out[1], -0.5);
        (v * v).sqrt().store(&mut out);
        assert_eq!(out[2], 0.5);
        v.min(zero).max(L::splat(-1.0)).store(&mut out);
        assert_eq!(&out[..3], &[-1.0, -0.5, 0.0]);
        let all = (1u64 << L::WIDTH) - 1;
        assert_eq!(lanes_of(all as u32).count(), L::WIDTH);
    }

    #[test]
    fn every_lane_type_behaves() {
        check::<f64x4>();
        check::<f64x8>();
        check::<f32x8>();
        check::<f32x16>();
    }
}
