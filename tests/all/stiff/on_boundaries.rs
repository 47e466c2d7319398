//! Rays starting or ending on boundaries.

use super::*;

#[test]
fn start_on_a_shell() {
    let grid = grid444(Convention::Seed);
    let s11 = 11f64.sqrt();
    // (2,2,1) has r = 3 exactly. Moving in -x the radius falls (r^2 = (2-t)^2 + 5): the
    // ray belongs to shell 2 from t = 0. At t = 2 (x = 0) it crosses the polar edge pi/2
    // and the azimuthal edge pi/2 at once; back at r = 3 at t = 4; out at 2 + sqrt(11).
    let ray = Ray::new(DVec3::new(2.0, 2.0, 1.0), -DVec3::X);
    let want = [
        (vi(2, 0, 0), 0.0, 2.0),
        (vi(2, 1, 1), 2.0, 4.0),
        (vi(3, 1, 1), 4.0, 2.0 + s11),
    ];
    assert_walk(&grid, &ray, &want, "inward from r = 3");
    assert_eq!(grid.walk_vec(&ray).unwrap()[0].t_enter, 0.0);
    // (-2,2,1), r = 3, moving in -x: the radius grows, shell 3 from t = 0.
    let ray = Ray::new(DVec3::new(-2.0, 2.0, 1.0), -DVec3::X);
    assert_walk(
        &grid,
        &ray,
        &[(vi(3, 1, 1), 0.0, s11 - 2.0)],
        "outward from r = 3",
    );
    // Starting on the outer sphere (4,0,0)... moving out: nothing; moving in: the inside.
    let ray = Ray::new(DVec3::new(0.0, 4.0, 0.0), DVec3::Y);
    assert!(grid.walk_vec(&ray).unwrap().is_empty());
    let ray = Ray::new(DVec3::new(0.0, 0.0, 4.0), DVec3::new(1.0, 0.0, -1.0));
    let v = grid.walk_vec(&ray).unwrap();
    // Exactly t_begin: see `start_on_the_outer_sphere_enters_at_t_begin`.
    assert_eq!(v[0].t_enter, 0.0);
    assert_eq!(v[0].index.radial, 3);
    check_invariants(&grid, &ray, &v, "in from the outer sphere");
    assert_chord(&grid, &ray, &v, "in from the outer sphere");
}

/// Crossings within the event tolerance after `t_begin` count as at `t_begin` (a ray
/// starting on a boundary belongs to the voxel it moves into), for the outer sphere as for
/// interior shells and planes (`start_on_a_shell`): starting exactly on it, moving in, the
/// first visit begins at `t_begin` itself, with no gap `[t_begin, t_enter)` in the chord
/// (a rounded entry time once came out an ulp late here). At `t_end` on the outer sphere
/// the last visit ends at `t_end` exactly.
#[test]
fn start_on_the_outer_sphere_enters_at_t_begin() {
    let grid = grid444(Convention::Seed);
    // (0,0,4) and (-4,0,0) are on the outer sphere r = 4; both rays move inward.
    for (o, d) in [
        (DVec3::new(0.0, 0.0, 4.0), DVec3::new(1.0, 0.0, -1.0)),
        (DVec3::new(-4.0, 0.0, 0.0), DVec3::new(1.0, 0.0, 1.0)),
    ] {
        let ray = Ray::new(o, d);
        let v = grid.walk_vec(&ray).unwrap();
        // Got 4.440892098500626e-16 for both.
        assert_eq!(v[0].t_enter, 0.0, "{ray:?}: {:?}", v[0]);
    }
    // The mirror case is exact: ending on the outer sphere at t_end = 4.
    let ray = Ray::with_range(
        DVec3::new(-4.0, 0.0, 0.0),
        DVec3::new(1.0, 0.0, 1.0),
        0.0,
        4.0,
    );
    assert_eq!(grid.walk_vec(&ray).unwrap().last().unwrap().t_exit, 4.0);
}

#[test]
fn start_and_end_at_crossing_times() {
    // (-8,2,1) + t x: h^2 = 5; r = 3 at x = -+2 (t = 6, 10), r = 4 at t = 8 -+ sqrt(11);
    // the planes x = 0 (polar pi/2 and azimuthal pi/2) at t = 8.
    let grid = grid444(Convention::Seed);
    let o = DVec3::new(-8.0, 2.0, 1.0);
    let s11 = 11f64.sqrt();
    let full = [
        (vi(3, 1, 1), 8.0 - s11, 6.0),
        (vi(2, 1, 1), 6.0, 8.0),
        (vi(2, 0, 0), 8.0, 10.0),
        (vi(3, 0, 0), 10.0, 8.0 + s11),
    ];
    let range = |a: f64, b: f64| Ray::with_range(o, DVec3::X, a, b);
    assert_walk(&grid, &range(0.0, f64::INFINITY), &full, "full");
    let clip = |a: f64, b: f64| -> Vec<(VoxelIndex, f64, f64)> {
        full.iter()
            .filter(|w| w.2 > a && w.1 < b)
            .map(|w| (w.0, w.1.max(a), w.2.min(b)))
            .collect()
    };
    for (a, b) in [
        (6.0, f64::INFINITY),
        (0.0, 6.0),
        (8.0, 30.0),
        (0.0, 8.0),
        (6.0, 8.0),
        (6.0, 10.0),
    ] {
        let ray = range(a, b);
        let want = clip(a, b);
        assert_walk(&grid, &ray, &want, &format!("[{a}, {b}]"));
        let v = grid.walk_vec(&ray).unwrap();
        // Start / end times are t_begin / t_end themselves where they are inside.
        if a > 0.0 {
            assert_eq!(v[0].t_enter, a);
        }
        if b < 8.0 + s11 {
            assert_eq!(v.last().unwrap().t_exit, b);
        }
    }
    // Empty ranges inside the grid and at a crossing: no visit of zero length.
    for t in [6.0, 7.0, 8.0] {
        assert!(grid.walk_vec(&range(t, t)).unwrap().is_empty());
    }
    // One ulp off a crossing: within the event tolerance it counts as at the crossing,
    // and no sliver (shorter than the tolerance) is reported.
    let tol = grid.time_tolerance(&range(0.0, 1.0)).unwrap();
    assert!(tol > 4.0 * EPS * 8.0 && tol < 1e-12);
    for (a, b, first, last) in [
        (6f64.next_down(), 30.0, vi(2, 1, 1), vi(3, 0, 0)),
        (6f64.next_up(), 30.0, vi(2, 1, 1), vi(3, 0, 0)),
        (8f64.next_down(), 30.0, vi(2, 0, 0), vi(3, 0, 0)),
        (0.0, 8f64.next_up(), vi(3, 1, 1), vi(2, 1, 1)),
        (0.0, 8f64.next_down(), vi(3, 1, 1), vi(2, 1, 1)),
        (0.0, 10f64.next_up(), vi(3, 1, 1), vi(2, 0, 0)),
    ] {
        let ray = range(a, b);
        let v = grid.walk_vec(&ray).unwrap();
        let ctx = format!("[{a:?}, {b:?}] {v:?}");
        assert_eq!(v[0].index, first, "{ctx}");
        assert_eq!(v.last().unwrap().index, last, "{ctx}");
        assert!(v.iter().all(|x| x.dt() > tol), "{ctx}");
        if a > 0.0 {
            assert_eq!(v[0].t_enter, a, "{ctx}");
        }
        if b < 8.0 + s11 {
            assert_eq!(v.last().unwrap().t_exit, b, "{ctx}");
        }
        check_invariants(&grid, &ray, &v, &ctx);
        assert_chord(&grid, &ray, &v, &ctx);
    }
}

#[test]
fn start_on_a_plane() {
    let grid = grid444(Convention::Seed);
    // (-2,0,0.5) is on the polar edge pi (the half-plane y = 0, x < 0). Moving into y > 0
    // the polar angle drops below pi: bin 1; into y < 0 it exceeds pi: bin 2. r = 2.06:
    // shell 2; azimuthal atan2(0.5, -2) in (pi/2, pi): bin 1.
    for (d, polar) in [
        (DVec3::new(1.0, 1.0, 0.0), 1),
        (DVec3::new(1.0, -1.0, 0.0), 2),
    ] {
        let ray = Ray::new(DVec3::new(-2.0, 0.0, 0.5), d);
        let v = grid.walk_vec(&ray).unwrap();
        let ctx = format!("{ray:?}");
        assert_eq!(v[0].index, vi(2, polar, 1), "{ctx}");
        assert_eq!(v[0].t_enter, 0.0, "{ctx}");
        // r = 2 is crossed at 2t^2 - 4t + 0.25 = 0, t = 1 - sqrt(14)/4.
        let t1 = 1.0 - 14f64.sqrt() / 4.0;
        assert_close(v[0].t_exit, t1, time_bound(t1, 4.0, d.length()), &ctx);
        check_invariants(&grid, &ray, &v, &ctx);
        assert_chord(&grid, &ray, &v, &ctx);
        let want = reference_walk(&grid, &ray);
        assert_same_walk(&v, &want, 1e-14, &ctx);
    }
}

#[test]
fn start_and_end_at_the_centre() {
    let grid = grid444(Convention::Seed);
    let cl = Classifier::new(&grid);
    let d = DVec3::new(0.3, 0.5, 0.7);
    let len = d.length();
    // From the centre: the voxels of direction d, shells 0..3, crossing r at r / |d|.
    let (p, a) = bins_of(&cl, d);
    let want: Vec<_> = (0..4u32)
        .map(|i| (vi(i, p, a), f64::from(i) / len, f64::from(i + 1) / len))
        .collect();
    let ray = Ray::new(DVec3::ZERO, d);
    assert_walk(&grid, &ray, &want, "from centre");
    assert_eq!(grid.walk_vec(&ray).unwrap()[0].t_enter, 0.0);
    // To the centre: o = -8 d, t_end = 8: shells 3..0 with the voxels of -d.
    let (p, a) = bins_of(&cl, -d);
    let want: Vec<_> = (0..4u32)
        .rev()
        .map(|i| {
            (
                vi(i, p, a),
                8.0 - f64::from(i + 1) / len,
                8.0 - f64::from(i) / len,
            )
        })
        .collect();
    let ray = Ray::with_range(-d * 8.0, d, 0.0, 8.0);
    assert_walk(&grid, &ray, &want, "to centre");
    assert_eq!(grid.walk_vec(&ray).unwrap().last().unwrap().t_exit, 8.0);
    // From the centre by the time range: t_begin = 8 on o = -8 d, the voxels of d.
    let (p, a) = bins_of(&cl, d);
    let want: Vec<_> = (0..4u32)
        .map(|i| {
            (
                vi(i, p, a),
                8.0 + f64::from(i) / len,
                8.0 + f64::from(i + 1) / len,
            )
        })
        .collect();
    let ray = Ray::with_range(-d * 8.0, d, 8.0, f64::INFINITY);
    assert_walk(&grid, &ray, &want, "from centre by range");
    assert_eq!(grid.walk_vec(&ray).unwrap()[0].t_enter, 8.0);
}
