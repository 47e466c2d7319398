//! Stiff and extreme cases of the walk (SPEC section 2): through the centre, tangent and
//! nearly tangent rays, far origins, extreme direction magnitudes, extreme grid sizes and
//! positions, rays starting or ending on boundaries, rays along the axes, in boundary
//! planes and grazing them, the physics convention's special lines, and sectors.
//!
//! Expected voxel sequences are written out where they are known analytically (the bins
//! from `atan2` of the direction or of points, the half-open rule), with crossing times
//! from the double-double closest approach (`test_support::LineDD`). Where a sequence is not
//! written out, the walk is checked against the invariants, the analytic chord, the
//! brute-force reference (`test_support::reference_walk`) and the same line expressed
//! differently (origin moved along the line, direction scaled, grid moved or scaled).

use glam::DVec3;
use spherical_traversal::{Convention, Edges, Ray, SphericalGrid, Visit, VoxelIndex};
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI, TAU};
use test_support::{
    Classifier, DD, EPS, LineDD, Rng, ThetaBins, assert_chord, assert_close, assert_contiguous,
    assert_same_walk, check_invariants, fan_angle, line_dd, physics_grid, reference_walk,
    reference_walk_checked, seed_grid, shell_slack, theta_of, two_sum, voxel_at,
};

fn vi(r: u32, p: u32, a: u32) -> VoxelIndex {
    VoxelIndex::new(r, p, a)
}

fn indices(visits: &[Visit]) -> Vec<[u32; 3]> {
    visits.iter().map(|v| v.index.to_array()).collect()
}

/// Bound for a time the walker computes from a shell or plane crossing of a
/// well-conditioned ray: 8 ulps of `|t|` and of the grid's crossing time `r_max / |d|`
/// (the closest-approach time, the half-chord or plane offset and the final sum each
/// round once or twice).
fn time_bound(t: f64, r_max: f64, speed: f64) -> f64 {
    8.0 * EPS * (t.abs() + r_max / speed)
}

/// Asserts the walk of `ray` has exactly the voxels `want` (with their times, each to
/// within `time_bound`) and passes the invariants.
#[track_caller]
fn assert_walk(grid: &SphericalGrid, ray: &Ray, want: &[(VoxelIndex, f64, f64)], ctx: &str) {
    let got = grid.walk_vec(ray).unwrap();
    let speed = ray.direction.length();
    let r = grid.r_max();
    let want_idx: Vec<[u32; 3]> = want.iter().map(|w| w.0.to_array()).collect();
    assert_eq!(indices(&got), want_idx, "{ctx}: voxels; got {got:?}");
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        assert_close(
            g.t_enter,
            w.1,
            time_bound(w.1, r, speed),
            &format!("{ctx}: visit {k} t_enter"),
        );
        assert_close(
            g.t_exit,
            w.2,
            time_bound(w.2, r, speed),
            &format!("{ctx}: visit {k} t_exit"),
        );
    }
    check_invariants(grid, ray, &got, ctx);
}

/// The 4 x 4 x 4 seed grid of radius 4: shells at 0,1,2,3,4, planes at multiples of pi/2.
fn grid444(convention: Convention) -> SphericalGrid {
    let polar = match convention {
        Convention::Seed => Edges::uniform(0.0, TAU, 4),
        Convention::Physics => Edges::uniform(0.0, PI, 4),
    };
    SphericalGrid::builder(convention)
        .radial(Edges::uniform(0.0, 4.0, 4))
        .polar(polar)
        .azimuthal(Edges::uniform(0.0, TAU, 4))
        .build()
        .unwrap()
}

/// Times `t0 -/+ sqrt(r^2 - h2)` for unit speed along an axis (h2 exact).
fn axis_crossing(t0: f64, r: f64, h2: f64, sign: f64) -> f64 {
    let half = (DD::new(r) * DD::new(r) - DD::new(h2)).sqrt();
    (DD::new(t0) + DD::new(sign) * half).f()
}

/// The expected walk of a unit-speed axis-aligned ray whose closest approach (impact
/// distance `sqrt(h2)` < 1) is at `t0`, in the 4-shell grid, with the angular bins
/// `before` / `after` the closest approach (which is also where the planes are crossed).
fn axis_walk(
    t0: f64,
    h2: f64,
    before: (u32, u32),
    after: (u32, u32),
) -> Vec<(VoxelIndex, f64, f64)> {
    let t = |r: f64, s: f64| {
        if r == 0.0 {
            t0
        } else {
            axis_crossing(t0, r, h2, s)
        }
    };
    let mut w = Vec::new();
    for i in (0..4u32).rev() {
        let (a, b) = (
            t(f64::from(i + 1), -1.0),
            if i == 0 { t0 } else { t(f64::from(i), -1.0) },
        );
        w.push((vi(i, before.0, before.1), a, b));
    }
    for i in 0..4u32 {
        let (a, b) = (
            if i == 0 { t0 } else { t(f64::from(i), 1.0) },
            t(f64::from(i + 1), 1.0),
        );
        w.push((vi(i, after.0, after.1), a, b));
    }
    w
}

/// The expected walk of `o = -k d` (exactly through the centre at `t = k`) in a grid of
/// radial edges `r`: shells N-1..0 with the angles of `-d`, then 0..N-1 with those of `d`.
fn through_centre_expected(
    grid: &SphericalGrid,
    d: DVec3,
    k: f64,
    before: (u32, u32),
    after: (u32, u32),
) -> Vec<(VoxelIndex, f64, f64)> {
    let r = grid.radial_edges();
    let n = r.len() - 1;
    let len = line_dd(&Ray::new(-d * k, d), DVec3::ZERO).len;
    let t = |ri: f64, s: f64| (DD::new(k) + DD::new(s) * DD::new(ri) / len).f();
    let mut w = Vec::new();
    for i in (0..n).rev() {
        w.push((
            vi(i as u32, before.0, before.1),
            t(r[i + 1], -1.0),
            t(r[i], -1.0),
        ));
    }
    for i in 0..n {
        w.push((
            vi(i as u32, after.0, after.1),
            t(r[i], 1.0),
            t(r[i + 1], 1.0),
        ));
    }
    if before == after {
        let merged = (w[n - 1].0, w[n - 1].1, w[n].2);
        w.splice(n - 1..=n, [merged]);
    }
    w
}

/// `k = 2^m` with `k |d| >= 2 r_max`, so `-k d` is exact and outside the grid.
fn start_factor(d: DVec3, r_max: f64) -> f64 {
    2f64.powi((2.0 * r_max / d.length()).log2().ceil() as i32)
}

fn bins_of(cl: &Classifier, p: DVec3) -> (u32, u32) {
    (cl.polar_bin(p).unwrap(), cl.azimuthal_bin(p).unwrap())
}

/// Near rays with dyadic coordinates, chosen so that `o - 2^m d` is exact for m <= 42 and
/// their crossings are well separated.
fn near_rays() -> Vec<Ray> {
    [
        (
            DVec3::new(-6.0, 0.40625, 0.15625),
            DVec3::new(1.0, 0.0625, -0.03125),
        ),
        (
            DVec3::new(5.5, -1.25, 0.75),
            DVec3::new(-1.0, 0.125, 0.0625),
        ),
        (
            DVec3::new(0.375, -7.0, 1.125),
            DVec3::new(0.0625, 1.0, -0.125),
        ),
        (DVec3::new(1.5, 0.5, 6.0), DVec3::new(-0.25, -0.1875, -1.0)),
        (DVec3::new(-5.0, -3.0, -4.0), DVec3::new(0.75, 0.5, 0.625)),
    ]
    .into_iter()
    .map(|(o, d)| Ray::new(o, d))
    .collect()
}

fn exact_shift(o: DVec3, d: DVec3, k: f64) -> DVec3 {
    let f = o - d * k;
    for (a, b) in [(o.x, d.x), (o.y, d.y), (o.z, d.z)] {
        assert_eq!(
            two_sum(a, -(b * k)).1,
            0.0,
            "shift of {o:?} by {k} not exact"
        );
    }
    f
}

mod cones_and_fan_axes;
mod extreme_grids;
mod far_and_fast;
mod on_boundaries;
mod planes_and_axes;
mod sectors;
mod tangent;
mod through_centre;
