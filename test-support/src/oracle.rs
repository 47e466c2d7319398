//! A second, independent reference walker ("oracle") for the property tests, written for
//! clarity and speed of many cases rather than for the last digit: `f64` (but for the fan
//! planes' crossings), the ray's own time throughout (the exact reference walk, `reference.rs`, works in double-double
//! for the fixed and stiff cases).
//!
//! It shares nothing with the library's walker except the public grid accessors and the
//! event tolerance ([`SphericalGrid::time_tolerance`]), and works in the ray's own time
//! `t` throughout, with points computed directly as `o + t d`:
//!
//! 1. Solve the equation of every boundary surface for all its roots along the ray: the
//!    spheres `|p - c| = r_k`, the planes of the fan edges (the whole plane through the
//!    fan's axis, both half-planes), the theta cones (both nappes; `theta = pi/2` is the
//!    plane `z = cz`). Add the times of closest approach to the centre and to each fan's
//!    axis, where angles jump. Extra candidates are harmless: step 4 only looks at what
//!    lies between them.
//! 2. Keep the candidates inside `[t_begin, t_end]` (with `t_end` and `t_begin` clipped to
//!    the outer sphere) and sort them.
//! 3. Cluster them with the walker's event tolerance `tol`: a time within `tol` of the
//!    current cluster's first time joins it; clusters starting within `tol` after
//!    `t_begin` are `t_begin`, those starting within `tol` before `t_end` are `t_end`.
//! 4. Classify each interval between consecutive clusters by the voxel of a point well
//!    inside it (between the last member of one cluster and the first of the next), from
//!    the point's coordinates alone (radius, `atan2` angles, theta as `acos(z / r)`
//!    computed as `atan2(rho, z)`, half-open bins).
//! 5. Merge consecutive intervals in the same voxel and drop those outside the grid.
//!
//! Step 4 is only right for rays that do not lie in a boundary surface; the property tests
//! use generic rays. The only numerical care taken: discriminants are written in forms
//! without catastrophic cancellation (Lagrange's identity for spheres, an expanded form for
//! cones, whose naive discriminant loses nearly flat and narrow cones), quadratic roots
//! are taken in the stable form, a fan plane's crossing is taken in double-double from the
//! origin's exact offset (its offset and rate cancel for lines starting near the plane or
//! running nearly along it), and a full circle's last fan edge is not a second plane.

use crate::exact::{DD, two_sum};
use glam::{DVec2, DVec3};
use spherical_traversal::{Convention, Ray, SphericalGrid, Visit, VoxelIndex};
use std::f64::consts::{FRAC_PI_2, TAU};

/// The visits of `ray` through `grid`, by the method of the module documentation.
///
/// Panics if the ray is invalid (the oracle is only meant for valid rays).
pub fn walk(grid: &SphericalGrid, ray: &Ray) -> Vec<Visit> {
    let tol = grid
        .time_tolerance(ray)
        .expect("the oracle needs a valid ray");
    let q = ray.origin - grid.center();
    // What rounding `q` left out, for the fans' planes (see `fan_times`).
    let q_lo = DVec3::from_array([0, 1, 2].map(|k| two_sum(ray.origin[k], -grid.center()[k]).1));
    let d = ray.direction;
    let r_max = *grid.radial_edges().last().unwrap();

    // The walk is confined to the outer ball.
    let Some((t_in, t_out)) = sphere_roots(q, d, r_max) else {
        return Vec::new();
    };
    let t_begin = ray.t_begin.max(t_in);
    let t_end = ray.t_end.min(t_out);
    if t_end - t_begin <= tol {
        return Vec::new();
    }

    // Steps 1 and 2.
    let mut times: Vec<f64> = candidate_times(grid, q, q_lo, d)
        .into_iter()
        .filter(|&t| t > t_begin && t < t_end)
        .collect();
    times.sort_by(f64::total_cmp);

    // Step 3.
    let mut clusters = vec![Cluster::at(t_begin)];
    for t in times {
        let current = clusters.last_mut().unwrap();
        if t - current.time <= tol {
            current.last = t;
        } else {
            clusters.push(Cluster::at(t));
        }
    }
    let mut end = Cluster::at(t_end);
    while clusters.len() > 1 && clusters.last().unwrap().time >= t_end - tol {
        end.first = clusters.pop().unwrap().first;
    }
    clusters.push(end);

    // Steps 4 and 5.
    let mut visits: Vec<Visit> = Vec::new();
    let mut previous: Option<VoxelIndex> = None;
    for pair in clusters.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let sample = 0.5 * (a.last + b.first);
        let voxel = classify(grid, ray.origin + sample * d);
        match voxel {
            Some(index) if previous == Some(index) => {
                visits.last_mut().unwrap().t_exit = b.time;
            }
            Some(index) => visits.push(Visit {
                index,
                t_enter: a.time,
                t_exit: b.time,
            }),
            None => {}
        }
        previous = voxel;
    }
    visits
}

/// A cluster of candidate times, reported at `time`; its members span `[first, last]`.
#[derive(Clone, Copy, Debug)]
struct Cluster {
    time: f64,
    first: f64,
    last: f64,
}

impl Cluster {
    fn at(t: f64) -> Self {
        Cluster {
            time: t,
            first: t,
            last: t,
        }
    }
}

/// The two times at which the ray `q + t d` (relative to the centre) meets the sphere of
/// radius `r` around the centre, if it crosses it (a touch is not a crossing).
pub fn sphere_roots(q: DVec3, d: DVec3, r: f64) -> Option<(f64, f64)> {
    // |q + t d|^2 = r^2  <=>  a t^2 + 2 b t + (|q|^2 - r^2) = 0, with discriminant
    // b^2 - a (|q|^2 - r^2) = a r^2 - |q x d|^2 (Lagrange's identity, no cancellation of
    // the large |q|^2 terms for distant origins).
    let a = d.dot(d);
    let b = q.dot(d);
    let disc = a * r * r - q.cross(d).length_squared();
    if disc <= 0.0 {
        return None;
    }
    let half = disc.sqrt();
    Some(((-b - half) / a, (-b + half) / a))
}

/// Every root of every boundary surface along `q + t d` (relative to the centre; `q + q_lo`
/// the origin's offset from the centre exactly), plus the closest approaches to the centre
/// and to the fan axes. Unsorted, any sign of `t`.
pub fn candidate_times(grid: &SphericalGrid, q: DVec3, q_lo: DVec3, d: DVec3) -> Vec<f64> {
    let mut times = Vec::new();

    // Spheres, and the closest approach to the centre (where theta and all fan angles
    // may jump).
    for &r in grid.radial_edges() {
        if r > 0.0
            && let Some((t0, t1)) = sphere_roots(q, d, r)
        {
            times.push(t0);
            times.push(t1);
        }
    }
    times.push(-q.dot(d) / d.dot(d));

    match grid.convention() {
        Convention::Seed => {
            fan_times(grid.polar_edges(), [xy(q), xy(q_lo)], xy(d), &mut times);
            fan_times(grid.azimuthal_edges(), [xz(q), xz(q_lo)], xz(d), &mut times);
        }
        Convention::Physics => {
            cone_times(grid.polar_edges(), q, d, &mut times);
            fan_times(grid.azimuthal_edges(), [xy(q), xy(q_lo)], xy(d), &mut times);
        }
    }
    times.retain(|t| t.is_finite());
    times
}

/// Projection onto the x-y plane (fan around the z axis).
fn xy(v: DVec3) -> DVec2 {
    DVec2::new(v.x, v.y)
}

/// Projection onto the x-z plane (fan around the y axis).
fn xz(v: DVec3) -> DVec2 {
    DVec2::new(v.x, v.z)
}

/// Crossings of the planes (through the fan's axis) of every edge, and the closest
/// approach to the axis, for the projected line `q + t d` (`q = q_hi + q_lo` exactly).
fn fan_times(edges: &[f64], [q, q_lo]: [DVec2; 2], d: DVec2, times: &mut Vec<f64>) {
    // A full circle's last edge is its first: its plane is not computed again from an
    // angle 2 pi away (whose sine and cosine round differently, a second plane a few ulps
    // off the first).
    let distinct = match edges {
        [lo, .., hi] if is_full_circle(*lo, *hi) => &edges[..edges.len() - 1],
        _ => edges,
    };
    for &angle in distinct {
        // The edge's line through the origin has normal (-sin a, cos a). The line's offset
        // from it, `normal . q`, cancels where the line starts near the plane (and then even
        // the rounding of `q` shows), and its rate, `normal . d`, where the line runs nearly
        // along it: both are taken in double-double (from `q` exactly), the time rounded
        // once.
        let (nx, ny) = (DD::new(-angle.sin()), DD::new(angle.cos()));
        let rate = nx * DD::new(d.x) + ny * DD::new(d.y);
        if rate.hi != 0.0 {
            let exact = |k: usize| DD {
                hi: q[k],
                lo: q_lo[k],
            };
            let offset = nx * exact(0) + ny * exact(1);
            times.push(-(offset / rate).f());
        }
    }
    let dd = d.dot(d);
    if dd > 0.0 {
        times.push(-q.dot(d) / dd);
    }
}

/// Crossings of every theta cone (both nappes) along `q + t d`.
fn cone_times(edges: &[f64], q: DVec3, d: DVec3, times: &mut Vec<f64>) {
    for &theta in edges {
        if (theta - FRAC_PI_2).abs() <= 4.0 * f64::EPSILON {
            // The plane z = 0 (to within rounding of the edge).
            if d.z != 0.0 {
                times.push(-q.z / d.z);
            }
            continue;
        }
        // z^2 = cos^2 * r^2  <=>  sin^2 z^2 - cos^2 (x^2 + y^2) = 0 (well conditioned near
        // the poles too): A t^2 + 2 B t + C = 0.
        let (s, c) = theta.sin_cos();
        let (s2, c2) = (s * s, c * c);
        let a = s2 * d.z * d.z - c2 * (d.x * d.x + d.y * d.y);
        let b = s2 * q.z * d.z - c2 * (q.x * d.x + q.y * d.y);
        let cc = s2 * q.z * q.z - c2 * (q.x * q.x + q.y * q.y);
        if a == 0.0 {
            if b != 0.0 {
                times.push(-cc / (2.0 * b));
            }
            continue;
        }
        // B^2 - A C expanded, the s^4 terms cancelling exactly (else the discriminant, and
        // the two nearby roots, are lost for cones near the plane z = 0):
        // B^2 - A C = c^2 (s^2 |dz q_xy - qz d_xy|^2 - c^2 (q_xy x d_xy)^2).
        let w = DVec2::new(d.z * q.x - q.z * d.x, d.z * q.y - q.z * d.y);
        let m = q.x * d.y - q.y * d.x;
        let disc = c2 * (s2 * w.length_squared() - c2 * m * m);
        if disc < 0.0 {
            continue;
        }
        // The stable pair of roots (no cancellation when one root is huge).
        let k = -(b + disc.sqrt().copysign(b));
        times.push(k / a);
        if k != 0.0 {
            times.push(cc / k);
        }
    }
}

/// The voxel containing the point `p`, or `None` outside the grid, by the point's
/// coordinates alone (SPEC section 1).
pub fn classify(grid: &SphericalGrid, p: DVec3) -> Option<VoxelIndex> {
    let v = p - grid.center();
    let r = v.length();
    let radial = radial_bin(grid.radial_edges(), r)?;
    let (polar, azimuthal) = match grid.convention() {
        Convention::Seed => (
            circular_bin(grid.polar_edges(), v.y.atan2(v.x))?,
            circular_bin(grid.azimuthal_edges(), v.z.atan2(v.x))?,
        ),
        Convention::Physics => {
            // theta = acos(z / r), computed as atan2(rho, z): the same angle, but
            // accurate near the poles too (acos loses half the digits there). 0 at the
            // centre.
            let theta = v.x.hypot(v.y).atan2(v.z);
            (
                linear_bin(grid.polar_edges(), theta)?,
                circular_bin(grid.azimuthal_edges(), v.y.atan2(v.x))?,
            )
        }
    };
    Some(VoxelIndex::new(radial, polar, azimuthal))
}

/// Shell of radius `r`: `[r_i, r_{i+1})`; `None` in the hollow core or outside.
fn radial_bin(edges: &[f64], r: f64) -> Option<u32> {
    if r < edges[0] || r >= edges[edges.len() - 1] {
        return None;
    }
    Some(last_edge_at_or_below(edges, r))
}

/// Bin of `x` in a non-periodic range: half-open bins, the top edge closed.
fn linear_bin(edges: &[f64], x: f64) -> Option<u32> {
    let n = edges.len() - 1;
    if x < edges[0] || x > edges[n] {
        None
    } else if x == edges[n] {
        Some(n as u32 - 1)
    } else {
        Some(last_edge_at_or_below(edges, x))
    }
}

/// Bin of the angle `a` (any branch) in an angular range: `a` is first mapped into
/// `[lo, lo + 2 pi)`. A full circle is periodic (no outside).
fn circular_bin(edges: &[f64], a: f64) -> Option<u32> {
    let n = edges.len() - 1;
    let (lo, hi) = (edges[0], edges[n]);
    let a = lo + (a - lo).rem_euclid(TAU);
    if is_full_circle(lo, hi) {
        Some(last_edge_at_or_below(edges, a).min(n as u32 - 1))
    } else {
        linear_bin(edges, a)
    }
}

/// Whether `[lo, hi]` is the full circle, to within a few ulps.
pub fn is_full_circle(lo: f64, hi: f64) -> bool {
    let ulp = f64::EPSILON * TAU.max(lo.abs()).max(hi.abs());
    ((hi - lo) - TAU).abs() <= 8.0 * ulp
}

/// The largest `i` with `edges[i] <= x`, for `x >= edges[0]`.
fn last_edge_at_or_below(edges: &[f64], x: f64) -> u32 {
    let mut i = 0;
    while i + 1 < edges.len() && edges[i + 1] <= x {
        i += 1;
    }
    i as u32
}
