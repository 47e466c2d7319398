//! How accurate a walk's times are where a crossing is ill-conditioned (SPEC section 2,
//! "Accuracy"): every time at which a ray's bin of one family changes, against the crossing
//! of that boundary computed to 256 bits from the same `f64` inputs
//! (`test_support::Precise`), for crossings at angles from 0.1 rad down to 1e-13 rad and
//! beyond, of fans (both conventions), cones and nearly tangent shells, and for the cases
//! the fuzzer files as expected (lines through the centre or a fan's axis nearly parallel
//! to a boundary).

use glam::DVec3;
use spherical_traversal::{Edges, Ray, SphericalGrid, Visit, VoxelIndex};
use std::f64::consts::TAU;
use test_support::{Crossing, Precise, Rng, physics_grid, seed_grid};

/// SPEC section 2's bound on the error of a reported crossing time:
/// `ACCURACY * eps * ((r_max / |d|) / sin(alpha) + |t|)`, with `alpha` the angle between the
/// ray and the boundary where it crosses it.
const ACCURACY: f64 = 4.0;

/// The bound for a crossing of `ray` in `grid`.
fn bound(grid: &SphericalGrid, ray: &Ray, c: &Crossing) -> f64 {
    let scale = grid.r_max() / ray.direction.length();
    ACCURACY * f64::EPSILON * (scale / c.sin_angle + c.t.abs())
}

/// A family's bin of a voxel.
type Bin = fn(&VoxelIndex) -> u32;

/// The times at which the walk's bin of one family changes, with the two bins.
fn changes(visits: &[Visit], bin: Bin) -> Vec<(f64, [u32; 2])> {
    visits
        .windows(2)
        .filter(|w| w[0].t_exit == w[1].t_enter && bin(&w[0].index) != bin(&w[1].index))
        .map(|w| (w[0].t_exit, [bin(&w[0].index), bin(&w[1].index)]))
        .collect()
}

/// Checks a walk against the exact crossings of the boundary between bins `k - 1` and
/// `k` of one family: each change between those bins within the bound of a crossing, and
/// each crossing inside the walk's span met by a change of the family's bin within its
/// bound (a line through the centre or an axis crosses several boundaries there at
/// once), unless that bound reaches past the span's end (the crossing may then fall
/// outside the grid). Returns the largest error of a change over its bound.
#[track_caller]
fn worst(grid: &SphericalGrid, ray: &Ray, bin: Bin, k: usize, exact: &[Crossing]) -> f64 {
    let visits = grid.walk_vec(ray).unwrap();
    let all = changes(&visits, bin);
    let ctx = || format!("{ray:?}: changes {all:?}, exact {exact:?}");
    let ratio = |t: f64, c: &Crossing| (t - c.t).abs() / bound(grid, ray, c);
    let k = k as u32;
    let mut worst: f64 = 0.0;
    for &(t, _) in all
        .iter()
        .filter(|(_, b)| b.contains(&k) && b.contains(&(k - 1)))
    {
        let best = exact
            .iter()
            .map(|c| ratio(t, c))
            .fold(f64::INFINITY, f64::min);
        assert!(
            best <= 1.0,
            "{}: a change {best:.2} times the bound from every crossing",
            ctx()
        );
        worst = worst.max(best);
    }
    let (start, end) = (visits[0].t_enter, visits[visits.len() - 1].t_exit);
    for c in exact.iter().filter(|c| (start..=end).contains(&c.t)) {
        let met = all.iter().any(|&(t, _)| ratio(t, c) <= 1.0);
        let may_leave = bound(grid, ray, c) >= (c.t - start).min(end - c.t);
        assert!(met || may_leave, "{}: crossing {c:?} not met", ctx());
    }
    worst
}

/// The unit generator of the cone of polar angle `theta` at azimuth `(cos, sin)`, and
/// the cone's unit normal there (towards increasing theta).
fn on_cone(theta: f64, (cos, sin): (f64, f64)) -> (DVec3, DVec3) {
    let (st, ct) = theta.sin_cos();
    (
        DVec3::new(st * cos, st * sin, ct),
        DVec3::new(ct * cos, ct * sin, -st),
    )
}

/// Random unit vector in the plane of the unit vectors `u` and `v`.
fn in_plane(rng: &mut Rng, u: DVec3, v: DVec3) -> DVec3 {
    let a = rng.range(0.0, TAU);
    u * a.cos() + v * a.sin()
}

/// Rays per angle.
const SAMPLES: usize = 40;

/// The angles of the sweeps: 1e-1 down to 1e-13 rad.
const ANGLES: [f64; 7] = [1e-1, 1e-3, 1e-5, 1e-7, 1e-9, 1e-11, 1e-13];

#[test]
fn fan_crossings_at_small_angles_are_within_the_bound() {
    let mut rng = Rng(11);
    let mut worst_seen: f64 = 0.0;
    // Physics phi planes about z (axes x, y) and seed azimuthal planes about y (x, z).
    let cases = [
        (physics_grid(Edges::uniform(0.0, 1.0, 1), 1, 7), (0, 1)),
        (seed_grid(Edges::uniform(0.0, 1.0, 1), 1, 7), (0, 2)),
    ];
    for (grid, (a, b)) in &cases {
        let edges = grid.azimuthal_edges().to_vec();
        for &alpha in &ANGLES {
            for _ in 0..SAMPLES {
                let k = 1 + rng.below(6);
                let phi = edges[k];
                let axis = |x: f64, y: f64| {
                    let mut p = DVec3::ZERO;
                    p[*a] = x;
                    p[*b] = y;
                    p
                };
                let out = axis(phi.cos(), phi.sin());
                let normal = axis(-phi.sin(), phi.cos());
                let along = DVec3::ONE - axis(1.0, 1.0);
                let p = out * rng.range(0.3, 0.7) + along * rng.range(-0.3, 0.3);
                let d = in_plane(&mut rng, out, along) * alpha.cos() + normal * alpha.sin();
                let ray = Ray::new(p - 2.0 * d, d);
                let exact: Vec<Crossing> = Precise::new(&ray, grid.center())
                    .plane((*a, *b), phi)
                    .into_iter()
                    .collect();
                worst_seen = worst_seen.max(worst(grid, &ray, |v| v.azimuthal, k, &exact));
            }
        }
    }
    eprintln!("fans: worst error {worst_seen:.3} of the bound");
}

#[test]
fn cone_crossings_at_small_angles_are_within_the_bound() {
    // Lines tilted by `alpha` off a cone's generator cross it once near the chosen point
    // (and pass within about `alpha` of the centre).
    let mut rng = Rng(12);
    let mut worst_seen: f64 = 0.0;
    let grid = physics_grid(Edges::uniform(0.0, 1.0, 1), 5, 1);
    let edges = grid.polar_edges().to_vec();
    for &alpha in &ANGLES {
        for _ in 0..SAMPLES {
            let k = 1 + rng.below(4);
            let theta = edges[k];
            let psi = rng.range(0.0, TAU);
            let (g, n) = on_cone(theta, (psi.cos(), psi.sin()));
            let p = g * rng.range(0.4, 0.8);
            let sense = if rng.chance(0.5) { 1.0 } else { -1.0 };
            let d = g * sense * alpha.cos() + n * alpha.sin();
            let ray = Ray::new(p - 0.25 * d, d);
            let exact = Precise::new(&ray, grid.center()).cone(theta);
            worst_seen = worst_seen.max(worst(&grid, &ray, |v| v.polar, k, &exact));
        }
    }
    eprintln!("cones: worst error {worst_seen:.3} of the bound");
}

#[test]
fn nearly_tangent_shell_crossings_are_within_the_bound() {
    let mut rng = Rng(13);
    let mut worst_seen: f64 = 0.0;
    let grid = physics_grid(Edges::uniform(0.0, 1.0, 4), 1, 1);
    for eta in [1e-2, 1e-4, 1e-6, 1e-8, 1e-10, 1e-12, 1e-14] {
        for _ in 0..SAMPLES {
            // An inner shell (the outer sphere's crossings begin and end the walk).
            let k = 1 + rng.below(3);
            let r = grid.radial_edges()[k];
            let d = in_plane(&mut rng, DVec3::X, DVec3::new(0.0, 0.6, 0.8));
            let side = d.any_orthonormal_vector();
            let foot = side * r * (1.0 - eta);
            let ray = Ray::new(foot - 2.0 * d, d);
            let exact = Precise::new(&ray, grid.center()).sphere(r);
            worst_seen = worst_seen.max(worst(&grid, &ray, |v| v.radial, k, &exact));
        }
    }
    eprintln!("shells: worst error {worst_seen:.3} of the bound");
}

#[test]
fn the_fuzzers_ill_conditioned_crossings_are_within_the_bound() {
    // Filed as expected by the fuzzer (seed 20261223): a line through a fan's axis nearly
    // parallel to an edge's plane, whose crossing the walker places at 1.866 and the
    // tests' plain-f64 reference walk at 1.524.
    let grid = SphericalGrid::builder(spherical_traversal::Convention::Seed)
        .radial(Edges::uniform(0.0, 3.5681192317649e44, 6))
        .polar(Edges::explicit(vec![
            0.0,
            1.5341871259903392,
            5.41046293800021,
            TAU,
        ]))
        .azimuthal(Edges::uniform(6.112102257358934, 12.39528756453852, 1))
        .build()
        .unwrap();
    let ray = Ray::with_range(
        DVec3::new(
            3.160343264764657e44,
            -3.766792142121946e44,
            -2.0297496729163808e44,
        ),
        DVec3::new(
            -1.6933432104262588e44,
            2.0182845230972622e44,
            -7.486771730735127e43,
        ),
        0.4228817311013786,
        3.559433848627564,
    );
    let exact: Vec<Crossing> = Precise::new(&ray, grid.center())
        .plane((0, 1), grid.polar_edges()[2])
        .into_iter()
        .collect();
    worst(&grid, &ray, |v| v.polar, 2, &exact);

    // A line within 1e-16 of the centre whose outbound direction lies within about 1e-16
    // rad of a cone (as the fuzzer's case through the centre).
    let grid = physics_grid(Edges::uniform(0.0, 1.0, 2), 6, 4);
    for k in 1..6 {
        let theta = grid.polar_edges()[k];
        let (g, n) = on_cone(theta, (0.6, 0.8));
        let d = g + n * 1e-16;
        let ray = Ray::new(g * 0.3 - 0.8 * d + n * 1e-17, d);
        let exact = Precise::new(&ray, grid.center()).cone(theta);
        worst(&grid, &ray, |v| v.polar, k, &exact);
    }
}
