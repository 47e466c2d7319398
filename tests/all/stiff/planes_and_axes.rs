//! Axis-parallel rays, rays in boundary planes, grazing rays.

use super::*;

#[test]
fn rays_parallel_to_each_axis_seed() {
    // Offsets (0.5, 0.25): h^2 = 0.3125, shells 1..3 crossed twice, closest approach at
    // t = 8 where the ray crosses the fan edges in its way. Bins from atan2 of points
    // before / after (polar atan2(y,x), azimuthal atan2(z,x), edges at multiples of pi/2).
    let grid = grid444(Convention::Seed);
    let h2 = 0.3125;
    let cases = [
        // x axis at y = 0.5, z = 0.25: polar and azimuthal both pi/2-crossed at x = 0.
        (DVec3::new(-8.0, 0.5, 0.25), DVec3::X, (1, 1), (0, 0)),
        (DVec3::new(8.0, 0.5, 0.25), -DVec3::X, (0, 0), (1, 1)),
        // y axis at x = 0.5, z = 0.25: polar from 2pi- (bin 3) to 0+ (bin 0); az constant.
        (DVec3::new(0.5, -8.0, 0.25), DVec3::Y, (3, 0), (0, 0)),
        // z axis at x = 0.5, y = 0.25: polar constant; az bin 3 then 0.
        (DVec3::new(0.5, 0.25, -8.0), DVec3::Z, (0, 3), (0, 0)),
        // z axis at x = -0.5, y = -0.25: polar 5pi/4-ish (bin 2); az (pi, 3pi/2) then
        // (pi/2, pi) across the edge pi (z = 0, x < 0).
        (DVec3::new(-0.5, -0.25, -8.0), DVec3::Z, (2, 2), (2, 1)),
        (DVec3::new(-0.25, 8.0, -0.5), -DVec3::Y, (1, 2), (2, 2)),
    ];
    for (o, d, before, after) in cases {
        let ray = Ray::new(o, d);
        assert_walk(
            &grid,
            &ray,
            &axis_walk(8.0, h2, before, after),
            &format!("{ray:?}"),
        );
    }
}

#[test]
fn rays_parallel_to_each_axis_physics() {
    let grid = grid444(Convention::Physics);
    let h2 = 0.3125;
    // x axis at (y, z) = (0.5, 0.25): theta in [1.107, 1.51] (bin 1) throughout; phi bin 1
    // (x < 0) then 0. y axis at (x, z) = (0.5, 0.25): theta bin 1; phi bin 3 then 0.
    for (o, d, before, after) in [
        (DVec3::new(-8.0, 0.5, 0.25), DVec3::X, (1, 1), (1, 0)),
        (DVec3::new(0.5, -8.0, 0.25), DVec3::Y, (1, 3), (1, 0)),
    ] {
        let ray = Ray::new(o, d);
        assert_walk(
            &grid,
            &ray,
            &axis_walk(8.0, h2, before, after),
            &format!("{ray:?}"),
        );
    }
    // z axis at (x, y) = (0.5, 0.25), rho = sqrt(0.3125): theta falls from near pi to near
    // 0, crossing the cones 3pi/4, pi/2, pi/4 at z = -rho, 0, rho (t = 8 - rho, 8, 8 + rho),
    // all inside shell 0 (|z| < sqrt(1 - rho^2)); phi constant (bin 0).
    let rho = h2.sqrt();
    let t = |r: f64, s: f64| axis_crossing(8.0, r, h2, s);
    let mut want = vec![
        (vi(3, 3, 0), t(4.0, -1.0), t(3.0, -1.0)),
        (vi(2, 3, 0), t(3.0, -1.0), t(2.0, -1.0)),
        (vi(1, 3, 0), t(2.0, -1.0), t(1.0, -1.0)),
        (vi(0, 3, 0), t(1.0, -1.0), 8.0 - rho),
        (vi(0, 2, 0), 8.0 - rho, 8.0),
        (vi(0, 1, 0), 8.0, 8.0 + rho),
        (vi(0, 0, 0), 8.0 + rho, t(1.0, 1.0)),
        (vi(1, 0, 0), t(1.0, 1.0), t(2.0, 1.0)),
        (vi(2, 0, 0), t(2.0, 1.0), t(3.0, 1.0)),
        (vi(3, 0, 0), t(3.0, 1.0), t(4.0, 1.0)),
    ];
    let ray = Ray::new(DVec3::new(0.5, 0.25, -8.0), DVec3::Z);
    assert_walk(&grid, &ray, &want, "physics z axis");
    // The same line walked backwards: reversed order, times mirrored about 8.
    want.reverse();
    for w in &mut want {
        *w = (w.0, 16.0 - w.2, 16.0 - w.1);
    }
    let ray = Ray::new(DVec3::new(0.5, 0.25, 8.0), -DVec3::Z);
    assert_walk(&grid, &ray, &want, "physics -z axis");
}

#[test]
fn rays_in_boundary_planes_seed() {
    let grid = grid444(Convention::Seed);
    // In the plane y = 0 (polar edges 0: y = 0, x > 0; pi: y = 0, x < 0): polar pi (bin 2)
    // for x < 0, 0 (bin 0) for x > 0; the line meets the z axis at x = 0, t = 8, where
    // the azimuthal angle atan2(0.5, x) also crosses pi/2. h^2 = 0.25.
    for y in [0.0, -0.0] {
        let ray = Ray::new(DVec3::new(-8.0, y, 0.5), DVec3::X);
        assert_walk(
            &grid,
            &ray,
            &axis_walk(8.0, 0.25, (2, 1), (0, 0)),
            &format!("{ray:?}"),
        );
    }
    // In the plane z = 0 (azimuthal edges 0 and pi): azimuthal pi (bin 2) for x < 0, 0
    // after; polar atan2(0.5, x) bin 1 then 0.
    let ray = Ray::new(DVec3::new(-8.0, 0.5, 0.0), DVec3::X);
    assert_walk(&grid, &ray, &axis_walk(8.0, 0.25, (1, 2), (0, 0)), "z = 0");
    // In the plane x = 0 along y: polar 3pi/2 (bin 3) for y < 0, pi/2 (bin 1) for y > 0;
    // azimuthal atan2(0.5, 0) = pi/2 exactly: the bin starting at pi/2 (1).
    for x in [0.0, -0.0] {
        let ray = Ray::new(DVec3::new(x, -8.0, 0.5), DVec3::Y);
        assert_walk(
            &grid,
            &ray,
            &axis_walk(8.0, 0.25, (3, 1), (1, 1)),
            &format!("{ray:?}"),
        );
    }
    // In y = 0 along z at x = -0.5: polar pi (bin 2) throughout; azimuthal (pi, 3pi/2)
    // (bin 2) for z < 0, then [pi/2, pi) (bin 1).
    let ray = Ray::new(DVec3::new(-0.5, 0.0, -8.0), DVec3::Z);
    assert_walk(
        &grid,
        &ray,
        &axis_walk(8.0, 0.25, (2, 2), (2, 1)),
        "y = 0 along z",
    );
    // Three polar bins (edges 0, 2pi/3, 4pi/3): y = 0, x < 0 is polar pi, in bin 1.
    let grid3 = seed_grid(Edges::uniform(0.0, 4.0, 4), 3, 4);
    let ray = Ray::new(DVec3::new(-8.0, 0.0, 0.5), DVec3::X);
    assert_walk(
        &grid3,
        &ray,
        &axis_walk(8.0, 0.25, (1, 1), (0, 0)),
        "3 polar bins",
    );
    // Along the y axis itself (the azimuthal fan's axis): the azimuthal angle is
    // undefined everywhere, taken as 0 (bin 0); the polar angle is 3pi/2 then pi/2.
    let ray = Ray::new(DVec3::new(0.0, -8.0, 0.0), DVec3::Y);
    let want = through_centre_expected(&grid, DVec3::Y, 8.0, (3, 0), (1, 0));
    assert_walk(&grid, &ray, &want, "y axis");
}

#[test]
fn sectors_closed_at_the_top_edge() {
    // A seed polar range [0, pi]: the half-plane y = 0, x < 0 is its top edge, which is
    // closed (last bin); y = 0, x > 0 its lower edge (bin 0). The ray in y = 0 is inside
    // the grid all along.
    let grid = SphericalGrid::builder(Convention::Seed)
        .radial(Edges::uniform(0.0, 4.0, 4))
        .polar(Edges::uniform(0.0, PI, 2))
        .azimuthal(Edges::uniform(0.0, TAU, 4))
        .build()
        .unwrap();
    let ray = Ray::new(DVec3::new(-8.0, 0.0, 0.5), DVec3::X);
    assert_walk(
        &grid,
        &ray,
        &axis_walk(8.0, 0.25, (1, 1), (0, 0)),
        "seed [0, pi]",
    );
    // Physics hemispheres: z = 0 (theta pi/2) is the closed top edge of [0, pi/2] and the
    // lower edge of [pi/2, pi].
    for (lo, hi, bin) in [(0.0, FRAC_PI_2, 2), (FRAC_PI_2, PI, 0)] {
        let grid = SphericalGrid::builder(Convention::Physics)
            .radial(Edges::uniform(0.0, 4.0, 4))
            .polar(Edges::uniform(lo, hi, 3))
            .azimuthal(Edges::uniform(0.0, TAU, 4))
            .build()
            .unwrap();
        let ray = Ray::new(DVec3::new(-8.0, 0.5, 0.0), DVec3::X);
        let want = axis_walk(8.0, 0.25, (bin, 1), (bin, 0));
        assert_walk(&grid, &ray, &want, &format!("theta [{lo}, {hi}]"));
    }
}

#[test]
fn physics_equator_and_planes() {
    let grid = grid444(Convention::Physics);
    // Equatorial plane z = 0: theta = pi/2 exactly, the bin starting at pi/2 (2); phi
    // atan2(0.5, x) bin 1 then 0 at x = 0.
    let ray = Ray::new(DVec3::new(-8.0, 0.5, 0.0), DVec3::X);
    assert_walk(
        &grid,
        &ray,
        &axis_walk(8.0, 0.25, (2, 1), (2, 0)),
        "equator",
    );
    // Three theta bins (edges pi/3, 2pi/3): the equator is in bin 1.
    let grid3 = physics_grid(Edges::uniform(0.0, 4.0, 4), 3, 4);
    assert_walk(
        &grid3,
        &ray,
        &axis_walk(8.0, 0.25, (1, 1), (1, 0)),
        "equator, 3 bins",
    );
    // In the plane y = 0 (phi edges 0 and pi) at z = 0.5: phi pi (bin 2) for x < 0, 0
    // after (the line meets the z axis at x = 0, t = 8); theta = atan2(|x|, 0.5) crosses
    // the cone pi/4 at |x| = 0.5 (t = 7.5 and 8.5), inside shell 0.
    let ray = Ray::new(DVec3::new(-8.0, 0.0, 0.5), DVec3::X);
    let t = |r: f64, s: f64| axis_crossing(8.0, r, 0.25, s);
    let want = [
        (vi(3, 1, 2), t(4.0, -1.0), t(3.0, -1.0)),
        (vi(2, 1, 2), t(3.0, -1.0), t(2.0, -1.0)),
        (vi(1, 1, 2), t(2.0, -1.0), t(1.0, -1.0)),
        (vi(0, 1, 2), t(1.0, -1.0), 7.5),
        (vi(0, 0, 2), 7.5, 8.0),
        (vi(0, 0, 0), 8.0, 8.5),
        (vi(0, 1, 0), 8.5, t(1.0, 1.0)),
        (vi(1, 1, 0), t(1.0, 1.0), t(2.0, 1.0)),
        (vi(2, 1, 0), t(2.0, 1.0), t(3.0, 1.0)),
        (vi(3, 1, 0), t(3.0, 1.0), t(4.0, 1.0)),
    ];
    assert_walk(&grid, &ray, &want, "plane y = 0");
}

#[test]
fn physics_on_and_near_the_z_axis() {
    let grid = grid444(Convention::Physics);
    // On the z axis: theta pi (closing the last bin, 3) below the centre, 0 above; phi is
    // undefined on the axis: 0 (bin 0).
    let ray = Ray::new(DVec3::new(0.0, 0.0, -8.0), DVec3::Z);
    let want = through_centre_expected(&grid, DVec3::Z, 8.0, (3, 0), (0, 0));
    assert_walk(&grid, &ray, &want, "z axis");
    // On the axis, with a phi range excluding 0: the whole line is outside the grid.
    let sector = SphericalGrid::builder(Convention::Physics)
        .radial(Edges::uniform(0.0, 4.0, 4))
        .azimuthal(Edges::uniform(FRAC_PI_2, PI, 2))
        .build()
        .unwrap();
    assert!(sector.walk_vec(&ray).unwrap().is_empty());
    // Parallel to the axis at x = 1e-10: theta crosses 3pi/4, pi/2, pi/4 at z = -x0, 0,
    // x0 (cot theta = z / x0), i.e. t = 8 - 1e-10, 8, 8 + 1e-10; phi 0.
    for x0 in [1e-10, 1e-30] {
        let ray = Ray::new(DVec3::new(x0, 0.0, -8.0), DVec3::Z);
        let t = |r: f64, s: f64| axis_crossing(8.0, r, x0 * x0, s);
        let want = [
            (vi(3, 3, 0), t(4.0, -1.0), t(3.0, -1.0)),
            (vi(2, 3, 0), t(3.0, -1.0), t(2.0, -1.0)),
            (vi(1, 3, 0), t(2.0, -1.0), t(1.0, -1.0)),
            (vi(0, 3, 0), t(1.0, -1.0), 8.0 - x0),
            (vi(0, 2, 0), 8.0 - x0, 8.0),
            (vi(0, 1, 0), 8.0, 8.0 + x0),
            (vi(0, 0, 0), 8.0 + x0, t(1.0, 1.0)),
            (vi(1, 0, 0), t(1.0, 1.0), t(2.0, 1.0)),
            (vi(2, 0, 0), t(2.0, 1.0), t(3.0, 1.0)),
            (vi(3, 0, 0), t(3.0, 1.0), t(4.0, 1.0)),
        ];
        let tol = grid.time_tolerance(&ray).unwrap();
        if 2.0 * x0 > 4.0 * tol {
            assert_walk(&grid, &ray, &want, &format!("x0 = {x0:e}"));
        } else {
            // The cone crossings are closer than the event tolerance: one transition
            // at the centre from theta ~ pi to theta ~ 0, as for the axis itself.
            let v = grid.walk_vec(&ray).unwrap();
            check_invariants(&grid, &ray, &v, "x0 tiny");
            assert_eq!(v.len(), 8, "{v:?}");
            assert_eq!(v[3].index, vi(0, 3, 0));
            assert_eq!(v[4].index, vi(0, 0, 0));
            assert_close(v[3].t_exit, 8.0, 2.0 * tol, "x0 tiny");
        }
    }
}

#[test]
fn physics_along_a_cone_generator() {
    // The line through the centre with direction at theta_k = pi/3 (edge 1 of three):
    // before the centre it lies on the cone 2pi/3, after on pi/3. Those cones are not
    // exactly representable, so the bin on each side is one of the two adjacent ones, but
    // it is constant (no spurious crossings, no slivers): exactly 2N visits.
    let grid = physics_grid(Edges::uniform(0.0, 10.0, 5), 3, 4);
    let th = grid.polar_edges()[1];
    for d in [
        DVec3::new(th.sin(), 0.0, th.cos()),
        DVec3::new(0.5 * th.sin(), -0.5 * th.sin() * 3f64.sqrt(), th.cos()),
        DVec3::new(-th.sin(), 0.0, -th.cos()),
    ] {
        let ray = Ray::new(-d * 32.0, d);
        let v = grid.walk_vec(&ray).unwrap();
        let ctx = format!("{ray:?} {v:?}");
        assert_eq!(v.len(), 10, "{ctx}");
        let theta_after = theta_of(d);
        let k_after = (0..3).find(|&j| (grid.polar_edges()[j] - theta_after).abs() < 1e-12);
        let k_before = (0..4).find(|&j| (grid.polar_edges()[j] - (PI - theta_after)).abs() < 1e-12);
        let (ka, kb) = (k_after.unwrap() as u32, k_before.unwrap() as u32);
        for (i, x) in v.iter().enumerate() {
            let (k, r) = if i < 5 { (kb, 4 - i) } else { (ka, i - 5) };
            assert_eq!(x.index.radial, r as u32, "{ctx}");
            assert!(x.index.polar == k || x.index.polar + 1 == k, "{ctx}");
            assert_eq!(
                x.index.polar,
                v[if i < 5 { 0 } else { 9 }].index.polar,
                "{ctx}"
            );
        }
        check_invariants(&grid, &ray, &v, &ctx);
        assert_chord(&grid, &ray, &v, &ctx);
    }
    // Lines parallel to a generator, off the centre: the cone equation degenerates to a
    // linear one (one crossing of the double cone); compare with the reference.
    let mut rng = Rng(0x9e7);
    for k in 0..50 {
        let d = DVec3::new(th.sin(), 0.0, th.cos()) * rng.range(0.5, 2.0);
        let o = rng.in_ball(3.0) - d * 40.0;
        let ray = Ray::new(o, d);
        let ctx = format!("parallel {k} {ray:?}");
        let v = grid.walk_vec(&ray).unwrap();
        check_invariants(&grid, &ray, &v, &ctx);
        assert_chord(&grid, &ray, &v, &ctx);
        let line = line_dd(&ray, DVec3::ZERO);
        let tol =
            1e-11 * (10.0 / line.speed() + line.tc.f().abs()) + 2.0 * shell_slack(&grid, &line);
        assert_same_walk(&v, &reference_walk(&grid, &ray), tol, &ctx);
    }
}

#[test]
fn grazing_a_plane() {
    let grid = grid444(Convention::Seed);
    // y = +-eps off the plane y = 0: polar pi - tiny (bin 1) or pi + tiny (bin 2) for
    // x < 0, then tiny (bin 0) or 2pi - tiny (bin 3); the crossing at x = 0 of the polar
    // edge pi/2 or 3pi/2 coincides with the azimuthal pi/2 crossing. h^2 = 0.0625 + eps^2,
    // which rounds to 0.0625 for these eps.
    for eps in [1e-14, 1e-30, 1e-100, 1e-300] {
        for (y, before, after) in [(eps, (1, 1), (0, 0)), (-eps, (2, 1), (3, 0))] {
            let ray = Ray::new(DVec3::new(-8.0, y, 0.25), DVec3::X);
            let want = axis_walk(8.0, 0.0625 + eps * eps, before, after);
            assert_walk(&grid, &ray, &want, &format!("{ray:?}"));
        }
    }
    // At a relative angle of 1e-14: (-8, -2e-14, 0.25) + t (1, 1e-14, 0) crosses y = 0 at
    // t = 2 (x = -6, outside), and is at y = 6e-14 > 0 at x = 0: polar bin 1 then 0.
    let ray = Ray::new(DVec3::new(-8.0, -2e-14, 0.25), DVec3::new(1.0, 1e-14, 0.0));
    let want = axis_walk(8.0, 0.0625, (1, 1), (0, 0));
    assert_walk(&grid, &ray, &want, "tilted 1e-14");
    // Crossing y = 0 inside the grid at x = -1 (t = 7): polar bin 2 -> 1 there, in shell 0.
    let ray = Ray::new(DVec3::new(-8.0, -7e-14, 0.25), DVec3::new(1.0, 1e-14, 0.0));
    let v = grid.walk_vec(&ray).unwrap();
    let ctx = format!("{ray:?} {v:?}");
    let polar: Vec<u32> = v.iter().map(|x| x.index.polar).collect();
    assert_eq!(polar, [2, 2, 2, 1, 1, 0, 0, 0, 0], "{ctx}");
    assert_eq!(v[3].index, vi(1, 1, 1), "{ctx}");
    assert_close(v[3].t_enter, 7.0, 1e-13, &ctx);
    check_invariants(&grid, &ray, &v, &ctx);
    assert_chord(&grid, &ray, &v, &ctx);
}
