//! A fan axis as the fan family reads it: the ring of its edges' unit vectors.
//!
//! The edges live on a *ring*: the unit vectors of all edges in counter-clockwise order,
//! with extra non-boundary entries so that no gap between neighbours exceeds pi/2 (then
//! "the next edge in the sweep" is always within the half-turn test's reach). Each gap
//! carries its bin, or [`OUTSIDE`] for the part of a sector's circle outside its range.

use super::error::{Axis, GridError};
use super::limits::MAX_ANGLE;
use super::{BoundaryTie, LYING_TOLERANCE};
use crate::simd::angle::APPROX_ATAN2_ERROR;
use crate::simd::{IntTable, Table};
use glam::DVec2;
use std::f64::consts::{FRAC_PI_2, TAU};

/// Bin label of ring gaps outside a sector's range.
pub(crate) const OUTSIDE: i32 = -1;

/// Which two coordinates span the fan's plane (the fan's axis is the third one).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum FanPlane {
    /// Angle `atan2(y, x)`, axis z (seed polar, physics phi).
    Xy,
    /// Angle `atan2(z, x)`, axis y (seed azimuthal).
    Xz,
}

/// `u x v` in 2-D.
#[inline(always)]
pub(crate) fn cross(u: DVec2, v: DVec2) -> f64 {
    u.x * v.y - u.y * v.x
}

/// Unit vector of angle `a`, exact at multiples of pi/2 (so the coordinate planes are
/// represented exactly and rays lying in them are classified exactly).
pub(crate) fn unit_vector(a: f64) -> DVec2 {
    let k = (a / FRAC_PI_2).round();
    if (a - k * FRAC_PI_2).abs() <= 4.0 * f64::EPSILON * a.abs().max(1.0) {
        match (k as i64).rem_euclid(4) {
            0 => DVec2::new(1.0, 0.0),
            1 => DVec2::new(0.0, 1.0),
            2 => DVec2::new(-1.0, 0.0),
            _ => DVec2::new(0.0, -1.0),
        }
    } else {
        let (s, c) = a.sin_cos();
        DVec2::new(c, s)
    }
}

/// Whether `hi - lo` is the full circle, to within a few ulps of 2 pi.
pub(crate) fn is_full_circle(lo: f64, hi: f64) -> bool {
    ((hi - lo) - TAU).abs() <= 8.0 * f64::EPSILON * TAU.max(lo.abs()).max(hi.abs())
}

/// Precomputed ring of one fan axis.
///
/// The ring's tables are three turns long: entry `g + len` is ring position `g` for any
/// `g` in `-len..2 * len`. A line crosses each ring entry at most once, so a walk's ring
/// position, not wrapped as it sweeps, stays within a turn of its start in `0..len`, and
/// every table lookup along the sweep is one index away (no wrapping).
#[derive(Clone, Debug)]
pub(crate) struct FanAxis {
    /// The plane the fan's angle is measured in.
    pub plane: FanPlane,
    /// Number of bins.
    pub n: i32,
    /// Lowest edge (radians).
    pub lo: f64,
    /// Number of ring entries, `len`.
    pub len: i32,
    /// Angle of each ring entry relative to `lo`, in `[0, 2 pi)` (one turn).
    pub ring_rel: Table,
    /// The ring's unit vectors, counter-clockwise from the lowest edge, `x` and `y`
    /// interleaved.
    pub ring: Table,
    /// Bin of the gap from ring entry `g` to entry `g + 1`.
    pub gap_bin: IntTable,
    /// Whether crossing ring entry `g` changes the bin (1) or not (0).
    pub changes: IntTable,
    /// How far (the sine of the angle) a direction may lie off ring entry `g` and still
    /// lie in it: 0 for a coordinate half-plane (exact), [`LYING_TOLERANCE`] otherwise.
    pub slack: Table,
    /// The bin of directions lying in an edge.
    pub tie: BoundaryTie,
    /// Ring position of a sector's top edge (whose own points belong to the last bin).
    pub top: Option<i32>,
    /// Whether every ring entry is a bin boundary (no extra entries to skip).
    pub simple: bool,
    /// Whether every ring gap's bin is its own position (a full circle, no extra entries).
    pub bin_is_gap: bool,
    /// Whether ring entry `g` lies within a gap of `g / len` of the turn (as for uniform
    /// edges), so that the gap of an angle can be guessed by a multiplication.
    pub near_uniform: bool,
    /// `len / 2 pi`, the guess' factor.
    pub gaps_per_radian: f64,
    /// Whether every ring gap is wider than `1000 *` [`APPROX_ATAN2_ERROR`], so that an
    /// angle from `approx_atan2` puts a direction at most one gap from its own.
    pub fast_angle: bool,
    /// Whether the axis is one bin over the full circle: no edge changes the bin, so the
    /// walkers leave the family out (`crate::families::whole`).
    pub whole: bool,
}

/// Three turns of a ring's `values` (see [`FanAxis`]).
fn three_turns<T: Clone>(values: &[T]) -> Vec<T> {
    values.iter().chain(values).chain(values).cloned().collect()
}

impl FanAxis {
    /// Builds the ring for validated, strictly increasing `edges` (radians).
    pub fn new(
        plane: FanPlane,
        edges: &[f64],
        axis: Axis,
        tie: BoundaryTie,
    ) -> Result<Self, GridError> {
        let lo = edges[0];
        let hi = edges[edges.len() - 1];
        if lo.abs().max(hi.abs()) > MAX_ANGLE {
            return Err(GridError::AngleRange {
                axis,
                lo,
                hi,
                reason: "angular edges must lie within [-1024, 1024] radians",
            });
        }
        let periodic = is_full_circle(lo, hi);
        if !periodic && hi - lo > TAU {
            return Err(GridError::AngleRange {
                axis,
                lo,
                hi,
                reason: "the range must not exceed 2 pi",
            });
        }
        let n = edges.len() - 1;
        // Real edges: (angle, relative angle, bin of the gap after it).
        let mut real: Vec<(f64, f64, i32)> = (0..n)
            .map(|j| (edges[j], edges[j] - lo, j as i32))
            .collect();
        if !periodic {
            real.push((hi, hi - lo, OUTSIDE));
        }
        let mut ring = Vec::new();
        let mut ring_rel = Vec::new();
        let mut gap_bin = Vec::new();
        let mut is_real = Vec::new();
        let mut top = None;
        for (i, &(angle, rel, bin)) in real.iter().enumerate() {
            if !periodic && i == n {
                top = Some(ring.len());
            }
            ring.push(unit_vector(angle));
            ring_rel.push(rel);
            gap_bin.push(bin);
            is_real.push(true);
            let next_rel = real.get(i + 1).map_or(TAU, |r| r.1);
            let gap = next_rel - rel;
            let pieces = (gap / FRAC_PI_2).ceil().max(1.0) as usize;
            for p in 1..pieces {
                let r = rel + gap * (p as f64) / (pieces as f64);
                ring.push(unit_vector(lo + r));
                ring_rel.push(r);
                gap_bin.push(bin);
                is_real.push(false);
            }
        }
        let len = ring.len();
        for g in 0..len {
            let nx = (g + 1) % len;
            if cross(ring[g], ring[nx]) <= 0.0 {
                let index = (0..n)
                    .find(|&j| edges[j] - lo >= ring_rel[g])
                    .unwrap_or(n - 1);
                return Err(GridError::EdgesTooClose { axis, index });
            }
        }
        let changes: Vec<i32> = (0..len)
            .map(|g| (gap_bin[(g + len - 1) % len] != gap_bin[g]) as i32)
            .collect();
        let ring_xy: Vec<f64> = ring.iter().flat_map(|e| [e.x, e.y]).collect();
        let slack: Vec<f64> = ring
            .iter()
            .map(|e| {
                let exact = e.x == 0.0 || e.y == 0.0;
                if exact { 0.0 } else { LYING_TOLERANCE }
            })
            .collect();
        Ok(FanAxis {
            plane,
            n: n as i32,
            lo,
            len: len as i32,
            ring: Table::new(three_turns(&ring_xy)),
            gap_bin: IntTable::new(three_turns(&gap_bin)),
            changes: IntTable::new(three_turns(&changes)),
            slack: Table::new(three_turns(&slack)),
            tie,
            simple: changes.iter().all(|&c| c == 1),
            gaps_per_radian: len as f64 / TAU,
            fast_angle: (0..len).all(|g| {
                let next = if g + 1 == len { TAU } else { ring_rel[g + 1] };
                next - ring_rel[g] > 1000.0 * APPROX_ATAN2_ERROR
            }),
            near_uniform: ring_rel
                .iter()
                .enumerate()
                .all(|(g, &r)| (r - g as f64 * TAU / len as f64).abs() < 0.5 * TAU / len as f64),
            bin_is_gap: gap_bin.iter().enumerate().all(|(g, &b)| b == g as i32),
            ring_rel: Table::new(ring_rel),
            top: top.map(|t| t as i32),
            whole: periodic && n == 1,
        })
    }
}
