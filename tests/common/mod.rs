//! Shared helpers of the stiff, chord and bad-input suites. Nothing here calls the walker
//! except to get the documented event tolerance (`SphericalGrid::time_tolerance`).
//!
//! * [`DD`]: double-double arithmetic (about 106 bits) for analytic expectations.
//! * [`LineDD`]: a ray's closest approach to the grid centre, in double-double.
//! * [`Classifier`]: the voxel of a point straight from SPEC section 1 (atan2 angles,
//!   half-open bins, the top edge of a sector closed, undefined angles taken as 0).
//! * [`reference_walk`]: a brute-force walk: every boundary crossing of the line solved
//!   on its own, sorted, merged within the documented tolerance, and every piece classified
//!   at its midpoint with the [`Classifier`].
//! * [`check_invariants`], [`assert_chord`]: the SPEC section 2 invariants and the chord.
//!
//! Edges at a multiple of pi/2 (to within 4 ulps) are taken as the exact coordinate
//! half-plane, and a theta edge at pi/2 as the plane z = 0, as SPEC section 2's examples
//! require ("seed polar edge at angle 0 is the half-plane y = 0, x > 0").
#![allow(dead_code)]

use glam::DVec3;
use spherical_traversal::{Convention, Edges, Ray, SphericalGrid, Visit, VoxelIndex};
use std::f64::consts::{FRAC_PI_2, PI, TAU};
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Machine epsilon (one ulp of 1).
pub const EPS: f64 = f64::EPSILON;

// ---------------------------------------------------------------------------------------
// Double-double arithmetic.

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

fn fast_two_sum(a: f64, b: f64) -> (f64, f64) {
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

// ---------------------------------------------------------------------------------------
// The line in double-double.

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

// ---------------------------------------------------------------------------------------
// Classification of points, independent of the walker.

/// `angle` snapped to the exact multiple of pi/2 it is within 4 ulps of, if any.
pub fn snap_fan(e: f64) -> f64 {
    let k = (e / FRAC_PI_2).round();
    if (e - k * FRAC_PI_2).abs() <= 4.0 * EPS * e.abs().max(1.0) {
        k * FRAC_PI_2
    } else {
        e
    }
}

/// Unit vector of a (snapped) fan edge: exact at multiples of pi/2.
fn fan_unit(e: f64) -> (f64, f64) {
    let k = (e / FRAC_PI_2).round();
    if e == k * FRAC_PI_2 {
        match (k as i64).rem_euclid(4) {
            0 => (1.0, 0.0),
            1 => (0.0, 1.0),
            2 => (-1.0, 0.0),
            _ => (0.0, -1.0),
        }
    } else {
        (e.cos(), e.sin())
    }
}

/// `atan2(v, u)`, 0 where undefined (`u = v = 0`).
pub fn fan_angle(u: f64, v: f64) -> f64 {
    if u == 0.0 && v == 0.0 {
        0.0
    } else {
        v.atan2(u)
    }
}

/// Theta of a point, 0 where undefined (the centre).
pub fn theta_of(p: DVec3) -> f64 {
    let rho = p.x.hypot(p.y);
    if rho == 0.0 && p.z == 0.0 {
        0.0
    } else {
        rho.atan2(p.z)
    }
}

/// One fan axis (edges snapped to the coordinate half-planes).
#[derive(Clone, Debug)]
pub struct FanBins {
    pub edges: Vec<f64>,
    pub periodic: bool,
}

impl FanBins {
    pub fn new(raw: &[f64]) -> FanBins {
        let edges: Vec<f64> = raw.iter().map(|&e| snap_fan(e)).collect();
        let (lo, hi) = (raw[0], raw[raw.len() - 1]);
        let periodic = ((hi - lo) - TAU).abs() <= 8.0 * EPS * TAU.max(lo.abs()).max(hi.abs());
        FanBins { edges, periodic }
    }

    /// Bin of the direction `(u, v)` in the fan's plane, `None` outside a sector.
    ///
    /// The angle is `atan2(v, u)` moved into `[lo, lo + 2 pi)`; where it rounds to a
    /// multiple of pi/2 (the exact coordinate half-planes) but the point is not on that
    /// half-plane, it is moved one ulp to the side the exact cross product says, so points
    /// 1e-100 off an axis are classified correctly.
    pub fn bin_point(&self, u: f64, v: f64) -> Option<u32> {
        let n = self.edges.len() - 1;
        let lo = self.edges[0];
        let mut a = fan_angle(u, v);
        while a < lo {
            a += TAU;
        }
        while a >= lo + TAU {
            a -= TAU;
        }
        let k = (a / FRAC_PI_2).round();
        if a == k * FRAC_PI_2 {
            let (ex, ey) = fan_unit(a);
            let side = ex * v - ey * u;
            if side > 0.0 {
                a = a.next_up();
            } else if side < 0.0 {
                a = a.next_down();
                if a < lo {
                    // Just below the lowest edge: the far end of the circle.
                    return self.periodic.then_some(n as u32 - 1);
                }
            }
        }
        if !self.periodic && a > self.edges[n] {
            return None;
        }
        let j = self.edges.partition_point(|&e| e <= a) - 1;
        Some(j.min(n - 1) as u32)
    }

    /// Distance of the angle `a` to the nearest edge (in radians, modulo 2 pi).
    pub fn margin(&self, a: f64) -> f64 {
        self.edges
            .iter()
            .map(|&e| {
                let d = (a - e).rem_euclid(TAU);
                d.min(TAU - d)
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Distance of the angle `a` to the nearest edge with the outside of the grid beyond it
    /// (the sector's first and last edges; none on a full circle).
    pub fn outer_margin(&self, a: f64) -> f64 {
        if self.periodic {
            return f64::INFINITY;
        }
        let ends = FanBins {
            edges: vec![self.edges[0], self.edges[self.edges.len() - 1]],
            periodic: false,
        };
        ends.margin(a)
    }
}

/// Theta edges (snapped at 0, pi/2 and pi).
#[derive(Clone, Debug)]
pub struct ThetaBins {
    pub edges: Vec<f64>,
}

impl ThetaBins {
    pub fn new(raw: &[f64]) -> ThetaBins {
        let edges = raw
            .iter()
            .map(|&e| {
                if (e - FRAC_PI_2).abs() <= 4.0 * EPS {
                    FRAC_PI_2
                } else if e >= PI {
                    PI
                } else {
                    e
                }
            })
            .collect();
        ThetaBins { edges }
    }

    /// Bin of the point `p`, `None` outside the range. Where `atan2` rounds theta to
    /// pi/2 (the plane z = 0) off the plane, the exact sign of `z` decides the side.
    pub fn bin_point(&self, p: DVec3) -> Option<u32> {
        let mut theta = theta_of(p);
        if theta == FRAC_PI_2 && p.z > 0.0 {
            theta = theta.next_down();
        } else if theta == FRAC_PI_2 && p.z < 0.0 {
            theta = theta.next_up();
        }
        self.bin(theta)
    }

    pub fn bin(&self, theta: f64) -> Option<u32> {
        let n = self.edges.len() - 1;
        if theta < self.edges[0] || theta > self.edges[n] {
            return None;
        }
        let j = self.edges.partition_point(|&e| e <= theta) - 1;
        Some(j.min(n - 1) as u32)
    }

    pub fn margin(&self, theta: f64) -> f64 {
        self.edges
            .iter()
            .map(|&e| (theta - e).abs())
            .fold(f64::INFINITY, f64::min)
    }

    /// Distance of `theta` to the nearest edge with the outside of the grid beyond it: the
    /// first and last cones, unless they are the poles (lines, with nothing beyond them).
    pub fn outer_margin(&self, theta: f64) -> f64 {
        [self.edges[0], self.edges[self.edges.len() - 1]]
            .into_iter()
            .filter(|&e| e != 0.0 && e != PI)
            .map(|e| (theta - e).abs())
            .fold(f64::INFINITY, f64::min)
    }
}

/// The polar axis of a convention.
#[derive(Clone, Debug)]
pub enum PolarBins {
    Fan(FanBins),
    Theta(ThetaBins),
}

/// SPEC section 1's voxel of a point, computed from atan2 and the edge lists.
#[derive(Clone, Debug)]
pub struct Classifier {
    pub convention: Convention,
    pub radial: Vec<f64>,
    pub polar: PolarBins,
    pub azimuthal: FanBins,
}

impl Classifier {
    pub fn new(grid: &SphericalGrid) -> Classifier {
        let polar = match grid.convention() {
            Convention::Seed => PolarBins::Fan(FanBins::new(grid.polar_edges())),
            Convention::Physics => PolarBins::Theta(ThetaBins::new(grid.polar_edges())),
        };
        Classifier {
            convention: grid.convention(),
            radial: grid.radial_edges().to_vec(),
            polar,
            azimuthal: FanBins::new(grid.azimuthal_edges()),
        }
    }

    /// Radial shell of radius `r`.
    pub fn radial_bin(&self, r: f64) -> Option<u32> {
        let n = self.radial.len() - 1;
        if r < self.radial[0] || r >= self.radial[n] {
            return None;
        }
        Some((self.radial.partition_point(|&e| e <= r) - 1) as u32)
    }

    /// Polar angle of a direction / point relative to the centre.
    pub fn polar_angle(&self, p: DVec3) -> f64 {
        match self.convention {
            Convention::Seed => fan_angle(p.x, p.y),
            Convention::Physics => theta_of(p),
        }
    }

    /// Azimuthal angle of a direction / point relative to the centre.
    pub fn azimuthal_angle(&self, p: DVec3) -> f64 {
        match self.convention {
            Convention::Seed => fan_angle(p.x, p.z),
            Convention::Physics => fan_angle(p.x, p.y),
        }
    }

    pub fn polar_bin(&self, p: DVec3) -> Option<u32> {
        match &self.polar {
            PolarBins::Fan(f) => f.bin_point(p.x, p.y),
            PolarBins::Theta(t) => t.bin_point(p),
        }
    }

    pub fn azimuthal_bin(&self, p: DVec3) -> Option<u32> {
        match self.convention {
            Convention::Seed => self.azimuthal.bin_point(p.x, p.z),
            Convention::Physics => self.azimuthal.bin_point(p.x, p.y),
        }
    }

    /// Angular distance of the direction `p` to the nearest polar / azimuthal edge.
    pub fn angular_margin(&self, p: DVec3) -> f64 {
        let pm = match &self.polar {
            PolarBins::Fan(f) => f.margin(self.polar_angle(p)),
            PolarBins::Theta(t) => t.margin(self.polar_angle(p)),
        };
        pm.min(self.azimuthal.margin(self.azimuthal_angle(p)))
    }

    /// Angular distance of the direction `p` to the nearest polar / azimuthal edge that
    /// borders the outside of the grid (a sector's or a polar range's own ends).
    pub fn outer_angular_margin(&self, p: DVec3) -> f64 {
        let pm = match &self.polar {
            PolarBins::Fan(f) => f.outer_margin(self.polar_angle(p)),
            PolarBins::Theta(t) => t.outer_margin(self.polar_angle(p)),
        };
        pm.min(self.azimuthal.outer_margin(self.azimuthal_angle(p)))
    }

    /// The voxel of the point `rel` (relative to the centre), `None` outside the grid.
    pub fn voxel(&self, rel: DVec3) -> Option<VoxelIndex> {
        Some(VoxelIndex::new(
            self.radial_bin(rel.length())?,
            self.polar_bin(rel)?,
            self.azimuthal_bin(rel)?,
        ))
    }
}

// ---------------------------------------------------------------------------------------
// Brute-force reference walk.

/// Crossing times (local time `s`, relative to the closest approach) of every boundary
/// of `grid` along `line`, plus split points where an angle jumps (closest approach to the
/// centre and to each fan's axis).
fn boundary_events(grid: &SphericalGrid, line: &LineDD) -> (Vec<f64>, Vec<f64>) {
    let f = line.foot;
    let d = line.d;
    let mut ev = Vec::new();
    let mut splits = vec![0.0];
    for &r in grid.radial_edges() {
        if let Some(h) = line.half(r) {
            ev.push(-h.f());
            ev.push(h.f());
        }
    }
    let mut fan = |edges: &[f64], u: fn(DVec3) -> (f64, f64)| {
        let (fu, fv) = u(f);
        let (du, dv) = u(d);
        let dd = du * du + dv * dv;
        if dd > 0.0 {
            splits.push(-(fu * du + fv * dv) / dd);
        }
        for &e in edges {
            let (ex, ey) = fan_unit(snap_fan(e));
            let den = ex * dv - ey * du;
            if den == 0.0 {
                continue;
            }
            let s = -(ex * fv - ey * fu) / den;
            if ex * (fu + s * du) + ey * (fv + s * dv) > 0.0 {
                ev.push(s);
            }
        }
    };
    let xy: fn(DVec3) -> (f64, f64) = |p| (p.x, p.y);
    let xz: fn(DVec3) -> (f64, f64) = |p| (p.x, p.z);
    match grid.convention() {
        Convention::Seed => {
            fan(grid.polar_edges(), xy);
            fan(grid.azimuthal_edges(), xz);
        }
        Convention::Physics => {
            fan(grid.azimuthal_edges(), xy);
            for &e in &ThetaBins::new(grid.polar_edges()).edges {
                if e == 0.0 || e == PI {
                    continue; // the poles are lines, never crossed
                }
                if e == FRAC_PI_2 {
                    if d.z != 0.0 {
                        ev.push(-f.z / d.z);
                    }
                    continue;
                }
                // The cone `z^2 sin^2 e = (x^2 + y^2) cos^2 e` (on the side of z that
                // `cos e` gives): unlike `z^2 = cos^2 e * r^2`, its terms do not cancel
                // for cones close to the axis (`cos^2 e` rounds to 1) or to the equator,
                // and the discriminant comes from Lagrange's identity, free of the
                // cancellation of `qb^2 - qa qc` (which lost the double-root crossings of
                // a cone within 1e-9 rad of the equator and made up one for a cone within
                // 1e-9 rad of the axis).
                // The roots in s stay the same when f and d are scaled together: scaled
                // to about 1, the fourth powers in the discriminant neither overflow nor
                // underflow (unscaled they overflowed for lines beyond about 1e77).
                let (f, d) = scaled_to_one(f, d);
                let (sn, c) = e.sin_cos();
                let (s2, c2) = (sn * sn, c * c);
                let qa = s2 * d.z * d.z - c2 * (d.x * d.x + d.y * d.y);
                let qb = s2 * f.z * d.z - c2 * (f.x * d.x + f.y * d.y);
                let qc = s2 * f.z * f.z - c2 * (f.x * f.x + f.y * f.y);
                let (ux, uy) = (d.z * f.x - f.z * d.x, d.z * f.y - f.z * d.y);
                let w = f.x * d.y - f.y * d.x;
                let mut roots = Vec::new();
                if qa == 0.0 {
                    if qb != 0.0 {
                        roots.push(-qc / (2.0 * qb));
                    }
                } else {
                    // qb^2 - qa qc
                    let disc = s2 * c2 * (ux * ux + uy * uy) - c2 * c2 * (w * w);
                    if disc >= 0.0 {
                        let q = -(qb + disc.sqrt().copysign(qb));
                        roots.push(q / qa);
                        if q != 0.0 {
                            roots.push(qc / q);
                        }
                    }
                }
                for s in roots {
                    if s.is_finite() && (f.z + s * d.z) * c > 0.0 {
                        ev.push(s);
                    }
                }
            }
        }
    }
    ev.retain(|s| s.is_finite());
    splits.retain(|s| s.is_finite());
    (ev, splits)
}

/// `v` and `w` scaled by the power of two that takes their largest component to `[1, 2)`
/// (exactly, in two steps where one factor would overflow).
fn scaled_to_one(v: DVec3, w: DVec3) -> (DVec3, DVec3) {
    let m = v.abs().max_element().max(w.abs().max_element());
    if !(m > 0.0 && m.is_finite()) {
        return (v, w);
    }
    let e = -(m.log2().floor() as i32);
    let (k0, k1) = (2f64.powi(e / 2), 2f64.powi(e - e / 2));
    (v * k0 * k1, w * k0 * k1)
}

/// The walk of SPEC section 2 computed by brute force (see the module documentation):
/// the expected visits, with crossing times to about the accuracy of the f64 root
/// formulas.
pub fn reference_walk(grid: &SphericalGrid, ray: &Ray) -> Vec<Visit> {
    reference_walk_checked(grid, ray).0
}

/// [`reference_walk`], and whether the merged sequence is ambiguous: some crossing lies
/// between a quarter and four times the event tolerance after the start of a merge window
/// (or after `t_begin` / before `t_end`), so that rounding decides whether it merges.
pub fn reference_walk_checked(grid: &SphericalGrid, ray: &Ray) -> (Vec<Visit>, bool) {
    let cl = Classifier::new(grid);
    let line = line_dd(ray, grid.center());
    let tol = grid.time_tolerance(ray).expect("valid ray");
    let Some(half) = line.half(grid.r_max()) else {
        return (Vec::new(), false);
    };
    let s_in = -half.f();
    let s_out = half.f();
    let s_begin = (DD::new(ray.t_begin) - line.tc).f();
    let s_end = if ray.t_end.is_finite() {
        (DD::new(ray.t_end) - line.tc).f()
    } else {
        f64::INFINITY
    };
    let (s_lo, lo_is_begin) = if s_begin > s_in {
        (s_begin, true)
    } else {
        (s_in, false)
    };
    let (s_hi, hi_is_end) = if s_end < s_out {
        (s_end, true)
    } else {
        (s_out, false)
    };
    if s_lo + tol >= s_hi {
        return (Vec::new(), (s_hi - s_lo - tol).abs() < 4.0 * tol);
    }
    let (mut raw, splits) = boundary_events(grid, &line);
    raw.sort_by(f64::total_cmp);
    let mut ev: Vec<f64> = raw.iter().copied().chain(splits).collect();
    ev.retain(|&s| s > s_lo + tol && s < s_hi - tol);
    ev.sort_by(f64::total_cmp);
    let mut pts = vec![s_lo];
    for s in ev {
        if s > pts[pts.len() - 1] + tol {
            pts.push(s);
        }
    }
    pts.push(s_hi);
    let near = |a: f64, b: f64| (b - a).abs() >= 0.25 * tol && (b - a).abs() <= 4.0 * tol;
    let ambiguous = raw
        .iter()
        .any(|&e| pts[..pts.len() - 1].iter().any(|&p| e > p && near(p, e)) || near(e, s_hi));
    let time = |i: usize| -> f64 {
        if i == 0 && lo_is_begin {
            ray.t_begin
        } else if i == pts.len() - 1 && hi_is_end {
            ray.t_end
        } else {
            (line.tc + DD::new(pts[i])).f()
        }
    };
    let mut out: Vec<Visit> = Vec::new();
    let mut prev_inside = false;
    for i in 0..pts.len() - 1 {
        let mid = 0.5 * (pts[i] + pts[i + 1]);
        let vox = cl.voxel(line.foot + line.d * mid);
        match vox {
            Some(index) => {
                let (t0, t1) = (time(i), time(i + 1));
                match out.last_mut() {
                    Some(last) if prev_inside && last.index == index => last.t_exit = t1,
                    _ => out.push(Visit {
                        index,
                        t_enter: t0,
                        t_exit: t1,
                    }),
                }
                prev_inside = true;
            }
            None => prev_inside = false,
        }
    }
    out.retain(|v| v.t_exit > v.t_enter);
    (out, ambiguous)
}

// ---------------------------------------------------------------------------------------
// Assertions.

/// Asserts `|got - want| <= tol` with context.
#[track_caller]
pub fn assert_close(got: f64, want: f64, tol: f64, ctx: &str) {
    assert!(
        (got - want).abs() <= tol,
        "{ctx}: got {got:?}, want {want:?} (diff {:e}, tol {tol:e})",
        got - want
    );
}

/// Asserts that two walks have the same voxels and times within `tol`.
#[track_caller]
pub fn assert_same_walk(got: &[Visit], want: &[Visit], tol: f64, ctx: &str) {
    let gi: Vec<[u32; 3]> = got.iter().map(|v| v.index.to_array()).collect();
    let wi: Vec<[u32; 3]> = want.iter().map(|v| v.index.to_array()).collect();
    assert_eq!(
        gi, wi,
        "{ctx}: voxel sequences differ\n got {got:?}\nwant {want:?}"
    );
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        assert_close(
            g.t_enter,
            w.t_enter,
            tol,
            &format!("{ctx}: visit {k} t_enter"),
        );
        assert_close(g.t_exit, w.t_exit, tol, &format!("{ctx}: visit {k} t_exit"));
    }
}

/// The span `[t_lo, t_hi]` of `[t_begin, t_end]` inside the outer sphere, if any.
pub fn sphere_span(grid: &SphericalGrid, ray: &Ray, line: &LineDD) -> Option<(f64, f64)> {
    let (t_in, t_out) = line.crossings(grid.r_max())?;
    let lo = t_in.max(ray.t_begin);
    let hi = t_out.min(ray.t_end);
    (hi > lo).then_some((lo, hi))
}

/// SPEC section 2 invariants of a walk's visits:
/// positive lengths within `[t_begin, t_end]`, indices in range, ordered, touching visits
/// bit for bit equal at the join and different in voxel, each visit's midpoint in its
/// voxel (by [`Classifier`]) and every gap's midpoint outside the grid.
#[track_caller]
pub fn check_invariants(grid: &SphericalGrid, ray: &Ray, visits: &[Visit], ctx: &str) {
    let [nr, np, na] = grid.shape();
    let cl = Classifier::new(grid);
    let line = line_dd(ray, grid.center());
    let tol = grid.time_tolerance(ray).expect("valid ray");
    for (k, v) in visits.iter().enumerate() {
        assert!(
            v.t_exit > v.t_enter && v.t_enter.is_finite() && v.t_exit.is_finite(),
            "{ctx}: visit {k} has no positive length: {v:?}"
        );
        assert!(
            v.t_enter >= ray.t_begin && v.t_exit <= ray.t_end,
            "{ctx}: visit {k} outside [t_begin, t_end]: {v:?}"
        );
        let i = v.index;
        assert!(
            (i.radial as usize) < nr && (i.polar as usize) < np && (i.azimuthal as usize) < na,
            "{ctx}: visit {k} index out of range: {v:?}"
        );
        if v.t_exit - v.t_enter > 16.0 * tol {
            let mid = 0.5 * (v.t_enter + v.t_exit);
            let p = line.at_rel(mid);
            // A ray lying (to rounding) on an angular boundary that f64 cannot represent
            // exactly, such as a cone's generator or a fan's edge, may be classified on
            // either side of it.
            // (Bins 0 and n - 1 of a fan count as neighbours: on a full circle they are.)
            let off = |a: u32, b: u32, n: usize| {
                let d = a.abs_diff(b);
                d.min(n as u32 - d)
            };
            let adjacent = |c: VoxelIndex| {
                c.radial == v.index.radial
                    && off(c.polar, v.index.polar, np) + off(c.azimuthal, v.index.azimuthal, na)
                        == 1
            };
            // Outside a sector's edge counts as a side of it too.
            if cl.angular_margin(p) < 1e-12 && cl.voxel(p).is_none_or(adjacent) {
                continue;
            }
            assert_eq!(
                cl.voxel(p),
                Some(v.index),
                "{ctx}: midpoint {p:?} of visit {k} {v:?} is not in its voxel"
            );
        }
    }
    for (k, w) in visits.windows(2).enumerate() {
        assert!(
            w[1].t_enter >= w[0].t_exit,
            "{ctx}: visits {k} and {} overlap: {:?} {:?}",
            k + 1,
            w[0],
            w[1]
        );
        if w[1].t_enter == w[0].t_exit {
            assert_ne!(
                w[0].index,
                w[1].index,
                "{ctx}: touching visits {k}, {} in one voxel",
                k + 1
            );
        }
    }
    // Gaps (before, between, after the visits) must be outside the grid.
    let Some((t_lo, t_hi)) = sphere_span(grid, ray, &line) else {
        assert!(
            visits.is_empty(),
            "{ctx}: visits but the ray misses the sphere"
        );
        return;
    };
    let mut bounds = vec![t_lo];
    for v in visits {
        bounds.push(v.t_enter);
        bounds.push(v.t_exit);
    }
    bounds.push(t_hi);
    // Ends of gaps are sphere crossings, known to their conditioning in h.
    let slack = shell_slack(grid, &line);
    for g in bounds.chunks(2) {
        let (a, b) = (g[0], g[1]);
        if b - a > 1024.0 * tol + 4.0 * slack {
            let p = line.at_rel(0.5 * (a + b));
            // A gap along an edge with the outside beyond it (to rounding: a ray lying in
            // a sector's bounding plane or cone) may be on either side of it. Edges inside
            // the grid have voxels on both sides, so a gap there is an error.
            if cl.outer_angular_margin(p) < 1e-12 {
                continue;
            }
            assert_eq!(
                cl.voxel(p),
                None,
                "{ctx}: gap [{a:?}, {b:?}] has midpoint {p:?} inside the grid; visits {visits:?}"
            );
        }
    }
}

/// The largest [`LineDD::crossing_bound`] of the shells the line crosses: how far any
/// walker-reported shell crossing may be from the analytic one.
pub fn shell_slack(grid: &SphericalGrid, line: &LineDD) -> f64 {
    grid.radial_edges()
        .iter()
        .map(|&r| {
            let t = line.crossings(r).map_or(0.0, |c| c.0.abs().max(c.1.abs()));
            line.crossing_bound(t, r, false)
        })
        .fold(0.0, f64::max)
}

/// Asserts that consecutive visits all touch (the ray never leaves the grid in between).
#[track_caller]
pub fn assert_contiguous(visits: &[Visit], ctx: &str) {
    for (k, w) in visits.windows(2).enumerate() {
        assert_eq!(
            w[0].t_exit.to_bits(),
            w[1].t_enter.to_bits(),
            "{ctx}: visits {k} and {} do not touch: {:?} {:?}",
            k + 1,
            w[0],
            w[1]
        );
    }
}

/// For a grid with full angular ranges: asserts the visit lengths (summed in
/// double-double) add up to the analytic length of `[t_begin, t_end]` inside the outer
/// sphere and outside the hollow core. Returns the error in ulps of the largest of the
/// chord and the end times (`eps * max`).
///
/// Tolerance: each sphere crossing time the walker reports is `(tau_c + s) * scale`; the
/// closest-approach time `tau_c` is common to both ends of a run and cancels in the
/// length, leaving the two final roundings (half an ulp of each `|t|`), the half-chords
/// (a couple of ulps) and their conditioning in the impact distance. So the bound is
/// `4 eps (|t_a| + |t_b| + length)` per run plus the conditioning terms of
/// [`LineDD::crossing_bound`]; exact `t_begin` / `t_end` ends add nothing.
#[track_caller]
pub fn assert_chord(grid: &SphericalGrid, ray: &Ray, visits: &[Visit], ctx: &str) -> f64 {
    let line = line_dd(ray, grid.center());
    let got = dd_length(visits);
    let r_max = grid.r_max();
    let r0 = grid.radial_edges()[0];
    let speed = line.speed();
    let cond = |r: f64| -> f64 {
        line.half(r)
            .map_or(0.0, |h| 8.0 * EPS * line.h2.f() / (h.f() * speed * speed))
    };
    let Some(half) = line.half(r_max) else {
        assert!(
            visits.is_empty(),
            "{ctx}: visits but the ray misses the sphere"
        );
        return 0.0;
    };
    let t_in = line.tc - half;
    let t_out = line.tc + half;
    let begin = DD::new(ray.t_begin);
    let end = if ray.t_end.is_finite() {
        DD::new(ray.t_end)
    } else {
        t_out
    };
    let lo = if begin > t_in { begin } else { t_in };
    let hi = if end < t_out { end } else { t_out };
    if hi <= lo {
        assert!(visits.is_empty(), "{ctx}: visits outside the range");
        return 0.0;
    }
    // Runs: [lo, hi] minus the core interval.
    let mut runs: Vec<(DD, DD, bool, bool)> = Vec::new(); // (a, b, a on a sphere, b on a sphere)
    let lo_sph = begin <= t_in;
    let hi_sph = end >= t_out;
    match line.half(r0).filter(|_| r0 > 0.0) {
        Some(hc) => {
            let (ca, cb) = (line.tc - hc, line.tc + hc);
            if ca > lo {
                let b = if ca < hi { ca } else { hi };
                runs.push((lo, b, lo_sph, ca < hi));
            }
            if cb < hi {
                let a = if cb > lo { cb } else { lo };
                runs.push((a, hi, cb > lo, hi_sph));
            }
        }
        None => runs.push((lo, hi, lo_sph, hi_sph)),
    }
    let mut want = DD::ZERO;
    let mut tol = 0.0;
    for &(a, b, a_sph, b_sph) in &runs {
        let len = (b - a).f();
        want = want + (b - a);
        let ta = if a_sph { a.f().abs() } else { 0.0 };
        let tb = if b_sph { b.f().abs() } else { 0.0 };
        tol += 4.0 * EPS * (ta + tb + len);
    }
    tol += cond(r_max) + if r0 > 0.0 { cond(r0) } else { 0.0 };
    let err = (got - want).f();
    assert!(
        err.abs() <= tol,
        "{ctx}: visit lengths sum to {:?}, chord is {:?} (diff {err:e}, tol {tol:e}); visits {visits:?}",
        got.f(),
        want.f()
    );
    let scale = runs
        .iter()
        .map(|r| r.0.f().abs().max(r.1.f().abs()))
        .fold(want.f(), f64::max);
    err.abs() / (EPS * scale)
}

// ---------------------------------------------------------------------------------------
// Grids and random numbers.

/// Seed-convention grid with full angular ranges.
pub fn seed_grid(radial: Edges, n_polar: usize, n_azimuthal: usize) -> SphericalGrid {
    SphericalGrid::builder(Convention::Seed)
        .radial(radial)
        .polar(Edges::uniform(0.0, TAU, n_polar))
        .azimuthal(Edges::uniform(0.0, TAU, n_azimuthal))
        .build()
        .unwrap()
}

/// Physics-convention grid with full angular ranges.
pub fn physics_grid(radial: Edges, n_theta: usize, n_phi: usize) -> SphericalGrid {
    SphericalGrid::builder(Convention::Physics)
        .radial(radial)
        .polar(Edges::uniform(0.0, PI, n_theta))
        .azimuthal(Edges::uniform(0.0, TAU, n_phi))
        .build()
        .unwrap()
}

/// SplitMix64: deterministic, dependency-free test randomness.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }

    /// True with probability `p`.
    pub fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }

    /// One of `v`, uniformly.
    pub fn pick<T: Copy>(&mut self, v: &[T]) -> T {
        v[self.below(v.len())]
    }

    /// Uniform on the unit sphere.
    pub fn direction(&mut self) -> DVec3 {
        loop {
            let v = DVec3::new(
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
            );
            let l = v.length();
            if l > 0.1 && l <= 1.0 {
                return v / l;
            }
        }
    }

    /// Uniform in the cube `[-s, s]^3`.
    pub fn in_cube(&mut self, s: f64) -> DVec3 {
        DVec3::new(self.range(-s, s), self.range(-s, s), self.range(-s, s))
    }

    /// Uniform in the ball of radius `r`.
    pub fn in_ball(&mut self, r: f64) -> DVec3 {
        loop {
            let v = DVec3::new(
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
            );
            if v.length_squared() <= 1.0 {
                return v * r;
            }
        }
    }

    /// A ray from outside the sphere `(center, r)` towards a random point inside it,
    /// with a random direction magnitude `2^[-4, 4]`.
    pub fn ray_through_ball(&mut self, center: DVec3, r: f64) -> Ray {
        let target = center + self.in_ball(r);
        let origin = center + self.direction() * r * self.range(1.2, 3.0);
        let dir = (target - origin).normalize() * 2f64.powi(self.below(9) as i32 - 4);
        Ray::new(origin, dir)
    }
}
