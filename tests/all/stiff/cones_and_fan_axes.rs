//! Cones hugging the axis or the equator, at extreme scales, nearly tangent; lines through
//! or along the fans' axes.

use super::*;

/// Asserts that the walk `v` of `ray` is the reference walk's, times within the event
/// tolerance plus 1e-11 of the time scale and the shells' slack, unless the reference
/// finds the order of some crossings ambiguous; returns whether it compared.
#[track_caller]
fn matches_reference(grid: &SphericalGrid, ray: &Ray, v: &[Visit], ctx: &str) -> bool {
    let line = line_dd(ray, grid.center());
    let tol = grid.time_tolerance(ray).unwrap()
        + 1e-11 * (grid.r_max() / line.speed() + line.tc.f().abs())
        + 2.0 * shell_slack(grid, &line);
    let (want, ambiguous) = reference_walk_checked(grid, ray);
    if !ambiguous {
        assert_same_walk(v, &want, tol, ctx);
    }
    !ambiguous
}

/// Theta cones within 1e-9 rad of the axis (nearly a line) and of the equator (nearly a
/// plane, crossed twice within ~1e-9 of each other): the walker against the reference,
/// whose root formulas must not lose the near-equator crossings to cancellation nor make
/// one up near the axis.
#[test]
fn cones_hugging_the_axis_or_the_equator() {
    let grids = [
        SphericalGrid::builder(Convention::Physics)
            .center(DVec3::new(1.0, 0.0, 0.0))
            .radial(Edges::uniform(0.1, 1.0, 1))
            .polar(Edges::uniform(1e-9, PI, 4))
            .azimuthal(Edges::uniform(0.0, TAU, 7))
            .build()
            .unwrap(),
        SphericalGrid::builder(Convention::Physics)
            .radial(Edges::uniform(0.0, 2.0, 3))
            .polar(Edges::explicit([
                0.0,
                1e-9,
                FRAC_PI_2 - 1e-9,
                FRAC_PI_2 + 1e-9,
                PI - 1e-9,
                PI,
            ]))
            .build()
            .unwrap(),
    ];
    let mut rng = Rng(0xc0de);
    let mut compared = 0;
    for grid in &grids {
        let c = grid.center();
        let r = grid.r_max();
        for _ in 0..300 {
            let d = rng.direction();
            let through = c + DVec3::new(
                rng.range(-r, r),
                rng.range(-r, r),
                rng.range(-0.1 * r, 0.1 * r),
            );
            let ray = Ray::new(through - d * (3.0 * r), d);
            let ctx = format!("{ray:?}");
            let v = grid.walk_vec(&ray).unwrap();
            check_invariants(grid, &ray, &v, &ctx);
            assert_chord(grid, &ray, &v, &ctx);
            compared += usize::from(matches_reference(grid, &ray, &v, &ctx));
        }
    }
    assert!(compared > 500, "only {compared} unambiguous rays");
}

/// Theta cones of grids far from unit scale (radii 1e88, 1e150 and 1e-150): the walker
/// against the reference, whose cone roots must not overflow or underflow (their
/// discriminant holds fourth powers of the line's coordinates).
#[test]
fn cones_of_grids_at_extreme_scales() {
    let mut rng = Rng(0x5ca1e);
    let mut compared = 0;
    for scale in [1.5914343565113173e88, 1e150, 1e-150] {
        let grid = physics_grid(Edges::log_spaced(1e-3 * scale, scale, 6), 10, 7);
        let r = grid.r_max();
        for _ in 0..200 {
            let d = rng.direction() * rng.range(0.1, 10.0) * r;
            let through = rng.direction() * rng.range(0.0, r);
            let ray = Ray::new(through - d * 3.0, d);
            let ctx = format!("{ray:?}");
            let v = grid.walk_vec(&ray).unwrap();
            check_invariants(&grid, &ray, &v, &ctx);
            compared += usize::from(matches_reference(&grid, &ray, &v, &ctx));
        }
    }
    assert!(compared > 500, "only {compared} unambiguous rays");
}

#[test]
fn lines_through_the_fan_axes() {
    // Lines meeting the z axis (seed polar / physics phi fan axis) or the y axis (seed
    // azimuthal) at a point off the centre: the projected angle jumps by pi there.
    // Seed and physics, against the reference.
    let grids = [
        seed_grid(Edges::uniform(0.0, 4.0, 4), 6, 8),
        physics_grid(Edges::uniform(0.0, 4.0, 4), 6, 8),
        seed_grid(Edges::explicit([0.5, 1.0, 2.0, 4.0]), 5, 7),
    ];
    let mut rng = Rng(0xa915);
    for grid in &grids {
        for k in 0..200 {
            let s = rng.range(-3.0, 3.0);
            let p = if k % 2 == 0 {
                DVec3::new(0.0, 0.0, s)
            } else {
                DVec3::new(0.0, s, 0.0)
            };
            let d = rng.direction();
            let ray = Ray::with_range(p, d, -8.0, 8.0);
            let ctx = format!("{ray:?}");
            let v = grid.walk_vec(&ray).unwrap();
            check_invariants(grid, &ray, &v, &ctx);
            assert_chord(grid, &ray, &v, &ctx);
            let line = line_dd(&ray, DVec3::ZERO);
            let tol =
                1e-11 * (4.0 / line.speed() + line.tc.f().abs()) + 2.0 * shell_slack(grid, &line);
            assert_same_walk(&v, &reference_walk(grid, &ray), tol, &ctx);
        }
    }
}

#[test]
fn nearly_tangent_to_cones() {
    // A line through a point P of the cone theta_k with a direction in the cone's tangent
    // plane at P (a generator component plus a circumferential one) only touches it.
    // Moved off P by a relative 10^-4 .. 10^-10 towards the convex solid side
    // (theta < theta_k for theta_k < pi/2, theta > theta_k beyond pi/2) it dips into the
    // neighbouring bin around P; moved the other way it stays in its bin there.
    let grid = physics_grid(Edges::uniform(0.0, 4.0, 4), 6, 8);
    let edges = grid.polar_edges().to_vec();
    let mut rng = Rng(0xc0de5);
    let mut compared = 0;
    for k in [1usize, 2, 4, 5] {
        let th = edges[k];
        for _ in 0..8 {
            let phi = rng.range(0.0, TAU);
            let rad = rng.range(1.2, 2.8);
            let g = DVec3::new(th.sin() * phi.cos(), th.sin() * phi.sin(), th.cos());
            let c = DVec3::new(-phi.sin(), phi.cos(), 0.0);
            let e_theta = DVec3::new(th.cos() * phi.cos(), th.cos() * phi.sin(), -th.sin());
            let d = (g * rng.range(-1.0, 1.0) + c * rng.range(0.3, 1.0)).normalize();
            for delta in [1e-4, 1e-6, 1e-8, 1e-10] {
                for sign in [-1.0, 1.0] {
                    // Towards smaller theta is into the solid for the upper cones.
                    let into_solid = (sign < 0.0) == (th < FRAC_PI_2);
                    let p = g * rad + e_theta * (sign * delta * rad);
                    let ray = Ray::new(p - d * 8.0, d);
                    let ctx = format!("theta_{k}, {sign:+} {delta:e}: {ray:?}");
                    let v = grid.walk_vec(&ray).unwrap();
                    check_invariants(&grid, &ray, &v, &ctx);
                    assert_chord(&grid, &ray, &v, &ctx);
                    // The bin at the closest approach to P (t = 8).
                    let at = v
                        .iter()
                        .find(|x| x.t_enter <= 8.0 && 8.0 <= x.t_exit)
                        .expect("inside");
                    let want = match (th < FRAC_PI_2, into_solid) {
                        (true, true) => k - 1,
                        (true, false) => k,
                        (false, true) => k,
                        (false, false) => k - 1,
                    };
                    assert_eq!(at.index.polar as usize, want, "{ctx}: {v:?}");
                    let (r, ambiguous) = reference_walk_checked(&grid, &ray);
                    if !ambiguous {
                        let line = line_dd(&ray, DVec3::ZERO);
                        let tol =
                            1e-9 * (4.0 + line.tc.f().abs()) + 2.0 * shell_slack(&grid, &line);
                        assert_same_walk(&v, &r, tol, &ctx);
                        compared += 1;
                    }
                }
            }
        }
    }
    assert!(compared > 200, "{compared}");
}

/// Lines that meet a fan's axis within rounding (or exactly, or 1e-12 away), coming in
/// along one of its edges: past the axis every kernel must be in the bin of the opposite
/// direction (or outside a sector that does not hold it). Walkers that took such a line
/// as sweeping could find the edge it came along not crossed and keep its first bin to
/// the exit.
#[test]
fn lines_meeting_a_fan_axis_along_an_edge() {
    use spherical_traversal::Kernel;
    // (grid, edge angles, in-plane unit vector of an angle, out-of-plane axis)
    type InPlane = fn(f64) -> DVec3;
    let seed_plane: InPlane = |a| DVec3::new(a.cos(), 0.0, a.sin());
    let physics_plane: InPlane = |a| DVec3::new(a.cos(), a.sin(), 0.0);
    let cases = [
        (
            SphericalGrid::builder(Convention::Seed)
                .radial(Edges::uniform(0.0, 1.0, 1))
                .azimuthal(Edges::uniform(0.0, TAU, 9))
                .build()
                .unwrap(),
            (0..9).map(|k| TAU * k as f64 / 9.0).collect::<Vec<_>>(),
            seed_plane,
            DVec3::Y,
        ),
        (
            SphericalGrid::builder(Convention::Physics)
                .radial(Edges::uniform(0.0, 1.0, 1))
                .azimuthal(Edges::uniform(0.5, 2.0, 3))
                .build()
                .unwrap(),
            (0..=3).map(|k| 0.5 + 1.5 * k as f64 / 3.0).collect(),
            physics_plane,
            DVec3::Z,
        ),
    ];
    let offsets = [
        0.0, 1e-18, -1e-18, 1e-17, -1e-17, 1e-16, -1e-16, 3e-16, -3e-16, 1e-15, -1e-15, 1e-12,
        -1e-12,
    ];
    for (grid, edges, in_plane, w) in &cases {
        let cl = Classifier::new(grid);
        // The rays, and for each a time past the axis and before the exit.
        let (mut rays, mut probes) = (Vec::new(), Vec::new());
        for &a in edges {
            let (e, n) = (in_plane(a), in_plane(a + FRAC_PI_2));
            for &delta in &offsets {
                for (speed, tilt) in [(1.0, 0.3), (0.37, -0.45), (1.9, 0.8), (2.3, 0.05)] {
                    // Along the edge at angle `a` towards the axis, passing it at t = 1 at
                    // a distance `delta` (a quarter of the radius from the centre), then on
                    // at the angle a + pi.
                    let d = (-e + tilt * *w) * speed;
                    rays.push(Ray::new(n * delta + 0.25 * *w - d, d));
                    probes.push(1.2);
                }
            }
        }
        // Two such lines found by fuzzing (the walk kept bin 2 past the axis, and bin 3
        // instead of 4 then 8).
        if grid.convention() == Convention::Physics {
            rays.push(Ray::new(
                DVec3::new(-0.08322936730942848, 0.18185948536513635, -1.6),
                DVec3::new(0.16645873461885696, -0.3637189707302727, 1.6),
            ));
            probes.push(1.2);
        } else {
            rays.push(Ray::new(
                DVec3::new(-1.12763114494309, 0.4, 0.41042417199080267),
                DVec3::new(1.691446717414635, -0.6, -0.615636257986204),
            ));
            probes.push(1.0);
        }
        let scalar: Vec<Vec<Visit>> = rays.iter().map(|r| grid.walk_vec(r).unwrap()).collect();
        for ((ray, visits), &t) in rays.iter().zip(&scalar).zip(&probes) {
            let want = cl.voxel(ray.origin + ray.direction * t - grid.center());
            assert_eq!(voxel_at(visits, t), want, "{ray:?}: {visits:?}");
            check_invariants(grid, ray, visits, &format!("{ray:?}"));
        }
        for &kernel in Kernel::ALL {
            let csr = grid.batch().kernel(kernel).threads(1).walk_csr(&rays[..]);
            assert!(csr.errors.is_empty(), "{kernel:?}: {:?}", csr.errors);
            for (i, want) in scalar.iter().enumerate() {
                let got = csr.visits_of(i);
                if kernel.is_double() {
                    assert_eq!(got, &want[..], "{kernel:?}: {:?}", rays[i]);
                } else {
                    let t = probes[i];
                    assert_eq!(
                        voxel_at(got, t),
                        voxel_at(want, t),
                        "{kernel:?}: {:?}: {got:?}",
                        rays[i]
                    );
                }
            }
        }
    }
}

/// The invariant checker's exemption for gaps lying along an angular edge holds only for
/// edges with the outside beyond them (a sector's own ends, which the previous test walks
/// along): a walk that left out the stretch of a ray lying in an edge plane inside the
/// grid is rejected, and the same walk in full is accepted.
#[test]
fn the_checker_rejects_a_gap_along_an_edge_inside_the_grid() {
    // Physics convention, phi edges every pi/2: the half-plane x = 0, y > 0 is the edge
    // between phi bins 0 and 1, with voxels on both sides. The ray lies in it.
    let grid = physics_grid(Edges::uniform(0.0, 1.0, 4), 4, 4);
    let ray = Ray::new(DVec3::new(0.0, 0.5, -2.0), DVec3::Z);
    let visits = grid.walk_vec(&ray).unwrap();
    assert!(visits.len() >= 3, "{visits:?}");
    check_invariants(&grid, &ray, &visits, "the whole walk");
    let mut gap = visits.clone();
    gap.remove(visits.len() / 2);
    let rejected = std::panic::catch_unwind(|| {
        check_invariants(&grid, &ray, &gap, "a visit left out");
    });
    assert!(rejected.is_err(), "a gap inside the grid passed: {gap:?}");
}
