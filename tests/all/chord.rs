//! Chord length and watertightness (SPEC section 2).
//!
//! For grids with full angular ranges the visits of a ray must cover exactly its chord
//! inside the outer sphere and outside the hollow core: the lengths, summed in
//! double-double (every `t_exit - t_enter` is exact as a two-sum, so the sum telescopes),
//! equal the analytic chord (double-double closest approach and half-chords) to within
//! the bound of `test_support::assert_chord` (a few ulps of the end times and the chord, plus the
//! half-chord's conditioning near tangency). Touching visits share their end time bit for
//! bit, every visit has positive length and an index in range, consecutive visits differ,
//! each visit's midpoint lies in its voxel and each gap's midpoint outside the grid.
//! On top of that, every walk is compared with a brute-force reference walk
//! (`test_support::reference_walk`) for the voxel sequence.

use glam::DVec3;
use spherical_traversal::{Convention, Edges, Ray, SphericalGrid, Visit};
use std::f64::consts::{PI, TAU};
use test_support::{
    DD, Rng, assert_chord, assert_close, assert_contiguous, assert_same_walk, check_invariants,
    dd_length, line_dd, physics_grid, reference_walk, reference_walk_checked, seed_grid,
    seed_grid_at, shell_slack, visit_violations,
};

/// Tolerance for comparing crossing times with the brute-force reference: the reference
/// solves each boundary in plain f64 from the (double-double) closest point, with an
/// error of a few ulps of the grid's crossing time divided by the sine of the incidence
/// angle; random rays meet boundaries at incidences far above 1e-4, so `1e-11` of the
/// grid's time scale (`r_max / |d| + |t_closest|`) is ample while still catching any
/// misplaced crossing. Near tangency a shell crossing is only known to its conditioning
/// in the impact distance (`test_support::shell_slack`), which is added.
fn ref_tol(grid: &SphericalGrid, ray: &Ray) -> f64 {
    let line = line_dd(ray, grid.center());
    1e-11 * (grid.r_max() / line.speed() + line.tc.f().abs()) + 2.0 * shell_slack(grid, &line)
}

/// Walks `ray`, checks invariants, chord (full angular ranges only), contiguity (no
/// hollow core and full ranges) and agreement with the reference. Returns the visits.
fn check_ray(grid: &SphericalGrid, ray: &Ray, full: bool, ctx: &str) -> Vec<Visit> {
    let visits = grid.walk_vec(ray).unwrap();
    check_invariants(grid, ray, &visits, ctx);
    if full {
        assert_chord(grid, ray, &visits, ctx);
        if grid.radial_edges()[0] == 0.0 {
            assert_contiguous(&visits, ctx);
        }
    }
    let want = reference_walk(grid, ray);
    assert_same_walk(&visits, &want, ref_tol(grid, ray), ctx);
    visits
}

fn small_grids() -> Vec<(&'static str, SphericalGrid)> {
    vec![
        (
            "seed 4x4x4 r=10",
            seed_grid(Edges::uniform(0.0, 10.0, 4), 4, 4),
        ),
        (
            "seed hollow [1,2,3,4] x 8 x 6",
            seed_grid(Edges::explicit([1.0, 2.0, 3.0, 4.0]), 8, 6),
        ),
        (
            "seed 7x5x9 centre (1.5,-2.25,0.75)",
            seed_grid_at(
                DVec3::new(1.5, -2.25, 0.75),
                Edges::uniform(0.0, 1.0, 7),
                5,
                9,
            ),
        ),
        (
            "physics log [0.1,10] x 4 x 8",
            physics_grid(Edges::log_spaced(0.1, 10.0, 8), 4, 8),
        ),
        (
            "physics 5x6x10 centre (-3,0.5,2)",
            SphericalGrid::builder(Convention::Physics)
                .center(DVec3::new(-3.0, 0.5, 2.0))
                .radial(Edges::uniform(0.0, 2.5, 5))
                .polar(Edges::uniform(0.0, PI, 6))
                .azimuthal(Edges::uniform(0.0, TAU, 10))
                .build()
                .unwrap(),
        ),
        (
            "physics hollow explicit, 3 x 5",
            physics_grid(Edges::explicit([0.5, 0.75, 1.5, 2.0, 3.25]), 3, 5),
        ),
    ]
}

#[test]
fn chord_and_invariants_on_small_grids() {
    let mut rng = Rng(0x5eed_c0de);
    for (name, grid) in small_grids() {
        let c = grid.center();
        let r = grid.r_max();
        let mut worst: f64 = 0.0;
        for k in 0..300 {
            let ray = rng.ray_through_ball(c, r);
            let ctx = format!("{name}, ray {k} {ray:?}");
            let visits = check_ray(&grid, &ray, true, &ctx);
            let line = line_dd(&ray, c);
            let r0 = grid.radial_edges()[0];
            let h = line.h();
            if h < 0.9 * r && (h - r0).abs() > 0.1 * r0 {
                worst = worst.max(assert_chord(&grid, &ray, &visits, &ctx));
            }
        }
        // Away from tangency the chord is good to 8 ulps of the larger of the chord and
        // the end times (the final roundings of the two end times and of the half-chords).
        assert!(worst <= 8.0, "{name}: worst chord error {worst} ulps");
    }
}

#[test]
fn chord_with_clipped_time_ranges() {
    let mut rng = Rng(0xc11d);
    for (name, grid) in small_grids() {
        let c = grid.center();
        let r = grid.r_max();
        for k in 0..150 {
            let ray = rng.ray_through_ball(c, r);
            let line = line_dd(&ray, c);
            let Some((t_in, t_out)) = line.crossings(r) else {
                continue;
            };
            // Both ends inside the sphere, one end only, or a range missing the sphere.
            let a = t_in + (t_out - t_in) * rng.range(-0.3, 1.0);
            let b = a + (t_out - t_in) * rng.range(0.0, 1.2);
            let clipped = Ray::with_range(ray.origin, ray.direction, a, b);
            let ctx = format!("{name}, ray {k} {clipped:?}");
            let visits = check_ray(&grid, &clipped, true, &ctx);
            if grid.radial_edges()[0] == 0.0 && a > t_in && b < t_out && b - a > 1e-9 {
                // Inside the solid sphere over the whole range: the visits cover it
                // exactly, and the sum telescopes to exactly t_end - t_begin.
                assert_eq!(visits[0].t_enter, a, "{ctx}");
                assert_eq!(visits.last().unwrap().t_exit, b, "{ctx}");
                let sum = dd_length(&visits);
                assert_eq!(sum, DD::new(b) - DD::new(a), "{ctx}");
            }
        }
    }
}

#[test]
fn chord_through_hollow_cores() {
    // Rays aimed into the core: two runs with a gap of exactly the core's chord.
    let grids = [
        seed_grid(Edges::explicit([1.0, 2.0, 3.0, 4.0]), 8, 6),
        physics_grid(Edges::log_spaced(0.1, 10.0, 8), 4, 8),
        physics_grid(Edges::explicit([0.5, 0.75, 1.5, 2.0, 3.25]), 3, 5),
    ];
    let mut rng = Rng(0xc0e);
    for (g, grid) in grids.iter().enumerate() {
        let r0 = grid.radial_edges()[0];
        let r = grid.r_max();
        for k in 0..200 {
            let target = rng.in_ball(0.999 * r0);
            let origin = rng.direction() * r * rng.range(1.1, 2.0);
            let ray = Ray::new(origin, (target - origin) * rng.range(0.1, 10.0));
            let ctx = format!("grid {g}, ray {k} {ray:?}");
            let visits = check_ray(grid, &ray, true, &ctx);
            let line = line_dd(&ray, grid.center());
            let (c_in, c_out) = line.crossings(r0).expect("aimed into the core");
            let gap = visits
                .windows(2)
                .position(|w| w[0].t_exit < w[1].t_enter)
                .expect("a gap at the core");
            assert_eq!(visits[gap].index.radial, 0, "{ctx}");
            assert_eq!(visits[gap + 1].index.radial, 0, "{ctx}");
            let tol_in = line.crossing_bound(c_in, r0, false);
            let tol_out = line.crossing_bound(c_out, r0, false);
            assert_close(visits[gap].t_exit, c_in, tol_in, &ctx);
            assert_close(visits[gap + 1].t_enter, c_out, tol_out, &ctx);
            // Only one gap, and contiguous runs around it.
            assert_contiguous(&visits[..=gap], &ctx);
            assert_contiguous(&visits[gap + 1..], &ctx);
        }
    }
}

#[test]
fn chord_near_tangent_to_the_outer_sphere() {
    // Impact parameter 1 - 10^-k of the radius: the chord is tiny and ill-conditioned
    // in h, and must still match (with the conditioning term of the bound).
    let grids = [
        seed_grid(Edges::uniform(0.0, 3.0, 6), 8, 8),
        physics_grid(Edges::uniform(0.0, 3.0, 6), 8, 8),
    ];
    let mut rng = Rng(0x7a9);
    for grid in &grids {
        for k in 3..=14 {
            for _ in 0..10 {
                let d = rng.direction();
                let mut u = d.any_orthonormal_vector();
                u = (u + d.cross(u) * rng.range(-1.0, 1.0)).normalize();
                let h = 3.0 * (1.0 - 10f64.powi(-k));
                let origin = u * h - d * 5.0;
                let ray = Ray::new(origin, d * 2f64.powi(rng.below(5) as i32 - 2));
                let ctx = format!("k {k}, {ray:?}");
                let line = line_dd(&ray, DVec3::ZERO);
                if line.half(3.0).is_none() {
                    continue;
                }
                let visits = check_ray(grid, &ray, true, &ctx);
                assert!(!visits.is_empty(), "{ctx}");
                assert!(visits.iter().all(|v| v.index.radial == 5), "{ctx}");
            }
        }
    }
}

#[test]
fn chord_and_watertightness_with_1024_bins() {
    let grids = [
        (
            "seed 1024^3",
            seed_grid(Edges::uniform(0.0, 1.0, 1024), 1024, 1024),
        ),
        (
            "physics 1024^3",
            physics_grid(Edges::uniform(0.0, 1.0, 1024), 1024, 1024),
        ),
        (
            "physics log 1024^3 hollow",
            physics_grid(Edges::log_spaced(1e-3, 1.0, 1024), 1024, 1024),
        ),
    ];
    let mut rng = Rng(0x1024);
    for (name, grid) in &grids {
        let mut total = 0usize;
        for k in 0..100 {
            let ray = rng.ray_through_ball(DVec3::ZERO, 1.0);
            let ctx = format!("{name}, ray {k} {ray:?}");
            let visits = check_ray(grid, &ray, true, &ctx);
            total += visits.len();
        }
        // Random chords of the unit ball cross hundreds of boundaries each.
        assert!(total > 100 * 300, "{name}: only {total} visits");
    }
}

#[test]
fn sequences_match_reference_on_sectors() {
    // Sectors (no chord formula): the invariants (gaps outside, midpoints inside) and the
    // reference walk pin the visits down.
    let grids = [
        (
            "seed polar [0, 3pi/2] x az full from -pi/4, hollow",
            SphericalGrid::builder(Convention::Seed)
                .radial(Edges::explicit([0.5, 1.0, 2.0, 4.0]))
                .polar(Edges::explicit([
                    0.0,
                    std::f64::consts::FRAC_PI_2,
                    PI,
                    3.0 * std::f64::consts::FRAC_PI_2,
                ]))
                .azimuthal(Edges::uniform(
                    -std::f64::consts::FRAC_PI_4,
                    TAU - std::f64::consts::FRAC_PI_4,
                    3,
                ))
                .build()
                .unwrap(),
        ),
        (
            "seed polar [-1, 2.5] az [0.5, 6]",
            SphericalGrid::builder(Convention::Seed)
                .radial(Edges::uniform(0.0, 4.0, 5))
                .polar(Edges::uniform(-1.0, 2.5, 7))
                .azimuthal(Edges::uniform(0.5, 6.0, 4))
                .build()
                .unwrap(),
        ),
        (
            "physics theta [0.3, 2.0] phi [-2, 1]",
            SphericalGrid::builder(Convention::Physics)
                .radial(Edges::uniform(0.25, 4.0, 5))
                .polar(Edges::uniform(0.3, 2.0, 4))
                .azimuthal(Edges::uniform(-2.0, 1.0, 5))
                .build()
                .unwrap(),
        ),
        (
            "physics upper hemisphere, phi [0, 4.5]",
            SphericalGrid::builder(Convention::Physics)
                .radial(Edges::uniform(0.0, 4.0, 4))
                .polar(Edges::uniform(0.0, std::f64::consts::FRAC_PI_2, 3))
                .azimuthal(Edges::uniform(0.0, 4.5, 6))
                .build()
                .unwrap(),
        ),
    ];
    let mut rng = Rng(0x5ec7);
    let mut with_gap = 0;
    for (name, grid) in &grids {
        let mut hit = 0;
        for k in 0..300 {
            let ray = rng.ray_through_ball(DVec3::ZERO, 4.0);
            let ctx = format!("{name}, ray {k} {ray:?}");
            let visits = check_ray(grid, &ray, false, &ctx);
            hit += usize::from(!visits.is_empty());
            if visits.windows(2).any(|w| w[0].t_exit < w[1].t_enter) {
                with_gap += 1;
            }
        }
        assert!(hit > 50, "{name}: only {hit} rays hit the sector");
    }
    assert!(
        with_gap > 20,
        "only {with_gap} rays left and re-entered a sector"
    );
}

#[test]
fn chord_with_extreme_log_spaced_shells() {
    // Shells from 1e-12 to 1 (50 log-spaced bins) and from 1e-200: lines passing the
    // centre at 10^-k cross the tiny shells with tiny, well-resolved chords.
    let grids = [
        physics_grid(Edges::log_spaced(1e-12, 1.0, 50), 4, 6),
        seed_grid(Edges::log_spaced(1e-200, 1.0, 40), 3, 5),
    ];
    let mut rng = Rng(0x109);
    let mut compared = 0;
    for (g, grid) in grids.iter().enumerate() {
        for k in [0, 2, 4, 6, 8, 10, 11, 12, 13, 20, 100, 199, 250] {
            for _ in 0..8 {
                let d = rng.direction();
                let h = 10f64.powi(-k) * rng.range(0.5, 1.0);
                let origin = d.any_orthonormal_vector() * h - d * 2.0;
                let ray = Ray::new(origin, d);
                let ctx = format!("grid {g}, h {h:e}: {ray:?}");
                let v = grid.walk_vec(&ray).unwrap();
                check_invariants(grid, &ray, &v, &ctx);
                assert_chord(grid, &ray, &v, &ctx);
                // Shells whose chord is below the event tolerance merge into one
                // transition; the reference merges the same way.
                let (want, ambiguous) = reference_walk_checked(grid, &ray);
                if !ambiguous {
                    assert_same_walk(&v, &want, ref_tol(grid, &ray), &ctx);
                    compared += 1;
                }
                // Radial indices reach down to the innermost shell the line reaches
                // (`r_m <= h`; the rounded origin moves the line: its actual h), unless
                // that shell's chord is below the tolerance.
                let line = line_dd(&ray, DVec3::ZERO);
                let m = grid
                    .radial_edges()
                    .iter()
                    .rposition(|&r| DD::new(r) <= line.hd);
                let m = m.unwrap_or(0).min(grid.shape()[0] - 1);
                let chord_m = line.half(grid.radial_edges()[m + 1]).unwrap().f() * 2.0;
                let lowest = v.iter().map(|x| x.index.radial).min().unwrap() as usize;
                let tol = grid.time_tolerance(&ray).unwrap();
                if chord_m > 4.0 * tol {
                    assert_eq!(lowest, m, "{ctx}");
                } else if chord_m < 0.25 * tol {
                    assert!(lowest > m, "{ctx}");
                }
            }
        }
    }
    assert!(compared > 100, "only {compared} unambiguous rays");
}

#[test]
fn the_invariant_checks_catch_each_kind_of_broken_walk() {
    // A correct walk breaks none; each corruption of it breaks the invariant it targets.
    let grid = seed_grid(Edges::uniform(0.0, 1.0, 4), 4, 4);
    let ray = Ray::with_range(DVec3::new(-2.0, 0.1, 0.2), DVec3::X, 1.5, 2.5);
    let walk = grid.walk_vec(&ray).unwrap();
    assert!(walk.len() >= 3, "{walk:?}");
    assert!(visit_violations(&grid, &ray, &walk).is_empty());
    let kinds = |visits: &[Visit]| -> Vec<&str> {
        visit_violations(&grid, &ray, visits)
            .iter()
            .map(|v| v.kind)
            .collect()
    };
    let broken = |f: &dyn Fn(&mut Vec<Visit>)| {
        let mut w = walk.clone();
        f(&mut w);
        w
    };
    let cases: [(&str, Vec<Visit>); 8] = [
        (
            "t_exit <= t_enter (or NaN)",
            broken(&|w| w[1].t_exit = w[1].t_enter),
        ),
        ("visit t_enter < t_begin", broken(&|w| w[0].t_enter = 1.0)),
        (
            "visit t_exit > t_end",
            broken(&|w| w.last_mut().unwrap().t_exit = 3.0),
        ),
        (
            "non-finite visit time",
            broken(&|w| w[0].t_enter = f64::NEG_INFINITY),
        ),
        ("index out of shape", broken(&|w| w[0].index.azimuthal = 4)),
        ("visits overlap / out of order", broken(&|w| w.swap(0, 1))),
        (
            "touching visits with the same voxel (not maximal)",
            broken(&|w| w[1].index = w[0].index),
        ),
        (
            "more visits than crossings",
            broken(&|w| {
                let v = w[0];
                let (a, b) = (v.t_enter, v.t_exit);
                w.splice(
                    0..1,
                    (0..40).map(|j| {
                        let index = spherical_traversal::VoxelIndex {
                            radial: j % 2,
                            ..v.index
                        };
                        let at = |j: f64| a + (b - a) * j / 40.0;
                        Visit {
                            index,
                            t_enter: at(j as f64),
                            t_exit: at(j as f64 + 1.0),
                        }
                    }),
                );
            }),
        ),
    ];
    for (kind, visits) in &cases {
        assert!(kinds(visits).contains(kind), "{kind}: {:?}", kinds(visits));
    }
}
