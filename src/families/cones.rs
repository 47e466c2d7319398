//! Cones around the z axis (physics theta); `theta = pi/2` is the plane `z = 0`.
//!
//! Along a line, `cos theta = z / r` has at most one interior extremum: the line and the
//! centre span a plane, the direction `p / |p|` moves monotonically along half a great
//! circle, and `z` on a great circle is a sinusoid. So theta is monotone on each side of
//! `s_ext` (the extremum) and the walk is two monotone *phases*, like the shells' inward and
//! outward legs. Crossing edge `theta_k` solves `(z0 + s dz)^2 = c^2 |foot + s d|^2`,
//! `c = cos theta_k`, keeping the root on the right nappe (`sign z = sign c`) in the current
//! phase. The poles (`theta = 0` or `pi` as range limits) are lines, never crossed.
//! A line through the centre has constant theta on each side and jumps there.

use super::{Family, LocalRay};
use crate::grid::error::{Axis, GridError};
use crate::numeric::diff_of_products;
use glam::DVec3;
use std::f64::consts::{FRAC_PI_2, PI};

/// Precomputed theta edges.
#[derive(Clone, Debug)]
pub(crate) struct ConeAxis {
    n: i32,
    /// `cos theta_k`, exact at 0, pi/2 and pi; strictly decreasing.
    cos: Vec<f64>,
    /// Whether edge k is a pole (theta 0 or pi), which no line crosses.
    pole: Vec<bool>,
}

impl ConeAxis {
    /// Builds the cone list for validated, strictly increasing `edges` in `[0, pi]`.
    pub fn new(edges: &[f64], axis: Axis) -> Result<Self, GridError> {
        let lo = edges[0];
        let hi = edges[edges.len() - 1];
        let top = PI + 4.0 * f64::EPSILON * PI;
        if lo < 0.0 || hi > top {
            return Err(GridError::AngleRange {
                axis,
                lo,
                hi,
                reason: "physics theta edges must lie within [0, pi]",
            });
        }
        let cos: Vec<f64> = edges
            .iter()
            .map(|&t| {
                if t == 0.0 {
                    1.0
                } else if t >= PI {
                    -1.0
                } else if (t - FRAC_PI_2).abs() <= 4.0 * f64::EPSILON {
                    0.0
                } else {
                    t.cos()
                }
            })
            .collect();
        if let Some(index) = cos.windows(2).position(|w| w[0] <= w[1]) {
            return Err(GridError::EdgesTooClose { axis, index });
        }
        let pole = cos.iter().map(|&c| c == 1.0 || c == -1.0).collect();
        Ok(ConeAxis {
            n: edges.len() as i32 - 1,
            cos,
            pole,
        })
    }

    /// Bin of the point `p`: `-1` above the first cone (theta below the range), `n` below
    /// the last (theta above it). Half-open bins; the last edge closes the last bin. The
    /// zero vector has theta 0.
    pub fn bin_of(&self, p: DVec3) -> i32 {
        let p = if p == DVec3::ZERO { DVec3::Z } else { p };
        let r = p.length();
        // theta >= theta_k  <=>  z <= cos_k * r; true for a prefix of k.
        let count = self.cos.partition_point(|&c| p.z <= c * r) as i32;
        if count == 0 {
            -1
        } else if count - 1 == self.n {
            if p.z < self.cos[self.n as usize] * r {
                self.n
            } else {
                self.n - 1
            }
        } else {
            count - 1
        }
    }
}

/// The cone family's state along one ray.
#[derive(Clone, Debug)]
pub(crate) struct Cone<'g> {
    axis: &'g ConeAxis,
    z0: f64,
    dz: f64,
    a: f64,
    b: f64,
    h2: f64,
    /// Local time of the extremum of theta (`+inf` if theta is monotone).
    s_ext: f64,
    /// Whether the walk is in the second phase (after `s_ext`).
    second: bool,
    /// Direction of theta in the current phase: +1 increasing, -1 decreasing, 0 none.
    dir: i32,
    idx: i32,
    next: f64,
    /// For a line through the centre: the bin after the jump.
    jump_idx: i32,
}

impl<'g> Cone<'g> {
    /// State at local time `s0`; it may lag by one crossing within rounding of `s0`.
    pub fn new(axis: &'g ConeAxis, ray: &LocalRay, s0: f64) -> Self {
        let foot = ray.foot;
        let d = ray.dir;
        let mut cone = Cone {
            axis,
            z0: foot.z,
            dz: d.z,
            a: ray.a,
            b: ray.b,
            h2: foot.length_squared(),
            s_ext: f64::INFINITY,
            second: false,
            dir: 0,
            idx: 0,
            next: f64::INFINITY,
            jump_idx: 0,
        };
        if cone.h2 == 0.0 {
            // Through the centre: theta of -d before, of d after.
            let s_c = ray.s_closest;
            let after = axis.bin_of(d);
            if s0 < s_c {
                cone.idx = axis.bin_of(-d);
                cone.jump_idx = after;
                if cone.idx != after {
                    cone.next = s_c;
                }
            } else {
                cone.idx = after;
            }
            return cone;
        }
        // d(cos theta)/ds has the sign of (dz h2 - z0 b) - s (a z0 - b dz).
        let slope = diff_of_products(cone.dz, cone.h2, cone.z0, cone.b);
        let k = diff_of_products(cone.a, cone.z0, cone.b, cone.dz);
        cone.idx = axis.bin_of(ray.at(s0));
        if k == 0.0 {
            if slope == 0.0 {
                return cone; // constant theta
            }
            cone.dir = if slope > 0.0 { -1 } else { 1 };
        } else {
            cone.s_ext = slope / k;
            // Before the extremum cos theta moves with sign(k); theta the other way.
            let first_dir = if k > 0.0 { -1 } else { 1 };
            if s0 < cone.s_ext {
                cone.dir = first_dir;
            } else {
                cone.dir = -first_dir;
                cone.second = true;
            }
        }
        cone.find_next();
        cone
    }

    /// The crossing of edge `k` in the current phase, if any.
    #[inline]
    fn root(&self, k: usize) -> Option<f64> {
        let c = self.axis.cos[k];
        let in_phase = |s: f64| {
            if self.second {
                s > self.s_ext
            } else {
                s < self.s_ext
            }
        };
        if c == 0.0 {
            if self.dz == 0.0 {
                return None;
            }
            let s = -self.z0 / self.dz;
            return in_phase(s).then_some(s);
        }
        let c2 = c * c;
        let qa = self.dz * self.dz - c2 * self.a;
        let qb = self.z0 * self.dz - c2 * self.b;
        let qc = self.z0 * self.z0 - c2 * self.h2;
        let disc = diff_of_products(qb, qb, qa, qc);
        if disc < 0.0 {
            return None;
        }
        let q = -(qb + disc.sqrt().copysign(qb));
        let mut best: Option<f64> = None;
        for s in [q / qa, qc / q] {
            if s.is_finite() && (self.z0 + s * self.dz) * c > 0.0 && in_phase(s) {
                best = Some(best.map_or(s, |b: f64| b.min(s)));
            }
        }
        best
    }

    /// Sets `next` to the next crossing, moving to the second phase when the first has
    /// no crossing left.
    fn find_next(&mut self) {
        loop {
            let k = if self.dir > 0 { self.idx + 1 } else { self.idx };
            let crossable =
                self.dir != 0 && (0..=self.axis.n).contains(&k) && !self.axis.pole[k as usize];
            if let Some(s) = crossable.then(|| self.root(k as usize)).flatten() {
                self.next = s;
                return;
            }
            if !self.second && self.s_ext.is_finite() {
                self.second = true;
                self.dir = -self.dir;
                continue;
            }
            self.next = f64::INFINITY;
            return;
        }
    }
}

impl Family for Cone<'_> {
    #[inline]
    fn next(&self) -> f64 {
        self.next
    }

    #[inline]
    fn advance(&mut self) {
        if self.h2 == 0.0 {
            self.idx = self.jump_idx;
            self.next = f64::INFINITY;
            return;
        }
        self.idx += self.dir;
        self.find_next();
    }

    #[inline]
    fn bin(&self) -> i32 {
        self.idx
    }

    #[inline]
    fn bins(&self) -> i32 {
        self.axis.n
    }
}
