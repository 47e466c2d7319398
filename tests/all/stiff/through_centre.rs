//! Rays through the centre: the walk's jumps, both conventions.

use super::*;

/// A direction and the (polar, azimuthal) bins of `-d` and of `d`.
type BinsRow = (DVec3, (u32, u32), (u32, u32));

/// The walk of `ray` (through the centre at `t = k`, `want` its whole walk) started inside
/// the grid instead: in the middle of the visit before the one that leaves after `k`, at the
/// centre itself (which takes the bins after the jump) and in the middle of the visit after
/// that one. Each walks the rest of `want`, its first visit cut at the start.
#[track_caller]
fn assert_walk_from_inside(
    grid: &SphericalGrid,
    ray: &Ray,
    k: f64,
    want: &[(VoxelIndex, f64, f64)],
    ctx: &str,
) {
    let n = want.iter().position(|w| w.2 > k).unwrap();
    let middle = |w: &(VoxelIndex, f64, f64)| 0.5 * (w.1 + w.2);
    for t_begin in [middle(&want[n - 1]), k, middle(&want[n + 1])] {
        let from = Ray::with_range(ray.origin, ray.direction, t_begin, f64::INFINITY);
        let mut rest: Vec<_> = want.iter().copied().filter(|w| w.2 > t_begin).collect();
        rest[0].1 = t_begin;
        assert_walk(grid, &from, &rest, &format!("{ctx} from t = {t_begin}"));
    }
}

#[test]
fn through_centre_seed_special_directions() {
    // Polar edges at multiples of pi/4 (those at multiples of pi/2 exact), azimuthal at
    // multiples of pi/2. Table: direction, (polar, azimuthal) bins of -d, of d, worked out
    // by hand from atan2(y, x) and atan2(z, x) in [0, 2 pi) (undefined angle = 0).
    let grid = seed_grid(Edges::uniform(0.0, 10.0, 5), 8, 4);
    assert_eq!(grid.radial_edges(), [0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
    let cl = Classifier::new(&grid);
    let table: &[BinsRow] = &[
        // -d = -x: polar pi (bin 4), az pi (bin 2); d: both 0.
        (DVec3::X, (4, 2), (0, 0)),
        (DVec3::new(1.0, -0.0, -0.0), (4, 2), (0, 0)),
        (-DVec3::X, (0, 0), (4, 2)),
        // -y: polar 3pi/2 (bin 6); on the y axis the azimuthal angle is undefined: 0.
        (DVec3::Y, (6, 0), (2, 0)),
        (-DVec3::Y, (2, 0), (6, 0)),
        // On the z axis the polar angle is undefined: 0; az of -z is 3pi/2 (bin 3).
        (DVec3::Z, (0, 3), (0, 1)),
        (-DVec3::Z, (0, 1), (0, 3)),
        // -d = (-1,0,-1): polar pi, az 5pi/4 (bin 2); d: polar 0, az pi/4 (bin 0).
        (DVec3::new(1.0, 0.0, 1.0), (4, 2), (0, 0)),
        // -d = (0.5,-0.25,0): polar 2pi - 0.4636 (bin 7), az 0; d: polar 2.678 (bin 3), az pi.
        (DVec3::new(-0.5, 0.25, 0.0), (7, 0), (3, 2)),
        // -d = (0,-0.2,-0.9): polar 3pi/2 (bin 6), az 3pi/2 (bin 3); d: pi/2, pi/2.
        (DVec3::new(0.0, 0.2, 0.9), (6, 3), (2, 1)),
        // -d = (-0.3,0,0.7): polar pi, az 1.975 (bin 1); d: polar 0, az 5.117 (bin 3).
        (DVec3::new(0.3, 0.0, -0.7), (4, 1), (0, 3)),
        // Tiny and huge magnitudes do not change the angles.
        (DVec3::new(0.0, 3e-30, 0.0), (6, 0), (2, 0)),
        (DVec3::new(-1e30, 0.0, 0.0), (0, 0), (4, 2)),
    ];
    for &(d, before, after) in table {
        // The table agrees with the atan2 classification of the direction.
        assert_eq!(bins_of(&cl, -d), before, "{d:?}");
        assert_eq!(bins_of(&cl, d), after, "{d:?}");
        let k = start_factor(d, 10.0);
        let ray = Ray::new(-d * k, d);
        let want = through_centre_expected(&grid, d, k, before, after);
        assert_eq!(want.len(), 10);
        assert_walk(&grid, &ray, &want, &format!("{ray:?}"));
        assert_walk_from_inside(&grid, &ray, k, &want, &format!("{ray:?}"));
        let got = grid.walk_vec(&ray).unwrap();
        // Native indexing: radial N-1..0, 0..N-1; seed indexing: 1..N, N..1.
        let radial: Vec<u32> = got.iter().map(|v| v.index.radial).collect();
        assert_eq!(radial, [4, 3, 2, 1, 0, 0, 1, 2, 3, 4]);
        let seed: Vec<u32> = got.iter().map(|v| v.index.to_seed(5)[0]).collect();
        assert_eq!(seed, [1, 2, 3, 4, 5, 5, 4, 3, 2, 1]);
        assert_chord(&grid, &ray, &got, &format!("{ray:?}"));
        assert_contiguous(&got, &format!("{ray:?}"));
    }
}

#[test]
fn through_centre_seed_random_directions() {
    let mut rng = Rng(0xce47e);
    for (np, na) in [(8, 4), (6, 10), (3, 7)] {
        let grid = seed_grid(Edges::uniform(0.0, 10.0, 5), np, na);
        let cl = Classifier::new(&grid);
        let mut tested = 0;
        while tested < 60 {
            let d = rng.direction() * 2f64.powi(rng.below(21) as i32 - 10);
            if cl.angular_margin(d) < 1e-9 || cl.angular_margin(-d) < 1e-9 {
                continue; // angle within rounding of an edge: no analytic bin
            }
            tested += 1;
            let (before, after) = (bins_of(&cl, -d), bins_of(&cl, d));
            // Opposite directions: the polar angle jumps by exactly pi.
            let pa = (cl.polar_angle(d) - cl.polar_angle(-d)).rem_euclid(TAU);
            assert!((pa - PI).abs() < 1e-12);
            let k = start_factor(d, 10.0);
            let ray = Ray::new(-d * k, d);
            let want = through_centre_expected(&grid, d, k, before, after);
            let ctx = format!("np {np} na {na} {ray:?}");
            assert_walk(&grid, &ray, &want, &ctx);
            assert_walk_from_inside(&grid, &ray, k, &want, &ctx);
        }
    }
}

#[test]
fn through_centre_physics() {
    // Theta edges at multiples of pi/4, phi at multiples of pi/4. Table worked out by hand
    // from theta = acos(z / r) and phi = atan2(y, x) (phi on the z axis undefined: 0).
    let grid = physics_grid(Edges::uniform(0.0, 10.0, 5), 4, 8);
    let cl = Classifier::new(&grid);
    let table: &[BinsRow] = &[
        // -z: theta pi closes the last bin (3); +z: theta 0 (bin 0); phi 0 on the axis.
        (DVec3::Z, (3, 0), (0, 0)),
        (-DVec3::Z, (0, 0), (3, 0)),
        // In the plane z = 0 theta is pi/2 exactly: the bin starting at pi/2 (2).
        (DVec3::X, (2, 4), (2, 0)),
        (DVec3::Y, (2, 6), (2, 2)),
        (DVec3::new(0.3, -0.4, 0.0), (2, 2), (2, 6)),
        // d = (1,0,2): theta 0.4636 (bin 0), phi 0; -d: theta pi - 0.4636 (bin 3), phi pi.
        (DVec3::new(1.0, 0.0, 2.0), (3, 4), (0, 0)),
        // d = (-1,-0.5,-3): theta 2.78 (bin 3), phi 3.605 (bin 4); -d: theta 0.357,
        // phi 0.4636 (bins 0, 0).
        (DVec3::new(-1.0, -0.5, -3.0), (0, 0), (3, 4)),
    ];
    for &(d, before, after) in table {
        assert_eq!(bins_of(&cl, -d), before, "{d:?}");
        assert_eq!(bins_of(&cl, d), after, "{d:?}");
        let k = start_factor(d, 10.0);
        let ray = Ray::new(-d * k, d);
        let want = through_centre_expected(&grid, d, k, before, after);
        assert_walk(&grid, &ray, &want, &format!("{ray:?}"));
        assert_walk_from_inside(&grid, &ray, k, &want, &format!("{ray:?}"));
    }
    // Random directions, on grids with other bin counts.
    let mut rng = Rng(0xf1c5);
    for (nt, np) in [(6, 8), (7, 5)] {
        let grid = physics_grid(Edges::uniform(0.0, 10.0, 5), nt, np);
        let cl = Classifier::new(&grid);
        let mut tested = 0;
        while tested < 60 {
            let d = rng.direction() * rng.range(0.01, 100.0);
            if cl.angular_margin(d) < 1e-9 || cl.angular_margin(-d) < 1e-9 {
                continue;
            }
            tested += 1;
            // theta(-d) = pi - theta(d).
            assert!((cl.polar_angle(-d) - (PI - cl.polar_angle(d))).abs() < 1e-12);
            let k = start_factor(d, 10.0);
            let ray = Ray::new(-d * k, d);
            let want = through_centre_expected(&grid, d, k, bins_of(&cl, -d), bins_of(&cl, d));
            let ctx = format!("nt {nt} np {np} {ray:?}");
            assert_walk(&grid, &ray, &want, &ctx);
            assert_walk_from_inside(&grid, &ray, k, &want, &ctx);
        }
    }
}
