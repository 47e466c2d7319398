//! `exp(x) - 1` for `x <= 0`, written once for `f64` and for `f64` lanes, so that a
//! projection's emission-absorption gives the same bits in one ray and in a packet.

use super::Real;

/// `ln 2` in two parts: the high part has 32 significant bits, so `n * LN2_HI` is exact
/// for the `|n| <= 58` used here (fdlibm's split).
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);

/// Below this `exp(x)` is under `2^-57`: `exp(x) - 1` rounds to `-1`.
const FLOOR: f64 = -40.0;

/// `1 / (k + 1)!` for `k = 0..=12`: `expm1(r) = r (1 + r/2 + r^2/6 + ...)`.
const TAYLOR: [f64; 13] = {
    let mut c = [1.0; 13];
    let mut k = 1;
    while k < 13 {
        c[k] = c[k - 1] / (k as f64 + 1.0);
        k += 1;
    }
    c
};

/// `exp(x) - 1` for `x <= 0` (NaN and positive `x` are outside its domain), within a few
/// ulps of the exact value, accurate near 0. `x = n ln 2 + r` with `|r| <= ln 2 / 2`,
/// a Taylor polynomial of degree 13 (8 in `f32` lanes) for `expm1(r)` (Estrin's scheme,
/// multiply-adds fused where the build has FMA, in one ray and in lanes alike), and `2^n`
/// from its bits.
#[inline(always)]
pub(crate) fn exp_m1_nonpositive<T: Real>(x: T) -> T {
    let x = x.max(T::splat(FLOOR));
    let n = (x * T::splat(std::f64::consts::LOG2_E) + T::splat(0.5)).floor();
    let r = (x - n * T::splat(LN2_HI)) - n * T::splat(LN2_LO);
    // The polynomial by Estrin's scheme: pairs, then pairs of pairs, ... (a shorter chain
    // of dependent operations than Horner's rule).
    let c = |k: usize| T::splat(TAYLOR[k]);
    let (r2, pair) = (r * r, |k: usize| c(k + 1).mul_add(r, c(k)));
    let r4 = r2 * r2;
    let quad = |k: usize| pair(k + 2).mul_add(r2, pair(k));
    let p = if T::DOUBLE {
        let low = quad(4).mul_add(r4, quad(0));
        let high = c(12).mul_add(r4, quad(8));
        high.mul_add(r4 * r4, low) * r
    } else {
        // f32 lanes: degree 8 is within an f32 ulp on |r| <= ln 2 / 2.
        quad(4).mul_add(r4, quad(0)) * r
    };
    let scale = n.exp2_whole();
    scale.mul_add(p, scale - T::splat(1.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simd::Lanes;
    use wide::{f32x8, f32x16, f64x4, f64x8};

    /// Arguments over the whole domain, dense near 0 and near the reduction's seams.
    fn arguments() -> Vec<f64> {
        let mut xs = vec![
            0.0,
            -0.0,
            -1e-300,
            -5e-324,
            -40.0,
            -41.0,
            -800.0,
            f64::NEG_INFINITY,
        ];
        let mut x = -1e-18;
        while x > -900.0 {
            xs.push(x);
            x *= 1.01;
        }
        for n in 1..60 {
            let seam = -(n as f64 - 0.5) * std::f64::consts::LN_2;
            xs.extend([seam, seam * (1.0 + 1e-15), seam * (1.0 - 1e-15)]);
        }
        xs
    }

    #[test]
    fn close_to_the_standard_library() {
        for x in arguments() {
            let (got, want) = (exp_m1_nonpositive(x), x.exp_m1());
            let tol = 2.0 * f64::EPSILON * want.abs();
            assert!((got - want).abs() <= tol, "x = {x:e}: {got:e} vs {want:e}");
            assert!((-1.0..=0.0).contains(&got), "x = {x:e}: {got:e}");
        }
        assert_eq!(exp_m1_nonpositive(0.0f64), 0.0);
        assert_eq!(exp_m1_nonpositive(-1e-300f64), -1e-300);
        assert_eq!(exp_m1_nonpositive(-50.0f64), -1.0);
    }

    #[test]
    fn lanes_give_the_scalar_bits() {
        let xs = arguments();
        for chunk in xs.chunks(8) {
            let mut a = [0.0; 8];
            a[..chunk.len()].copy_from_slice(chunk);
            let want = a.map(|x| exp_m1_nonpositive(x).to_bits());
            let eight = exp_m1_nonpositive(f64x8::load(&a))
                .to_array()
                .map(f64::to_bits);
            assert_eq!(eight, want, "{a:?}");
            for h in 0..2 {
                let four = exp_m1_nonpositive(f64x4::load(&a[4 * h..])).to_array();
                assert_eq!(four.map(f64::to_bits), want[4 * h..4 * h + 4], "{a:?}");
            }
        }
    }

    #[test]
    fn powers_of_two_from_the_bits() {
        for n in -1022..=1023 {
            let want = 2f64.powi(n);
            let x = n as f64;
            assert_eq!(x.exp2_whole(), want, "2^{n}");
            assert_eq!(f64x4::splat(x).exp2_whole().to_array(), [want; 4], "2^{n}");
            assert_eq!(f64x8::splat(x).exp2_whole().to_array(), [want; 8], "2^{n}");
            if (-126..=127).contains(&n) {
                let want = want as f32;
                assert_eq!(f32x8::splat(x as f32).exp2_whole().to_array(), [want; 8]);
                assert_eq!(f32x16::splat(x as f32).exp2_whole().to_array(), [want; 16]);
            }
        }
    }
}
