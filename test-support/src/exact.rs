//! Double-double arithmetic (about 106 bits) for analytic expectations, and a ray's
//! closest approach to the grid centre in it ([`LineDD`]).

use glam::DVec3;
use spherical_traversal::{Ray, Visit};
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Machine epsilon (one ulp of 1).
pub const EPS: f64 = f64::EPSILON;

/// An unevaluated sum `hi + lo` with `|lo| <= ulp(hi) / 2`.
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd)]
pub struct DD {
    pub hi: f64,
    pub lo: f64,
}

/// `a + b = s + e` exactly (Knuth).
pub fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

pub(crate) fn fast_two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    (s, b - (s - a))
}

/// `a * b = p + e` exactly (fused multiply-add).
pub fn two_prod(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    (p, a.mul_add(b, -p))
}

impl DD {
    pub const ZERO: DD = DD { hi: 0.0, lo: 0.0 };

    pub fn new(x: f64) -> DD {
        DD { hi: x, lo: 0.0 }
    }

    /// The nearest f64.
    pub fn f(self) -> f64 {
        self.hi + self.lo
    }

    pub fn sqrt(self) -> DD {
        if self.hi <= 0.0 {
            return DD::ZERO;
        }
        let x = self.hi.sqrt();
        let (p, e) = two_prod(x, x);
        let r = self - DD { hi: p, lo: e };
        let (s, t) = fast_two_sum(x, r.hi / (2.0 * x));
        DD { hi: s, lo: t }
    }

    pub fn abs(self) -> DD {
        if self.hi < 0.0 { -self } else { self }
    }

    /// `self * 2^k` (exact unless it over- or underflows).
    pub fn scale(self, k: i32) -> DD {
        let s = 2f64.powi(k);
        DD {
            hi: self.hi * s,
            lo: self.lo * s,
        }
    }
}

/// The binary exponent of a finite non-zero `x` (`|x|` in `[2^e, 2^(e+1))`).
pub fn exponent(x: f64) -> i32 {
    let e = x.abs().log2().floor() as i32;
    if 2f64.powi(e) > x.abs() { e - 1 } else { e }
}

impl From<f64> for DD {
    fn from(x: f64) -> DD {
        DD::new(x)
    }
}

impl Add for DD {
    type Output = DD;
    fn add(self, b: DD) -> DD {
        let (s1, s2) = two_sum(self.hi, b.hi);
        let (t1, t2) = two_sum(self.lo, b.lo);
        let (s1, s2) = fast_two_sum(s1, s2 + t1);
        let (hi, lo) = fast_two_sum(s1, s2 + t2);
        DD { hi, lo }
    }
}

impl Neg for DD {
    type Output = DD;
    fn neg(self) -> DD {
        DD {
            hi: -self.hi,
            lo: -self.lo,
        }
    }
}

impl Sub for DD {
    type Output = DD;
    #[allow(clippy::suspicious_arithmetic_impl)]
    fn sub(self, b: DD) -> DD {
        self + (-b)
    }
}

impl Mul for DD {
    type Output = DD;
    fn mul(self, b: DD) -> DD {
        let (p, e) = two_prod(self.hi, b.hi);
        let (hi, lo) = fast_two_sum(p, e + (self.hi * b.lo + self.lo * b.hi));
        DD { hi, lo }
    }
}

impl Div for DD {
    type Output = DD;
    fn div(self, b: DD) -> DD {
        let q1 = self.hi / b.hi;
        let r = self - b * DD::new(q1);
        let q2 = r.hi / b.hi;
        let r = r - b * DD::new(q2);
        let q3 = r.hi / b.hi;
        let (hi, lo) = fast_two_sum(q1, q2);
        DD { hi, lo } + DD::new(q3)
    }
}

/// Exact-ish sum of the visit lengths: every `t_exit - t_enter` is formed in double-double
/// (exact by two-sum) and accumulated in double-double.
pub fn dd_length(visits: &[Visit]) -> DD {
    visits.iter().fold(DD::ZERO, |acc, v| {
        acc + (DD::new(v.t_exit) - DD::new(v.t_enter))
    })
}

/// A ray's geometry relative to a centre, in double-double.
#[derive(Clone, Copy, Debug)]
pub struct LineDD {
    pub d: DVec3,
    /// `|d|^2`.
    pub a: DD,
    /// `|d|`.
    pub len: DD,
    /// Time of closest approach to the centre.
    pub tc: DD,
    /// Impact distance.
    pub hd: DD,
    /// Squared impact distance (may underflow for `h` below 1e-154; use `hd` there).
    pub h2: DD,
    /// Closest point relative to the centre (rounded to f64 from double-double).
    pub foot: DVec3,
}

pub fn line_dd(ray: &Ray, center: DVec3) -> LineDD {
    let o = ray.origin;
    let d = ray.direction;
    let sub = |a: f64, b: f64| {
        let (hi, lo) = two_sum(a, -b);
        DD { hi, lo }
    };
    let q = [sub(o.x, center.x), sub(o.y, center.y), sub(o.z, center.z)];
    let dv = [DD::new(d.x), DD::new(d.y), DD::new(d.z)];
    let a = dv[0] * dv[0] + dv[1] * dv[1] + dv[2] * dv[2];
    let qd = q[0] * dv[0] + q[1] * dv[1] + q[2] * dv[2];
    let cr = [
        q[1] * dv[2] - q[2] * dv[1],
        q[2] * dv[0] - q[0] * dv[2],
        q[0] * dv[1] - q[1] * dv[0],
    ];
    // |q x d| / |d|, scaled by a power of two so that tiny impact distances do not
    // underflow when squared.
    let len = a.sqrt();
    let m = cr.iter().map(|c| c.hi.abs()).fold(0.0, f64::max);
    let hd = if m == 0.0 {
        DD::ZERO
    } else {
        let e = exponent(m);
        let c: Vec<DD> = cr.iter().map(|c| c.scale(-e)).collect();
        ((c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt().scale(e)) / len
    };
    let h2 = hd * hd;
    let tc = -(qd / a);
    let foot = DVec3::new(
        (q[0] + tc * dv[0]).f(),
        (q[1] + tc * dv[1]).f(),
        (q[2] + tc * dv[2]).f(),
    );
    LineDD {
        d,
        a,
        len,
        tc,
        hd,
        h2,
        foot,
    }
}

impl LineDD {
    /// Half-chord (in time units) of the sphere of radius `r`, if the line crosses it
    /// (`r > h`; a tangent touch is no crossing).
    pub fn half(&self, r: f64) -> Option<DD> {
        let m = r.max(self.hd.hi);
        if m <= 0.0 {
            return None;
        }
        // (r - h)(r + h), scaled by a power of two against underflow.
        let e = exponent(m);
        let (rs, hs) = (DD::new(r).scale(-e), self.hd.scale(-e));
        let rr = (rs - hs) * (rs + hs);
        (rr.hi > 0.0).then(|| rr.sqrt().scale(e) / self.len)
    }

    /// Times at which the line crosses the sphere of radius `r` (in, out).
    pub fn crossings(&self, r: f64) -> Option<(f64, f64)> {
        self.half(r).map(|h| ((self.tc - h).f(), (self.tc + h).f()))
    }

    /// Impact distance.
    pub fn h(&self) -> f64 {
        self.hd.f()
    }

    /// `|d|` as f64.
    pub fn speed(&self) -> f64 {
        self.len.f()
    }

    /// Squared distance from the centre at ray time `t` (may underflow where `hd` does).
    pub fn r2_at(&self, t: f64) -> DD {
        let s = (DD::new(t) - self.tc) * self.len;
        self.h2 + s * s
    }

    /// Position relative to the centre at ray time `t`.
    pub fn at_rel(&self, t: f64) -> DVec3 {
        let s = (DD::new(t) - self.tc).f();
        self.foot + self.d * s
    }

    /// Bound on the walker's error for its crossing time `t` of the sphere of radius `r`:
    /// 8 ulps of `|t|` and of the grid's crossing time `r / |d|`, plus the conditioning
    /// of the half-chord in the impact distance (`h` is known to a couple of ulps, and
    /// `d half / d h = h / (half |d|^2)`), unless the walker gets `h` exactly.
    pub fn crossing_bound(&self, t: f64, r: f64, h_exact: bool) -> f64 {
        let speed = self.speed();
        let mut b = 8.0 * EPS * (t.abs() + r / speed);
        if !h_exact && let Some(half) = self.half(r) {
            b += 8.0 * EPS * self.h2.f() / (half.f() * speed * speed);
        }
        b
    }
}
