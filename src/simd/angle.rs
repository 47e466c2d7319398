//! A fast approximation of `atan2`: a first guess of a direction's ring gap, which the
//! fans' exact predicates settle.

use super::Real;
use std::f64::consts::{FRAC_PI_2, PI};

/// Bound on the error of [`approx_atan2`], in radians (3.7e-8 measured).
pub(crate) const APPROX_ATAN2_ERROR: f64 = 1e-7;

/// The polynomial of [`approx_atan2`]: `atan(t) / t` in powers of `t^2`.
const APPROX_ATAN2_COEFFICIENTS: [f64; 8] = [
    0.9999993356473169,
    -0.33329860911010056,
    0.19946566316094375,
    -0.1390863064122965,
    0.0964219648705875,
    -0.055912281768854835,
    0.021862910323978156,
    -0.004054550787279718,
];

/// `atan2(y, x)` to within [`APPROX_ATAN2_ERROR`] (for `(x, y) != 0`), in a handful of
/// multiply-adds, for `f64` and lanes alike: a first guess of a direction's ring gap,
/// which the exact predicates settle. The polynomial in `t^2` approximates `atan(t) / t`
/// on `[0, 1]` (a weighted least-squares fit).
#[inline(always)]
pub(crate) fn approx_atan2<R: Real>(y: R, x: R) -> R {
    const C: [f64; 8] = APPROX_ATAN2_COEFFICIENTS;
    let zero = R::splat(0.0);
    let (ax, ay) = (x.abs(), y.abs());
    let steep = ax.lt(ay);
    let t = R::select(steep, ax, ay) / R::select(steep, ay, ax);
    let s = t * t;
    let mut poly = R::splat(C[7]);
    for &c in C[..7].iter().rev() {
        poly = poly.mul_add(s, R::splat(c));
    }
    let a = t * poly;
    let a = R::select(steep, R::splat(FRAC_PI_2) - a, a);
    let a = R::select(x.lt(zero), R::splat(PI) - a, a);
    R::select(y.lt(zero), -a, a)
}

/// A deterministic sequence of `n` points spread over the square `[-1, 1)^2` (a simple
/// LCG), for tests of angles.
#[cfg(test)]
pub(crate) fn test_points(n: usize) -> Vec<(f64, f64)> {
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    (0..n).map(|_| (next(), next())).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn approximate_angle_is_within_its_bound() {
        let mut worst: f64 = 0.0;
        let axes = [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0), (1.0, 1.0)];
        for (x, y) in test_points(200_000).into_iter().chain(axes) {
            let err = (approx_atan2(y, x) - y.atan2(x)).abs();
            worst = worst.max(err);
        }
        assert!(worst < 0.5 * APPROX_ATAN2_ERROR, "worst error {worst:e}");
        assert_eq!(approx_atan2(1.0, 0.0), FRAC_PI_2);
        assert_eq!(approx_atan2(0.0, 1.0), 0.0);
    }

    #[test]
    fn lanes_compute_what_f64_computes() {
        let p = test_points(4096);
        for chunk in p.chunks(4) {
            let x = wide::f64x4::new(std::array::from_fn(|k| chunk[k].0));
            let y = wide::f64x4::new(std::array::from_fn(|k| chunk[k].1));
            let got = approx_atan2(y, x).to_array();
            for (k, &(xk, yk)) in chunk.iter().enumerate() {
                assert_eq!(got[k].to_bits(), approx_atan2(yk, xk).to_bits());
            }
        }
    }
}
