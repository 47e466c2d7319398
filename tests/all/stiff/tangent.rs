//! Tangent and nearly tangent rays: a touch is no crossing.

use super::*;

/// Expected walk in a grid with one angular bin: inward through the shells whose inner
/// radius exceeds `h`, the innermost shell reached (`r_m <= h`) in one piece (a tangent
/// touch is no crossing), outward again; or two runs around the hollow core if `h < r_0`.
fn radial_only_expected(radii: &[f64], line: &LineDD) -> Vec<(VoxelIndex, f64, f64)> {
    let n = radii.len() - 1;
    let sq = |r: f64| DD::new(r) * DD::new(r);
    if line.h2 >= sq(radii[n]) {
        return Vec::new();
    }
    // m: innermost shell reached, -1 for the core.
    let m = (0..=n)
        .rev()
        .find(|&k| sq(radii[k]) <= line.h2)
        .map_or(-1, |k| k as i64);
    let tm = |k: usize| line.crossings(radii[k]).unwrap().0;
    let tp = |k: usize| line.crossings(radii[k]).unwrap().1;
    let mut w = Vec::new();
    for i in ((m + 1) as usize..n).rev() {
        w.push((vi(i as u32, 0, 0), tm(i + 1), tm(i)));
    }
    if m >= 0 {
        let m = m as usize;
        w.push((vi(m as u32, 0, 0), tm(m + 1), tp(m + 1)));
    }
    for i in (m + 1) as usize..n {
        w.push((vi(i as u32, 0, 0), tp(i), tp(i + 1)));
    }
    w
}

/// Compares with the expected walk, each time to within its crossing bound.
#[track_caller]
fn assert_radial_walk(grid: &SphericalGrid, ray: &Ray, h_exact: bool, ctx: &str) -> Vec<Visit> {
    let line = line_dd(ray, grid.center());
    let want = radial_only_expected(grid.radial_edges(), &line);
    let got = grid.walk_vec(ray).unwrap();
    let want_idx: Vec<[u32; 3]> = want.iter().map(|w| w.0.to_array()).collect();
    assert_eq!(indices(&got), want_idx, "{ctx}: got {got:?}");
    // Each expected time is a crossing of a known shell.
    let bound = |t: f64| {
        grid.radial_edges()
            .iter()
            .filter_map(|&r| {
                let (a, b) = line.crossings(r)?;
                (a == t || b == t).then(|| line.crossing_bound(t, r, h_exact))
            })
            .fold(0.0, f64::max)
    };
    for (k, (g, w)) in got.iter().zip(&want).enumerate() {
        assert_close(
            g.t_enter,
            w.1,
            bound(w.1),
            &format!("{ctx}: visit {k} t_enter"),
        );
        assert_close(
            g.t_exit,
            w.2,
            bound(w.2),
            &format!("{ctx}: visit {k} t_exit"),
        );
    }
    check_invariants(grid, ray, &got, ctx);
    assert_chord(grid, ray, &got, ctx);
    got
}

const DELTAS: [f64; 5] = [1e-6, 1e-8, 1e-10, 1e-12, 1e-14];

#[test]
fn tangent_and_nearly_tangent_axis_aligned() {
    // Hollow core r < 1, shells [1,2), [2,3), [3,4); one angular bin. Along +-x at
    // offset y0 the walker's impact distance is y0 exactly, so the side is exact even one
    // ulp away from the shell.
    let grid = SphericalGrid::builder(Convention::Seed)
        .radial(Edges::explicit([1.0, 2.0, 3.0, 4.0]))
        .build()
        .unwrap();
    for (k, r) in [1.0f64, 2.0, 3.0, 4.0].into_iter().enumerate() {
        let mut offsets = vec![
            (r, "exact"),
            (r.next_down(), "1 ulp inside"),
            (r.next_up(), "1 ulp outside"),
        ];
        for d in DELTAS {
            offsets.push((r * (1.0 - d), "inside"));
            offsets.push((r * (1.0 + d), "outside"));
        }
        for (y0, what) in offsets {
            for (o, d) in [
                (DVec3::new(-8.0, y0, 0.0), DVec3::X),
                (DVec3::new(8.0, -y0, 0.0), -DVec3::X),
                (DVec3::new(0.0, y0, -8.0), DVec3::Z),
            ] {
                let ray = Ray::new(o, d);
                let ctx = format!("shell {k} ({what}) {ray:?}");
                let got = assert_radial_walk(&grid, &ray, true, &ctx);
                // The derived expectation, stated directly: inside a shell, the ray visits
                // the shell below it (the core is outside the grid); on or outside it, not.
                let below = got.iter().any(|v| (v.index.radial as usize) < k);
                let gap = got.windows(2).any(|w| w[0].t_exit < w[1].t_enter);
                let inside = y0 < r;
                match k {
                    0 => assert_eq!(gap, inside, "{ctx}"),
                    3 => assert_eq!(got.is_empty(), !inside, "{ctx}"),
                    _ => assert_eq!(below, inside, "{ctx}"),
                }
                if k == 3 && inside {
                    // Just inside the outer sphere: one short visit of the outer shell.
                    assert_eq!(got.len(), 1, "{ctx}");
                }
            }
        }
    }
}

#[test]
fn nearly_tangent_tilted() {
    // Direction (3,4,12) (|d| = 13) with the offset along (4,-3,0)/5, perpendicular to it:
    // the walker's impact distance is good to an ulp or two, far below 1e-14 relative, so
    // the side is still certain; times get the conditioning term of the bound.
    let grid = SphericalGrid::builder(Convention::Seed)
        .radial(Edges::explicit([1.0, 2.0, 3.0, 4.0]))
        .build()
        .unwrap();
    let d = DVec3::new(3.0, 4.0, 12.0);
    let u = DVec3::new(0.8, -0.6, 0.0);
    for (k, r) in [1.0f64, 2.0, 3.0, 4.0].into_iter().enumerate() {
        for delta in DELTAS {
            for sign in [-1.0, 1.0] {
                let h = r * (1.0 + sign * delta);
                let ray = Ray::new(u * h - d, d);
                let ctx = format!("shell {k}, offset {sign:+} {delta:e}: {ray:?}");
                let line = line_dd(&ray, DVec3::ZERO);
                // The constructed line is on the intended side (rounding of the
                // construction is ~1e-16 relative).
                let rr = DD::new(r) * DD::new(r);
                assert_eq!(line.h2 < rr, sign < 0.0, "{ctx}");
                let got = assert_radial_walk(&grid, &ray, false, &ctx);
                let below = got.iter().any(|v| (v.index.radial as usize) < k);
                let gap = got.windows(2).any(|w| w[0].t_exit < w[1].t_enter);
                match k {
                    0 => assert_eq!(gap, sign < 0.0, "{ctx}"),
                    3 => assert_eq!(got.is_empty(), sign > 0.0, "{ctx}"),
                    _ => assert_eq!(below, sign < 0.0, "{ctx}"),
                }
            }
        }
    }
}

#[test]
fn tangent_touch_at_a_plane_crossing() {
    // Seed, shells [1,2),[2,3),[3,4) (hollow), polar edges at multiples of pi/2. The ray
    // (-8,2,0) + t x touches r = 2 at t = 8, exactly where it crosses the polar edge pi/2
    // (the half-plane x = 0, y > 0): one transition, shell 1 throughout, no sliver.
    let grid = SphericalGrid::builder(Convention::Seed)
        .radial(Edges::explicit([1.0, 2.0, 3.0, 4.0]))
        .polar(Edges::uniform(0.0, TAU, 4))
        .build()
        .unwrap();
    let ray = Ray::new(DVec3::new(-8.0, 2.0, 0.0), DVec3::X);
    let (s5, s12) = (5f64.sqrt(), 12f64.sqrt());
    let want = [
        (vi(2, 1, 0), 8.0 - s12, 8.0 - s5),
        (vi(1, 1, 0), 8.0 - s5, 8.0),
        (vi(1, 0, 0), 8.0, 8.0 + s5),
        (vi(2, 0, 0), 8.0 + s5, 8.0 + s12),
    ];
    assert_walk(&grid, &ray, &want, "touch at plane");
    // Starting at the touching point itself: it moves into shell 1 (radius grows).
    let ray = Ray::new(DVec3::new(0.0, 2.0, 0.0), DVec3::X);
    let want = [(vi(1, 0, 0), 0.0, s5), (vi(2, 0, 0), s5, s12)];
    assert_walk(&grid, &ray, &want, "start at touch");
    let got = grid.walk_vec(&ray).unwrap();
    assert_eq!(got[0].t_enter, 0.0);
}

/// Rays grazing the outer sphere from inside that start 1e-13 to 1e-11 (of the time the ray
/// takes to cross the radius) before their exit: the start point rounds onto the sphere,
/// or past it, yet the ray is inside for longer than the event tolerance, so the walk is
/// one visit from `t_begin` to the exit. Where the exit time itself is uncertain by more
/// than that stay (a grazing line whose impact distance rounds: the half-chord amplifies
/// its error, [`LineDD::crossing_bound`]), the walk is that visit or nothing. The f64
/// kernels report the scalar walker's walk bit for bit; the f32 kernels, which cannot
/// resolve so short a visit (`Kernel`'s bound), report nothing outside `[t_begin, exit]`.
/// (Without the rounding guard in `Shells::new` the start was taken as outside and the
/// visit lost, in the scalar walker and the packets alike.)
#[test]
fn starts_just_before_a_grazing_exit_keep_their_last_visit() {
    use spherical_traversal::Kernel;
    let grid = seed_grid(Edges::uniform(0.0, 1.0, 4), 4, 4);
    let cl = Classifier::new(&grid);
    // (closest-approach direction, direction of travel, speeds): along the axes with
    // speeds that are powers of two the walker's impact distance is exact; tilted, it is
    // rounded and the exit time carries its conditioning.
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let frames = [
        (DVec3::Y, DVec3::X, [1.0, 0.5, 4.0]),
        (DVec3::Z, -DVec3::Y, [1.0, 0.5, 4.0]),
        (-DVec3::X, DVec3::Z, [1.0, 0.5, 4.0]),
        (-DVec3::Y, -DVec3::X, [1.0, 0.5, 4.0]),
        (
            DVec3::new(s, s, 0.0),
            DVec3::new(-s, s, 0.0),
            [1.0, 0.37, 2.9],
        ),
        (
            DVec3::new(0.48, 0.6, 0.64),
            DVec3::new(0.8, -0.6, 0.0),
            [1.0, 0.37, 2.9],
        ),
    ];
    let mut cases = Vec::new();
    for (u, d, speeds) in frames {
        for gap in [1e-10, 1e-8, 1e-6, 1e-4] {
            for before in [1e-13, 3e-13, 1e-12, 3e-12, 1e-11] {
                for speed in speeds {
                    let h = 1.0 - gap;
                    let probe = Ray::new(u * h, d * speed);
                    let exit = line_dd(&probe, grid.center()).crossings(1.0).unwrap().1;
                    let t_begin = exit - before / speed;
                    let ray = Ray::with_range(u * h, d * speed, t_begin, f64::INFINITY);
                    let h_exact = u.abs().max_element() == 1.0 && speed != 0.37 && speed != 2.9;
                    cases.push((ray, exit, h_exact));
                }
            }
        }
    }
    // The fixed case is the first: origin (0, 1 - 1e-10, 0), direction +x.
    assert_eq!(cases[0].0.origin, DVec3::new(0.0, 1.0 - 1e-10, 0.0));
    let rays: Vec<Ray> = cases.iter().map(|c| c.0).collect();
    let (mut scalar, mut resolved) = (Vec::new(), 0);
    for (ray, exit, h_exact) in &cases {
        let ctx = format!("{ray:?}");
        let visits = grid.walk_vec(ray).unwrap();
        let line = line_dd(ray, grid.center());
        let bound = line.crossing_bound(*exit, 1.0, *h_exact);
        check_invariants(&grid, ray, &visits, &ctx);
        scalar.push(visits.clone());
        if exit - ray.t_begin <= 2.0 * bound && visits.is_empty() {
            continue;
        }
        resolved += (exit - ray.t_begin > 2.0 * bound) as usize;
        assert!(
            !*h_exact || exit - ray.t_begin > 2.0 * bound,
            "{ctx}: bound {bound:e}"
        );
        assert_eq!(visits.len(), 1, "{ctx}: bound {bound:e}: {visits:?}");
        let v = visits[0];
        // The visit's midpoint rounds onto the sphere; moved in towards the centre (the
        // same angles), it lies in the same voxel of the outermost shell, [0.75, 1).
        let mid = ray.origin + ray.direction * (0.5 * (ray.t_begin + exit)) - grid.center();
        assert_eq!(Some(v.index), cl.voxel(mid * 0.9), "{ctx}: {v:?}");
        assert_eq!(v.t_enter.to_bits(), ray.t_begin.to_bits(), "{ctx}: {v:?}");
        assert_close(v.t_exit, *exit, bound, &ctx);
    }
    // Every stay of an exact line, and some of the others, are longer than the exit
    // time's uncertainty.
    let exact = cases.iter().filter(|c| c.2).count();
    assert!(
        exact == 240 && resolved > exact,
        "{resolved} of {} resolved",
        cases.len()
    );
    for &kernel in Kernel::ALL {
        let csr = grid.batch().kernel(kernel).threads(1).walk_csr(&rays[..]);
        assert!(csr.errors.is_empty(), "{kernel}: {:?}", csr.errors);
        for (i, want) in scalar.iter().enumerate() {
            let got = csr.visits_of(i);
            if kernel.is_double() {
                assert_eq!(got, &want[..], "{kernel}: {:?}", rays[i]);
            } else {
                let (t_begin, exit) = (rays[i].t_begin, cases[i].1);
                let slack = 1e-5 / rays[i].direction.length();
                for v in got {
                    assert!(
                        v.t_enter >= t_begin && v.t_exit <= exit + slack,
                        "{kernel}: {:?}: {got:?}",
                        rays[i]
                    );
                }
            }
        }
    }
}
