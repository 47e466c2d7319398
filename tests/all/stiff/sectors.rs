//! Sectors and re-entry.

use super::*;

#[test]
fn hollow_core_re_entry() {
    // Shells [1,2),[2,3),[3,4); (-8,0.5,0.25) + t x, h^2 = 0.3125 < 1: two runs around the
    // core gap [8 - sqrt(0.6875), 8 + sqrt(0.6875)]; polar and azimuthal bins 1 (x < 0)
    // then 0.
    let grid = seed_grid(Edges::explicit([1.0, 2.0, 3.0, 4.0]), 4, 4);
    let ray = Ray::new(DVec3::new(-8.0, 0.5, 0.25), DVec3::X);
    let t = |r: f64, s: f64| axis_crossing(8.0, r, 0.3125, s);
    let want = [
        (vi(2, 1, 1), t(4.0, -1.0), t(3.0, -1.0)),
        (vi(1, 1, 1), t(3.0, -1.0), t(2.0, -1.0)),
        (vi(0, 1, 1), t(2.0, -1.0), t(1.0, -1.0)),
        (vi(0, 0, 0), t(1.0, 1.0), t(2.0, 1.0)),
        (vi(1, 0, 0), t(2.0, 1.0), t(3.0, 1.0)),
        (vi(2, 0, 0), t(3.0, 1.0), t(4.0, 1.0)),
    ];
    assert_walk(&grid, &ray, &want, "core");
    let v = grid.walk_vec(&ray).unwrap();
    assert!(v[2].t_exit < v[3].t_enter);
    assert_chord(&grid, &ray, &v, "core");
    // Starting inside the core: the first visit is the re-entry.
    let ray = Ray::new(DVec3::new(0.0, 0.5, 0.25), DVec3::X);
    let want = [
        (vi(0, 0, 0), t(1.0, 1.0) - 8.0, t(2.0, 1.0) - 8.0),
        (vi(1, 0, 0), t(2.0, 1.0) - 8.0, t(3.0, 1.0) - 8.0),
        (vi(2, 0, 0), t(3.0, 1.0) - 8.0, t(4.0, 1.0) - 8.0),
    ];
    assert_walk(&grid, &ray, &want, "from the core");
}

#[test]
fn sector_wider_than_pi_re_entered() {
    // Polar range [0, 3pi/2] (edges at multiples of pi/2, exact): the quadrant x > 0,
    // y < 0 is outside. (-3,-4,0.25) + t (1,1,0) is in the third quadrant (bin 2) until
    // x = 0 at t = 3 (polar 3pi/2, the closed top edge), outside until y = 0 at t = 4
    // (polar 0, the lower edge), then in the first quadrant (bin 0). Closest approach
    // t = 3.5 with r^2 = 2 (t - 3.5)^2 + 0.5625; azimuthal bin 1 (x < 0) then 0.
    let grid = SphericalGrid::builder(Convention::Seed)
        .radial(Edges::uniform(0.0, 4.0, 4))
        .polar(Edges::explicit([0.0, FRAC_PI_2, PI, 3.0 * FRAC_PI_2]))
        .azimuthal(Edges::uniform(0.0, TAU, 4))
        .build()
        .unwrap();
    let ray = Ray::new(DVec3::new(-3.0, -4.0, 0.25), DVec3::new(1.0, 1.0, 0.0));
    let t = |r: f64, s: f64| {
        let half = (DD::new(r) * DD::new(r) - DD::new(0.5625)).sqrt() / DD::new(2.0).sqrt();
        (DD::new(3.5) + DD::new(s) * half).f()
    };
    let want = [
        (vi(3, 2, 1), t(4.0, -1.0), t(3.0, -1.0)),
        (vi(2, 2, 1), t(3.0, -1.0), t(2.0, -1.0)),
        (vi(1, 2, 1), t(2.0, -1.0), 3.0),
        (vi(1, 0, 0), 4.0, t(2.0, 1.0)),
        (vi(2, 0, 0), t(2.0, 1.0), t(3.0, 1.0)),
        (vi(3, 0, 0), t(3.0, 1.0), t(4.0, 1.0)),
    ];
    assert_walk(&grid, &ray, &want, "270 degree sector");
    // The same line from the other end.
    let ray = Ray::new(DVec3::new(4.0, 3.0, 0.25), DVec3::new(-1.0, -1.0, 0.0));
    let v = grid.walk_vec(&ray).unwrap();
    let idx: Vec<VoxelIndex> = want.iter().rev().map(|w| w.0).collect();
    assert_eq!(v.iter().map(|x| x.index).collect::<Vec<_>>(), idx);
    assert_close(v[2].t_exit, 3.0, 1e-14, "reverse gap start");
    assert_close(v[3].t_enter, 4.0, 1e-14, "reverse gap end");
    check_invariants(&grid, &ray, &v, "reverse");
}

#[test]
fn sector_straddling_zero() {
    // Polar range [-pi/4, pi/4] in two bins split at 0 (the half-plane y = 0, x > 0).
    // Along (2, -3 + t, z): inside for |y| < 2 (t in (1, 5)), bin 0 for y < 0, bin 1 for
    // y >= 0; r = sqrt(4 + y^2 + z^2) in [2, 3) for these z: shell 2.
    for (lo_a, hi_a, n_a) in [(0.0, TAU, 1), (-0.5, 0.5, 2)] {
        let grid = SphericalGrid::builder(Convention::Seed)
            .radial(Edges::uniform(0.0, 4.0, 4))
            .polar(Edges::uniform(-FRAC_PI_4, FRAC_PI_4, 2))
            .azimuthal(Edges::uniform(lo_a, hi_a, n_a))
            .build()
            .unwrap();
        assert_eq!(grid.polar_edges()[1], 0.0);
        for z in [0.0, 0.25] {
            // Azimuthal atan2(z, 2) is 0 or 0.124: bin 0 of the full circle, bin 1 of
            // [-0.5, 0.5].
            let a = if n_a == 1 { 0 } else { 1 };
            let ray = Ray::new(DVec3::new(2.0, -3.0, z), DVec3::Y);
            let want = [(vi(2, 0, a), 1.0, 3.0), (vi(2, 1, a), 3.0, 5.0)];
            assert_walk(&grid, &ray, &want, &format!("{ray:?}"));
        }
        // Through the wedge's apex line (the z axis): the angle jumps by pi, from the
        // wedge (x > 0) to the opposite side, outside. (4,0.5,0.25) -> (-4,-0.5,0.25).
        let ray = Ray::new(DVec3::new(4.0, 0.5, 0.25), DVec3::new(-1.0, -0.125, 0.0));
        let v = grid.walk_vec(&ray).unwrap();
        check_invariants(&grid, &ray, &v, "apex");
        assert!(v.iter().all(|x| x.index.polar == 1), "{v:?}");
        // It leaves at the apex line (t = 4), or earlier where atan2(0.25, 4 - t) reaches
        // the azimuthal range's top 0.5.
        let end = if n_a == 1 {
            4.0
        } else {
            4.0 - 0.25 / 0.5f64.tan()
        };
        assert_close(v.last().unwrap().t_exit, end, 1e-13, "apex");
    }
}

#[test]
fn sector_boundary_planes() {
    // Seed polar range [0, pi/2]: its top edge is the half-plane x = 0, y > 0 (closed,
    // in the last bin), its lower edge y = 0, x > 0 (bin 0).
    let grid = SphericalGrid::builder(Convention::Seed)
        .radial(Edges::uniform(0.0, 4.0, 4))
        .polar(Edges::uniform(0.0, FRAC_PI_2, 2))
        .azimuthal(Edges::uniform(0.0, TAU, 4))
        .build()
        .unwrap();
    // In x = 0 along y at z = 0.5: y < 0 is polar 3pi/2 (outside); y > 0 is pi/2, the top
    // edge: bin 1. Azimuthal atan2(0.5, 0) = pi/2: bin 1. Enters where the line meets
    // the z axis (t = 8): the expected walk is the outward half of `axis_walk` (the
    // inward half, bins (9, 9) as placeholders, is outside the sector).
    let ray = Ray::new(DVec3::new(0.0, -8.0, 0.5), DVec3::Y);
    let want: Vec<_> = axis_walk(8.0, 0.25, (9, 9), (1, 1))
        .into_iter()
        .skip(4)
        .collect();
    assert_walk(&grid, &ray, &want, "top edge plane");
    // In y = 0 along x at z = 0.5: x < 0 is polar pi (outside), x > 0 polar 0: bin 0.
    let ray = Ray::new(DVec3::new(-8.0, 0.0, 0.5), DVec3::X);
    let want: Vec<_> = axis_walk(8.0, 0.25, (9, 9), (0, 0))
        .into_iter()
        .skip(4)
        .collect();
    assert_walk(&grid, &ray, &want, "lower edge plane");
    // In x = 0 with y < 0 only (o = (0, -8, 0.5), walked to t = 7.5): never inside.
    let ray = Ray::with_range(DVec3::new(0.0, -8.0, 0.5), DVec3::Y, 0.0, 7.5);
    assert!(grid.walk_vec(&ray).unwrap().is_empty());
}

#[test]
fn nearly_through_the_centre() {
    // Lines passing the centre at 10^-k of the radius: the fans sweep half a turn within
    // ~10^-k, their crossings merge once closer than the event tolerance. Checked against
    // the brute-force reference (which merges the same way), the invariants and the chord.
    let grids = [
        seed_grid(Edges::uniform(0.0, 4.0, 4), 6, 8),
        physics_grid(Edges::uniform(0.0, 4.0, 4), 6, 8),
        seed_grid(Edges::uniform(0.0, 1.0, 1024), 1024, 1024),
        physics_grid(Edges::uniform(0.0, 1.0, 1024), 1024, 1024),
    ];
    let mut rng = Rng(0xcea7);
    let mut compared = 0;
    for grid in &grids {
        let r = grid.r_max();
        for k in [1, 3, 6, 9, 12, 13, 14, 15, 16, 18, 30, 100, 300] {
            for _ in 0..6 {
                let d = rng.direction();
                let off = d.any_orthonormal_vector() * (r * 10f64.powi(-k));
                let ray = Ray::new(off - d * (3.0 * r), d * rng.range(0.5, 2.0) / r);
                let ctx = format!("1e-{k}: {ray:?}");
                let v = grid.walk_vec(&ray).unwrap();
                check_invariants(grid, &ray, &v, &ctx);
                assert_chord(grid, &ray, &v, &ctx);
                assert_contiguous(&v, &ctx);
                let line = line_dd(&ray, DVec3::ZERO);
                let tol = grid.time_tolerance(&ray).unwrap()
                    + 1e-11 * (r / line.speed() + line.tc.f().abs());
                // Crossings spaced about the event tolerance apart merge or not by
                // rounding: no unique expected sequence; the invariants still hold.
                let (want, ambiguous) = reference_walk_checked(grid, &ray);
                if !ambiguous {
                    assert_same_walk(&v, &want, tol, &ctx);
                    compared += 1;
                }
            }
        }
    }
    // With 1024 bins two fans' crossings interleave at ~1e-12 spacing once the line
    // passes within ~1e-9 of the centre, so some pair is always about the tolerance
    // apart; the small grids stay unambiguous except near 1e-13 .. 1e-14 (149 of 312).
    assert!(compared > 120, "only {compared} unambiguous rays");
}
