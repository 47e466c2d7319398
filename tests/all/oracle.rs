//! The scalar walker against an independent plain-`f64` walker (`test_support::oracle`),
//! on random grids and rays of both conventions.
//!
//! # Properties
//! * `seed_walker_matches_oracle`, `physics_walker_matches_oracle` (10 000 cases each):
//!   random grids (solid and hollow, uniform / log / irregular radial edges, full circles,
//!   narrow sectors, sectors wider than pi or straddling 0, 1 to 20 bins per axis, any
//!   centre and scale) and random rays (from inside, near or far; aimed into the grid, at
//!   the ball or anywhere; speeds over 8 decades; `[0, inf)`, `[b, inf)` and finite ranges).
//! * `physics_walker_matches_oracle_near_the_poles`, `..._on_nearly_flat_cones` (4 000
//!   each): theta edges 1e-7 to 1e-2 rad from a pole with rays aimed near the axis, and
//!   theta edges 1e-14.5 to 1e-4 rad off the equator (they found the two cone regressions
//!   at the end of this file).
//! * `random_cases_are_a_useful_mix` checks the generators: hits and misses, rays
//!   starting inside, walks with gaps, long walks.
//!
//! Set `PROPTEST_CASES` for a deeper search (a million cases per property take about 25 s
//! on two cores).
//!
//! # What is compared
//! * the walk's own invariants (SPEC section 2): positive lengths within `[t_begin, t_end]`,
//!   in order, and touching visits in different voxels;
//! * the voxel sequence, exactly, except where crossings lie within the oracle's error of
//!   each other: such a ray passes if the sequences agree once visits shorter than
//!   [`time_agreement`] are dropped, and the walk's first `t_enter`, last `t_exit` and
//!   time inside the grid agree to within that slack per visit (about one case in
//!   300 000 is such a ray);
//! * every `t_enter` / `t_exit`, to within [`time_agreement`];
//! * watertightness: where the oracle's visits touch, the walker's `t_exit` equals the next
//!   `t_enter` bit for bit; where the oracle has a gap, the walker has one too;
//! * `t_begin` / a finite `t_end` reported bit for bit when the ray starts / ends inside the
//!   grid.
//!
//! # Time tolerance
//! Times must agree to `TIME_AGREEMENT * (r_max / |d| + |t|)`, `TIME_AGREEMENT = 3e-11`:
//! relative to the time the ray takes to cross the grid and to the magnitude of `t` itself,
//! since every crossing time carries an absolute error of a few ulps of both. The walker
//! claims a few ulps (its own event tolerance is `32 eps` of the same scale, 7e-15), so the
//! slack is for the oracle, which solves the surface equations in the original frame: for
//! an origin at distance `D` from the centre its roots lose up to a factor `(D / r_max)^2`
//! to cancellation (`D <= 31 r_max` here), more for grazing or nearly tangent crossings.
//! Over a million cases of each of the four properties the largest disagreement was
//! `5.6e-12` of that scale; `3e-11` leaves a margin of five, while a real error (a wrong
//! root, a missed or extra crossing) shows up at the scale of a bin, `>= 1e-3` of the grid.

use glam::DVec3;
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::TestRunner;
use spherical_traversal::{Convention, Edges, Ray, SphericalGrid, Visit};
use std::f64::consts::{FRAC_PI_2, PI};
use test_support::strategies::{
    RaySpec, config, grid_spec, grid_spec_with, near_pole_theta_edges, nearly_flat_theta_edges,
    ray_spec, ray_spec_near_axis,
};
use test_support::{GridSpec, SEED_EXAMPLES, oracle, seed_document_grid};

/// See the module documentation.
const TIME_AGREEMENT: f64 = 3e-11;

/// The largest difference allowed between the walker's and the oracle's time `t`.
fn time_agreement(grid: &SphericalGrid, ray: &Ray, t: f64) -> f64 {
    TIME_AGREEMENT * (grid.r_max() / ray.direction.length() + t.abs())
}

/// Compares the walker with the oracle on one ray; the error describes the first mismatch.
fn compare(grid: &SphericalGrid, ray: &Ray) -> Result<(), String> {
    let expected = oracle::walk(grid, ray);
    let got = grid
        .walk_vec(ray)
        .map_err(|e| format!("walker error {e:?}"))?;
    let describe = || format!("\n  oracle: {}\n  walker: {}", show(&expected), show(&got));
    walk_invariants(ray, &got).map_err(|m| format!("{m}{}", describe()))?;
    let e_idx: Vec<_> = expected.iter().map(|v| v.index.to_array()).collect();
    let g_idx: Vec<_> = got.iter().map(|v| v.index.to_array()).collect();
    if e_idx != g_idx {
        // Crossings within the oracle's own error of each other (near a fan's axis phi
        // sweeps through several bins in 1e-13 of the scale) may cluster differently in
        // the two: accept the difference only if it vanishes once visits shorter than the
        // time agreement are dropped (a real error is the size of a bin), and if the
        // walk's start, end and time inside the grid still agree.
        let short = |x: &Visit| x.dt() < time_agreement(grid, ray, x.t_enter);
        let coarse = |v: &[Visit]| {
            let mut out: Vec<[u32; 3]> = Vec::new();
            for x in v.iter().filter(|x| !short(x)) {
                let i = x.index.to_array();
                if out.last() != Some(&i) {
                    out.push(i);
                }
            }
            out
        };
        if coarse(&expected) != coarse(&got) {
            return Err(format!("voxel sequences differ{}", describe()));
        }
        let dropped = expected.iter().chain(&got).filter(|x| short(x)).count();
        let span = |v: &[Visit]| match (v.first(), v.last()) {
            (Some(a), Some(b)) => [a.t_enter, b.t_exit, v.iter().map(Visit::dt).sum()],
            _ => [0.0; 3],
        };
        let (e, g) = (span(&expected), span(&got));
        for (k, name) in ["first t_enter", "last t_exit", "time inside"]
            .iter()
            .enumerate()
        {
            let allowed = time_agreement(grid, ray, e[1]) * (2 + dropped + expected.len()) as f64;
            if (e[k] - g[k]).abs() > allowed {
                return Err(format!(
                    "{name} {:?} differs from the oracle's {:?} by more than {allowed:e}{}",
                    g[k],
                    e[k],
                    describe()
                ));
            }
        }
        return Ok(());
    }
    for (i, (e, g)) in expected.iter().zip(&got).enumerate() {
        for (name, te, tg) in [
            ("t_enter", e.t_enter, g.t_enter),
            ("t_exit", e.t_exit, g.t_exit),
        ] {
            let allowed = time_agreement(grid, ray, te);
            if (te - tg).abs() > allowed {
                return Err(format!(
                    "visit {i}: {name} {tg:?} differs from the oracle's {te:?} by {:e} > {allowed:e}{}",
                    (te - tg).abs(),
                    describe()
                ));
            }
        }
    }
    for i in 1..got.len() {
        let (e0, e1) = (&expected[i - 1], &expected[i]);
        let (g0, g1) = (&got[i - 1], &got[i]);
        if e0.t_exit == e1.t_enter {
            if g0.t_exit.to_bits() != g1.t_enter.to_bits() {
                return Err(format!(
                    "visits {} and {i} are not watertight{}",
                    i - 1,
                    describe()
                ));
            }
        } else if g0.t_exit >= g1.t_enter {
            return Err(format!(
                "no gap between visits {} and {i}{}",
                i - 1,
                describe()
            ));
        }
    }
    if let (Some(e), Some(g)) = (expected.first(), got.first())
        && e.t_enter == ray.t_begin
        && g.t_enter.to_bits() != ray.t_begin.to_bits()
    {
        return Err(format!("the walk does not start at t_begin{}", describe()));
    }
    if let (Some(e), Some(g)) = (expected.last(), got.last())
        && e.t_exit == ray.t_end
        && g.t_exit.to_bits() != ray.t_end.to_bits()
    {
        return Err(format!("the walk does not end at t_end{}", describe()));
    }
    Ok(())
}

/// SPEC section 2's invariants of a walk that need no reference: positive lengths within
/// `[t_begin, t_end]`, in order, and touching visits in different voxels (a stay in one
/// voxel is one visit).
fn walk_invariants(ray: &Ray, visits: &[Visit]) -> Result<(), String> {
    for (i, v) in visits.iter().enumerate() {
        if v.t_exit.partial_cmp(&v.t_enter) != Some(std::cmp::Ordering::Greater) {
            return Err(format!("visit {i} has t_exit <= t_enter"));
        }
        if v.t_enter < ray.t_begin || v.t_exit > ray.t_end {
            return Err(format!("visit {i} lies outside [t_begin, t_end]"));
        }
    }
    for (i, w) in visits.windows(2).enumerate() {
        if w[1].t_enter < w[0].t_exit {
            return Err(format!("visits {i} and {} overlap", i + 1));
        }
        if w[1].t_enter == w[0].t_exit && w[1].index == w[0].index {
            return Err(format!("touching visits {i} and {} of one voxel", i + 1));
        }
    }
    Ok(())
}

/// The comparison rejects a walk whose stay in one voxel is split into two touching visits
/// (which the coarse comparison alone would accept) and one that leaves `[t_begin, t_end]`.
#[test]
fn the_comparison_rejects_split_visits_and_visits_out_of_range() {
    let grid = seed_document_grid();
    let ray = Ray::with_range(DVec3::splat(-13.0), DVec3::ONE, 0.0, 30.0);
    let visits = grid.walk_vec(&ray).unwrap();
    assert_eq!(walk_invariants(&ray, &visits), Ok(()));
    let mut split = visits.clone();
    let v = split[2];
    let mid = 0.5 * (v.t_enter + v.t_exit);
    split[2].t_exit = mid;
    split.insert(3, Visit { t_enter: mid, ..v });
    assert!(walk_invariants(&ray, &split).is_err());
    let mut late = visits.clone();
    late.last_mut().unwrap().t_exit = 30.5;
    assert!(walk_invariants(&ray, &late).is_err());
}

fn show(visits: &[Visit]) -> String {
    let parts: Vec<String> = visits
        .iter()
        .map(|v| {
            let [i, j, k] = v.index.to_array();
            format!("({i},{j},{k}) [{:?}, {:?}]", v.t_enter, v.t_exit)
        })
        .collect();
    if parts.is_empty() {
        "(no visits)".into()
    } else {
        parts.join("\n          ")
    }
}

// ---------------------------------------------------------------------------------------
// The seed document's examples, through the oracle.

#[test]
fn oracle_reproduces_first_seed_example() {
    let grid = seed_document_grid();
    let ray = SEED_EXAMPLES[0].ray();
    let visits = oracle::walk(&grid, &ray);
    let seed: Vec<[u32; 3]> = visits.iter().map(|v| v.index.to_seed(4)).collect();
    assert_eq!(seed, SEED_EXAMPLES[0].voxels);
    // Shell r is crossed at 13 -/+ r / sqrt(3), the centre at 13.
    let s3 = 3f64.sqrt();
    let crossings = [-10.0, -7.5, -5.0, -2.5, 0.0, 2.5, 5.0, 7.5, 10.0].map(|r| 13.0 + r / s3);
    for (i, v) in visits.iter().enumerate() {
        approx::assert_relative_eq!(v.t_enter, crossings[i], max_relative = 1e-14);
        approx::assert_relative_eq!(v.t_exit, crossings[i + 1], max_relative = 1e-14);
    }
    compare(&grid, &ray).unwrap();
}

#[test]
fn oracle_reproduces_second_seed_example() {
    let grid = seed_document_grid();
    let ray = SEED_EXAMPLES[1].ray();
    let visits = oracle::walk(&grid, &ray);
    let seed: Vec<[u32; 3]> = visits.iter().map(|v| v.index.to_seed(4)).collect();
    assert_eq!(seed, SEED_EXAMPLES[1].voxels);
    compare(&grid, &ray).unwrap();
}

/// The oracle's classification on a few points whose voxels are obvious.
#[test]
fn oracle_classifies_by_coordinates() {
    let grid = SphericalGrid::builder(Convention::Physics)
        .center(DVec3::new(1.0, 2.0, 3.0))
        .radial(Edges::explicit([0.5, 1.0, 2.0]))
        .polar(Edges::uniform(0.0, PI, 4))
        .azimuthal(Edges::uniform(-FRAC_PI_2, FRAC_PI_2, 2))
        .build()
        .unwrap();
    let at = |x: f64, y: f64, z: f64| {
        oracle::classify(&grid, grid.center() + DVec3::new(x, y, z)).map(|v| v.to_array())
    };
    assert_eq!(at(0.1, 0.1, 0.1), None); // hollow core
    assert_eq!(at(1.5, 0.1, 0.1), Some([1, 1, 1])); // theta just below pi/2, phi > 0
    assert_eq!(at(0.7, -0.1, -0.3), Some([0, 2, 0])); // theta > pi/2, phi < 0
    assert_eq!(at(-0.7, 0.1, 0.1), None); // phi outside the sector
    assert_eq!(at(0.1, 0.1, 0.7), Some([0, 0, 1])); // near the north pole
    assert_eq!(at(3.0, 0.0, 0.0), None); // outside the outer sphere
}

fn check(spec: &GridSpec, ray_spec: &RaySpec) -> Result<(), TestCaseError> {
    let grid = spec.build();
    let Some(ray) = ray_spec.ray(&grid) else {
        return Err(TestCaseError::reject("degenerate direction"));
    };
    compare(&grid, &ray).map_err(|msg| {
        TestCaseError::fail(format!(
            "{msg}\n  grid: {spec:?}\n  ray: {ray:?}\n  tolerance: {:?}",
            grid.time_tolerance(&ray)
        ))
    })
}

proptest! {
    #![proptest_config(config(10_000))]

    #[test]
    fn seed_walker_matches_oracle(spec in grid_spec(Convention::Seed), ray in ray_spec()) {
        check(&spec, &ray)?;
    }

    #[test]
    fn physics_walker_matches_oracle(spec in grid_spec(Convention::Physics), ray in ray_spec()) {
        check(&spec, &ray)?;
    }
}

proptest! {
    #![proptest_config(config(4000))]

    /// Found the walker's inaccurate crossing times of narrow theta cones (edges near a
    /// pole, off by up to ~1e-8 of the crossing time; fixed, see
    /// [`narrow_cone_crossing_is_accurate`]).
    #[test]
    fn physics_walker_matches_oracle_near_the_poles(
        spec in grid_spec_with(Convention::Physics, near_pole_theta_edges().boxed()),
        ray in ray_spec_near_axis(),
    ) {
        check(&spec, &ray)?;
    }

    /// Found the walker's missed crossings of theta cones within about 3e-9 rad of the
    /// equator (fixed, see [`nearly_flat_cone_is_crossed`]).
    #[test]
    fn physics_walker_matches_oracle_on_nearly_flat_cones(
        spec in grid_spec_with(Convention::Physics, nearly_flat_theta_edges().boxed()),
        ray in ray_spec(),
    ) {
        check(&spec, &ray)?;
    }
}

/// The random cases are a mix: mostly hits (at least 80%), rays starting inside, walks with
/// gaps (leaving the grid and coming back), rays grazing a shell (closest approach within
/// 1e-2 of a shell's radius), and walks through many voxels. The floors are about
/// nine tenths of what the deterministic runner draws, so that a change of the
/// generators that thins out a kind fails here.
#[test]
fn random_cases_are_a_useful_mix() {
    for convention in [Convention::Seed, Convention::Physics] {
        let mut runner = TestRunner::deterministic();
        let strategy = (grid_spec(convention), ray_spec());
        let (mut total, mut hits, mut inside, mut gaps, mut grazing, mut long) = (0, 0, 0, 0, 0, 0);
        while total < 2000 {
            let (spec, ray_spec) = strategy.new_tree(&mut runner).unwrap().current();
            let grid = spec.build();
            let Some(ray) = ray_spec.ray(&grid) else {
                continue;
            };
            total += 1;
            let visits = oracle::walk(&grid, &ray);
            if visits.is_empty() {
                continue;
            }
            hits += 1;
            if visits[0].t_enter == ray.t_begin {
                inside += 1;
            }
            if visits.windows(2).any(|w| w[0].t_exit < w[1].t_enter) {
                gaps += 1;
            }
            let h = test_support::line_dd(&ray, grid.center()).h();
            if grid
                .radial_edges()
                .iter()
                .any(|&e| (h - e).abs() < 1e-2 * e)
            {
                grazing += 1;
            }
            if visits.len() >= 10 {
                long += 1;
            }
        }
        println!(
            "{convention:?}: {total} rays, {hits} hits, {inside} start inside, \
             {gaps} with gaps, {grazing} grazing a shell, {long} with >= 10 visits"
        );
        assert!(
            hits >= total * 80 / 100 && hits < total * 95 / 100,
            "{hits} hits"
        );
        assert!(inside > total * 20 / 100, "{inside} start inside");
        assert!(gaps > total * 5 / 100, "{gaps} with gaps");
        assert!(grazing > total * 18 / 100, "{grazing} grazing");
        assert!(long > total * 36 / 100, "{long} with >= 10 visits");
    }
}

// ---------------------------------------------------------------------------------------
// Walker bugs found by the properties above.

/// Regression: a theta cone a hair (here 1e-9 rad) below the equator, `theta = pi/2 + 1e-9`,
/// crossed by a plain ray from below at `t = 0.5 - 5.15e-10` (where `z = cos(theta) r`).
/// A discriminant formed as `qb^2 - qa qc` from rounded coefficients (of order
/// `cos^2 theta`, below the rounding of `qb^2`) lost this crossing for about half of all
/// rays; the walker now expands the discriminant analytically.
#[test]
fn nearly_flat_cone_is_crossed() {
    let flat = FRAC_PI_2 + 1e-9;
    assert_eq!(flat, 1.5707963277948966);
    let grid = SphericalGrid::builder(Convention::Physics)
        .radial(Edges::uniform(0.0, 1.0, 1))
        .polar(Edges::explicit([0.0, flat, PI]))
        .build()
        .unwrap();
    let ray = Ray::new(DVec3::new(0.25, 0.125, -0.5), DVec3::new(0.5, 0.0, 1.0));
    // The crossing, from z = cos(theta) r at t = 0.5 + dt, to first order in cos(theta).
    let r = DVec3::new(0.5, 0.125, 0.0).length();
    let exact = 0.5 + flat.cos() * r;
    let expected = oracle::walk(&grid, &ray);
    assert_eq!(expected.len(), 2);
    approx::assert_relative_eq!(expected[0].t_exit, exact, max_relative = 1e-14);

    let visits = grid.walk_vec(&ray).unwrap();
    let idx: Vec<[u32; 3]> = visits.iter().map(|v| v.index.to_array()).collect();
    assert_eq!(idx, [[0, 1, 0], [0, 0, 0]], "{}", show(&visits));
    approx::assert_relative_eq!(visits[0].t_exit, exact, max_relative = 1e-14);
    compare(&grid, &ray).unwrap();
}

/// Regression: a line starting 3e-7 rad from the plane of a full circle's two fan edges
/// (phi = -2.43, the same as its last edge 3.85, and 0.71), found by the near-pole
/// property. The plane's crossing, with the first edge's sine and cosine, is
/// 0.05469766418599916 (exact rational arithmetic); the walker's was 2.7e-13 from it. The
/// oracle's was 9.7e-12 off, outside the comparison's 4e-12 for this ray: its plain dot
/// product cancelled, and the last edge's sine and cosine, rounded from an angle 2 pi away,
/// made a second plane whose crossing was 5.4e-12 earlier.
#[test]
fn a_line_starting_near_a_fan_plane_is_compared_accurately() {
    let grid = SphericalGrid::builder(Convention::Physics)
        .center(DVec3::new(
            0.2548017695204002,
            -0.6481362982357217,
            1.5190267263419492,
        ))
        .radial(Edges::uniform(0.0, 0.1572313974636031, 1))
        .polar(Edges::explicit([1.348808710971244e-7, 1.5574881187106517]))
        .azimuthal(Edges::explicit([
            -2.4328451188530007,
            0.7087475347367924,
            3.8503401883265855,
        ]))
        .build()
        .unwrap();
    let ray = Ray::with_range(
        DVec3::new(0.19903636499653837, -0.6959469191496577, 1.552104913986469),
        DVec3::new(0.8272614389258754, 0.7092547401263216, 1.686504309553412),
        0.025404350552489165,
        0.16849162943350793,
    );
    let exact = 0.05469766418599916;
    let expected = oracle::walk(&grid, &ray);
    assert!(
        (expected[0].t_exit - exact).abs() < 1e-15,
        "{}",
        show(&expected)
    );
    compare(&grid, &ray).unwrap();
}

/// Regression: a narrow theta cone around the north pole, `theta = 1e-7` (the grid is
/// everything outside it), crossed by a ray parallel to x at height `z = 0.5` and `4.5e-8`
/// from the z axis: it leaves the grid at `0.5 - h` and comes back at `0.5 + h`,
/// `h = sqrt((0.5 tan theta)^2 - y^2) = 2.18e-8`. With `1 - cos^2` standing in for
/// `sin^2` and a cancelling discriminant the times were off by 5.6e-10 (2.6% of `h`).
#[test]
fn narrow_cone_crossing_is_accurate() {
    let theta = 1e-7f64;
    let y = 4.5e-8;
    let grid = SphericalGrid::builder(Convention::Physics)
        .radial(Edges::uniform(0.0, 1.0, 1))
        .polar(Edges::explicit([theta, PI]))
        .build()
        .unwrap();
    let ray = Ray::new(DVec3::new(-0.5, y, 0.5), DVec3::X);
    // x^2 + y^2 = (z tan theta)^2 at z = 0.5; accurate to a few ulps of h.
    let h = ((0.5 * theta.tan()).powi(2) - y * y).sqrt();
    let exact = [0.5 - h, 0.5 + h];
    let expected = oracle::walk(&grid, &ray);
    assert_eq!(expected.len(), 2);
    approx::assert_abs_diff_eq!(expected[0].t_exit, exact[0], epsilon = 1e-15);
    approx::assert_abs_diff_eq!(expected[1].t_enter, exact[1], epsilon = 1e-15);

    let visits = grid.walk_vec(&ray).unwrap();
    assert_eq!(visits.len(), 2, "{}", show(&visits));
    approx::assert_abs_diff_eq!(visits[0].t_exit, exact[0], epsilon = 1e-12);
    approx::assert_abs_diff_eq!(visits[1].t_enter, exact[1], epsilon = 1e-12);
}
