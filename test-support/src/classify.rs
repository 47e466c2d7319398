//! The voxel of a point straight from SPEC section 1 ([`Classifier`]: atan2 angles,
//! half-open bins, the top edge of a sector closed, undefined angles taken as 0), independent
//! of the walker. Edges at a multiple of pi/2 (to within 4 ulps) are the exact coordinate
//! half-planes, and a theta edge at pi/2 the plane z = 0 (SPEC section 1).

use crate::*;
use glam::DVec3;
use spherical_traversal::{Convention, SphericalGrid, VoxelIndex};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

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
pub(crate) fn fan_unit(e: f64) -> (f64, f64) {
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

    /// Radial shell of the point at time `t` on `line`, from its squared radius in
    /// double-double: exact where rounding the point to f64 would move it across a shell
    /// (a point 1e-17 inside the outer sphere rounds onto it). Falls back to the f64
    /// radius where the square underflows.
    pub fn radial_bin_on(&self, line: &LineDD, t: f64) -> Option<u32> {
        let r2 = line.r2_at(t);
        if !(r2.hi > 1e-280 && r2.hi.is_finite()) {
            return self.radial_bin(line.at_rel(t).length());
        }
        let sq = |r: f64| DD::new(r) * DD::new(r);
        let n = self.radial.len() - 1;
        if r2 < sq(self.radial[0]) || r2 >= sq(self.radial[n]) {
            return None;
        }
        Some((self.radial.partition_point(|&e| sq(e) <= r2) - 1) as u32)
    }

    /// The voxel of the point at time `t` on `line`: its shell from
    /// [`Classifier::radial_bin_on`], its angles from the point rounded to f64.
    pub fn voxel_on(&self, line: &LineDD, t: f64) -> Option<VoxelIndex> {
        let p = line.at_rel(t);
        Some(VoxelIndex::new(
            self.radial_bin_on(line, t)?,
            self.polar_bin(p)?,
            self.azimuthal_bin(p)?,
        ))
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
