//! Single boundary crossings to 256 bits ([`astro_float`]): the time at which the line of an
//! `f64` ray crosses the exact surface of an `f64` edge, for the accuracy bound of SPEC
//! section 2 (`tests/all/accuracy.rs`). Every input is taken as the exact real number its
//! `f64` holds, so the only rounding is the 256-bit arithmetic's (about 1e-77 relative,
//! far below any `f64` crossing's conditioning).

use astro_float::{BigFloat, Consts, Radix, RoundingMode};
use glam::DVec3;
use spherical_traversal::Ray;

/// Bits of every intermediate.
const BITS: usize = 256;
const RM: RoundingMode = RoundingMode::ToEven;

/// One crossing of a surface by a line.
#[derive(Clone, Copy, Debug)]
pub struct Crossing {
    /// The ray's time at the crossing, rounded to `f64`.
    pub t: f64,
    /// The sine of the angle between the line and the surface there.
    pub sin_angle: f64,
}

/// Crossing times of surfaces along one ray, to 256 bits, rounded to `f64` at the end.
pub struct Precise {
    consts: Consts,
    /// The ray's origin relative to the centre (exact differences), and its direction.
    q: [BigFloat; 3],
    d: [BigFloat; 3],
}

fn big(x: f64) -> BigFloat {
    BigFloat::from_f64(x, BITS)
}

fn add(a: &BigFloat, b: &BigFloat) -> BigFloat {
    a.add(b, BITS, RM)
}

fn sub(a: &BigFloat, b: &BigFloat) -> BigFloat {
    a.sub(b, BITS, RM)
}

fn mul(a: &BigFloat, b: &BigFloat) -> BigFloat {
    a.mul(b, BITS, RM)
}

fn div(a: &BigFloat, b: &BigFloat) -> BigFloat {
    a.div(b, BITS, RM)
}

fn dot(u: &[BigFloat; 3], v: &[BigFloat; 3]) -> BigFloat {
    add(
        &add(&mul(&u[0], &v[0]), &mul(&u[1], &v[1])),
        &mul(&u[2], &v[2]),
    )
}

impl Precise {
    /// The line of `ray` about `center`.
    pub fn new(ray: &Ray, center: DVec3) -> Precise {
        let (o, c, d) = (
            ray.origin.to_array(),
            center.to_array(),
            ray.direction.to_array(),
        );
        Precise {
            consts: Consts::new().expect("astro-float's constants"),
            q: std::array::from_fn(|k| sub(&big(o[k]), &big(c[k]))),
            d: std::array::from_fn(|k| big(d[k])),
        }
    }

    /// `x` rounded to the nearest `f64` (through its decimal digits, which `f64`'s parser
    /// rounds correctly).
    fn f64_of(&mut self, x: &BigFloat) -> f64 {
        let s = x
            .format(Radix::Dec, RM, &mut self.consts)
            .expect("a finite number");
        s.parse().unwrap_or_else(|_| panic!("not a number: {s}"))
    }

    /// `(cos x, sin x)` of the exact value of `x`.
    fn cos_sin(&mut self, x: f64) -> (BigFloat, BigFloat) {
        let x = big(x);
        (
            x.cos(BITS, RM, &mut self.consts),
            x.sin(BITS, RM, &mut self.consts),
        )
    }

    /// The crossing of the plane through the centre that contains axis `a`'s direction
    /// turned by `angle` towards axis `b` (`0, 1, 2` for x, y, z) and the third axis: the
    /// plane of a fan's edge at `angle` (either half of it). `None` if the line is parallel
    /// to it.
    pub fn plane(&mut self, (a, b): (usize, usize), angle: f64) -> Option<Crossing> {
        let (c, s) = self.cos_sin(angle);
        // The plane's normal is (-sin, cos) in the (a, b) plane.
        let num = sub(&mul(&self.q[a], &s), &mul(&self.q[b], &c));
        let den = sub(&mul(&self.d[a], &s), &mul(&self.d[b], &c));
        if den.is_zero() {
            return None;
        }
        let t = div(&num, &den).neg();
        let mut normal: [BigFloat; 3] = std::array::from_fn(|_| big(0.0));
        (normal[a], normal[b]) = (s.neg(), c);
        Some(self.crossing(&t, &normal))
    }

    /// The line's point at time `t`, relative to the centre.
    fn at(&self, t: &BigFloat) -> [BigFloat; 3] {
        std::array::from_fn(|k| add(&self.q[k], &mul(t, &self.d[k])))
    }

    /// The crossing at time `t` of a surface whose normal there is `normal` (any length).
    fn crossing(&mut self, t: &BigFloat, normal: &[BigFloat; 3]) -> Crossing {
        let len = |u: &[BigFloat; 3]| dot(u, u).sqrt(BITS, RM);
        let sine = div(&div(&dot(&self.d, normal), &len(&self.d)), &len(normal)).abs();
        Crossing {
            t: self.f64_of(t),
            sin_angle: self.f64_of(&sine),
        }
    }

    /// The crossings of the cone of polar angle `theta` about the `z` axis through the
    /// centre (physics convention, the nappe `theta` opens towards), in order.
    pub fn cone(&mut self, theta: f64) -> Vec<Crossing> {
        let (c, s) = self.cos_sin(theta);
        let (c2, s2) = (mul(&c, &c), mul(&s, &s));
        let [qx, qy, qz] = &self.q;
        let [dx, dy, dz] = &self.d;
        // s^2 (qz + t dz)^2 - c^2 ((qx + t dx)^2 + (qy + t dy)^2) = A t^2 + 2 B t + C.
        let rho =
            |u: &BigFloat, v: &BigFloat, w: &BigFloat, x: &BigFloat| add(&mul(u, v), &mul(w, x));
        let qa = sub(&mul(&s2, &mul(dz, dz)), &mul(&c2, &rho(dx, dx, dy, dy)));
        let qb = sub(&mul(&s2, &mul(qz, dz)), &mul(&c2, &rho(qx, dx, qy, dy)));
        let qc = sub(&mul(&s2, &mul(qz, qz)), &mul(&c2, &rho(qx, qx, qy, qy)));
        let mut roots = Vec::new();
        if qa.is_zero() {
            if !qb.is_zero() {
                roots.push(div(&qc, &mul(&big(2.0), &qb)).neg());
            }
        } else {
            let disc = sub(&mul(&qb, &qb), &mul(&qa, &qc));
            if disc.is_negative() {
                return Vec::new();
            }
            let root = disc.sqrt(BITS, RM);
            for r in [add(&qb.neg(), &root), sub(&qb.neg(), &root)] {
                roots.push(div(&r, &qa));
            }
        }
        // On the nappe of the cone: z has the sign of cos(theta).
        roots.retain(|t| add(qz, &mul(t, dz)).is_positive() == c.is_positive());
        let mut crossings = Vec::new();
        for t in &roots {
            // The gradient of s^2 z^2 - c^2 (x^2 + y^2) at the point.
            let p = self.at(t);
            let normal = [
                mul(&c2, &p[0]).neg(),
                mul(&c2, &p[1]).neg(),
                mul(&s2, &p[2]),
            ];
            crossings.push(self.crossing(t, &normal));
        }
        crossings.sort_by(|x, y| x.t.total_cmp(&y.t));
        crossings
    }

    /// The crossings of the sphere of radius `r` about the centre, in order (none if the
    /// line passes outside or touches it).
    pub fn sphere(&mut self, r: f64) -> Vec<Crossing> {
        let qa = dot(&self.d, &self.d);
        let qb = dot(&self.q, &self.d);
        let qc = sub(&dot(&self.q, &self.q), &mul(&big(r), &big(r)));
        let disc = sub(&mul(&qb, &qb), &mul(&qa, &qc));
        if !disc.is_positive() {
            return Vec::new();
        }
        let root = disc.sqrt(BITS, RM);
        let mut crossings = Vec::new();
        for x in [sub(&qb.neg(), &root), add(&qb.neg(), &root)] {
            // The sphere's normal is the point itself.
            let t = div(&x, &qa);
            let p = self.at(&t);
            crossings.push(self.crossing(&t, &p));
        }
        crossings
    }
}
