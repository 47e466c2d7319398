//! Small exact floating-point helpers: power-of-two scaling and an accurate
//! difference of products (Kahan's algorithm with a fused multiply-add).

use super::Real;

/// Exponents `k` for which scaling by `2^k` (and `2^-k`) is a plain multiplication: both
/// powers are normal with room to spare for the values they scale, so the products are exact
/// whenever the results are normal. Outside it, [`scale_pow2`] scales in steps.
pub(crate) const PLAIN_POW2: std::ops::RangeInclusive<i32> = -1000..=1000;

/// `2^k` for `k` in the normal exponent range `[-1022, 1023]`.
pub(crate) fn pow2(k: i32) -> f64 {
    debug_assert!((-1022..=1023).contains(&k));
    f64::from_bits(((k + 1023) as u64) << 52)
}

/// The binary exponent `e` of a finite non-zero `x`: `|x|` lies in `[2^e, 2^(e+1))`.
pub(crate) fn exponent(x: f64) -> i32 {
    let bits = x.abs().to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    if biased == 0 {
        // Subnormal: lift it into the normal range first (exact).
        exponent(x * pow2(54)) - 54
    } else {
        biased - 1023
    }
}

/// `x * 2^k`, exact unless the result overflows or becomes subnormal.
pub(crate) fn scale_pow2(mut x: f64, mut k: i32) -> f64 {
    while k > 1000 {
        x *= pow2(1000);
        k -= 1000;
    }
    while k < -1000 {
        x *= pow2(-1000);
        k += 1000;
    }
    x * pow2(k)
}

/// `(p, e)` with `p = fl(a*b)` and `a*b = p + e` exactly.
#[inline(always)]
pub(crate) fn two_product<T: Real>(a: T, b: T) -> (T, T) {
    let p = a * b;
    #[cfg(target_feature = "fma")]
    let e = a.mul_add(b, -p);
    #[cfg(not(target_feature = "fma"))]
    let e = {
        // Veltkamp/Dekker splitting: exact without a fused multiply-add instruction
        // (`mul_add` would be a slow library call there).
        let split = |x: T| {
            let c = T::splat(134_217_729.0) * x; // 2^27 + 1
            let hi = c - (c - x);
            (hi, x - hi)
        };
        let (ah, al) = split(a);
        let (bh, bl) = split(b);
        ((ah * bh - p) + ah * bl + al * bh) + al * bl
    };
    (p, e)
}

/// `a*b - c*d` to within a few ulps, without the cancellation of the naive form.
#[inline(always)]
pub(crate) fn diff_of_products<T: Real>(a: T, b: T, c: T, d: T) -> T {
    let (p, ep) = two_product(a, b);
    let (q, eq) = two_product(c, d);
    (p - q) + (ep - eq)
}

/// `min` for values that are never NaN (a single compare, unlike `f64::min`).
#[inline(always)]
pub(crate) fn min(a: f64, b: f64) -> f64 {
    if b < a { b } else { a }
}

/// `max` for values that are never NaN.
#[inline(always)]
pub(crate) fn max(a: f64, b: f64) -> f64 {
    if b > a { b } else { a }
}

/// Cross product `u x v` with every component computed by [`diff_of_products`].
#[inline(always)]
pub(crate) fn cross_accurate<R: Real>(u: [R; 3], v: [R; 3]) -> [R; 3] {
    [
        diff_of_products(u[1], v[2], u[2], v[1]),
        diff_of_products(u[2], v[0], u[0], v[2]),
        diff_of_products(u[0], v[1], u[1], v[0]),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exponent_and_scaling_are_exact() {
        assert_eq!(exponent(1.0), 0);
        assert_eq!(exponent(1.5), 0);
        assert_eq!(exponent(2.0), 1);
        assert_eq!(exponent(0.75), -1);
        assert_eq!(exponent(-1e5), 16);
        assert_eq!(exponent(5e-324), -1074);
        assert_eq!(
            scale_pow2(3.0, 2000),
            3.0 * 2f64.powi(1000) * 2f64.powi(1000)
        );
        assert_eq!(scale_pow2(scale_pow2(0.1, -1000), 1000), 0.1);
    }

    #[test]
    fn difference_of_products_avoids_cancellation() {
        // a*b and c*d agree in their leading 52 bits; the naive form returns 0 here.
        let a = 1.0 + f64::EPSILON;
        let b = 1.0 - f64::EPSILON;
        let exact = -f64::EPSILON * f64::EPSILON;
        assert_eq!(diff_of_products(a, b, 1.0, 1.0), exact);
    }
}
