//! Extreme grids: far centres, tiny radii, many bins.

use super::*;

#[test]
fn unit_sphere_centred_at_1e7() {
    let c = DVec3::new(1e7, -1e7, 1e7);
    for conv in [Convention::Seed, Convention::Physics] {
        let polar = if conv == Convention::Seed {
            Edges::uniform(0.0, TAU, 8)
        } else {
            Edges::uniform(0.0, PI, 6)
        };
        let build = |centre: DVec3| {
            SphericalGrid::builder(conv)
                .center(centre)
                .radial(Edges::uniform(0.0, 1.0, 4))
                .polar(polar.clone())
                .azimuthal(Edges::uniform(0.0, TAU, 8))
                .build()
                .unwrap()
        };
        let far = build(c);
        let home = build(DVec3::ZERO);
        // Dyadic offsets: o = c + rel exactly (ulp of 1e7 is 2^-29), so the walk relative
        // to the centre is the same problem: identical voxels and times, bit for bit.
        for near in near_rays() {
            let rel = near.origin / 4.0;
            let o = c + rel;
            assert_eq!(o - c, rel);
            let ray = Ray::new(o, near.direction);
            let ray0 = Ray::new(rel, near.direction);
            let v = far.walk_vec(&ray).unwrap();
            assert_eq!(v, home.walk_vec(&ray0).unwrap(), "{ray:?}");
            assert!(v.len() >= 3, "{ray:?}");
            check_invariants(&far, &ray, &v, "1e7");
            assert_chord(&far, &ray, &v, "1e7");
        }
        // Arbitrary rays near that centre: invariants, chord and reference.
        let mut rng = Rng(0x1e7);
        for k in 0..100 {
            let ray = rng.ray_through_ball(c, 1.0);
            let ctx = format!("1e7 ray {k} {ray:?}");
            let v = far.walk_vec(&ray).unwrap();
            check_invariants(&far, &ray, &v, &ctx);
            assert_chord(&far, &ray, &v, &ctx);
            assert_contiguous(&v, &ctx);
            let line = line_dd(&ray, c);
            let tol =
                1e-11 * (1.0 / line.speed() + line.tc.f().abs()) + 2.0 * shell_slack(&far, &line);
            assert_same_walk(&v, &reference_walk(&far, &ray), tol, &ctx);
        }
    }
}

#[test]
fn sphere_of_radius_1e_minus_9() {
    let tiny = seed_grid(Edges::uniform(0.0, 1e-9, 4), 8, 8);
    // The same grid scaled by 2^30 (exactly: uniform edges scale with their bounds).
    let s = 2f64.powi(30);
    let big = seed_grid(Edges::uniform(0.0, 1e-9 * s, 4), 8, 8);
    for (a, b) in tiny.radial_edges().iter().zip(big.radial_edges()) {
        assert_eq!(a * s, *b);
    }
    for near in near_rays() {
        // Rays scaled with the grid: origin by 2^-30, same direction: times scale by 2^-30.
        let rb = Ray::new(near.origin * (1e-9 * s / 4.0), near.direction);
        let rt = Ray::new(rb.origin / s, rb.direction);
        let vb = big.walk_vec(&rb).unwrap();
        let vt = tiny.walk_vec(&rt).unwrap();
        assert!(vb.len() >= 3);
        assert_eq!(indices(&vt), indices(&vb), "{rt:?}");
        for (t, b) in vt.iter().zip(&vb) {
            assert_eq!(t.t_enter, b.t_enter / s);
            assert_eq!(t.t_exit, b.t_exit / s);
        }
        check_invariants(&tiny, &rt, &vt, "tiny");
        assert_chord(&tiny, &rt, &vt, "tiny");
    }
    let mut rng = Rng(0x1e9);
    for k in 0..100 {
        let ray = rng.ray_through_ball(DVec3::ZERO, 1e-9);
        let ctx = format!("tiny ray {k} {ray:?}");
        let v = tiny.walk_vec(&ray).unwrap();
        check_invariants(&tiny, &ray, &v, &ctx);
        assert_chord(&tiny, &ray, &v, &ctx);
        assert_contiguous(&v, &ctx);
        let line = line_dd(&ray, DVec3::ZERO);
        let tol =
            1e-11 * (1e-9 / line.speed() + line.tc.f().abs()) + 2.0 * shell_slack(&tiny, &line);
        assert_same_walk(&v, &reference_walk(&tiny, &ray), tol, &ctx);
    }
}

/// Edges strictly inside the arc swept from angle `a` to angle `b` (radians, the sweep
/// shorter than pi, in the sense of `sense`), for a periodic fan.
fn edges_swept(edges: &[f64], a: f64, b: f64, sense: f64) -> usize {
    let span = ((b - a) * sense).rem_euclid(TAU);
    assert!(span < PI);
    edges[..edges.len() - 1]
        .iter()
        .filter(|&&e| {
            let x = ((e - a) * sense).rem_euclid(TAU);
            x > 0.0 && x < span
        })
        .count()
}

#[test]
fn bins_1024_axis_aligned_crossing_counts() {
    // With 1024 bins per axis, a ray along an axis at an offset crosses: each interior
    // shell it reaches twice; each fan edge inside the arc its projected angle sweeps
    // once; each cone edge between its extreme thetas twice (X, Y) or once (Z). The
    // visits are one more than the crossings (no two coincide at these offsets).
    let seed = seed_grid(Edges::uniform(0.0, 1.0, 1024), 1024, 1024);
    let phys = physics_grid(Edges::uniform(0.0, 1.0, 1024), 1024, 1024);
    let offsets = [
        (0.1, 0.05),
        (-0.3, 0.2),
        (0.5, -0.7),
        (-0.01, -0.02),
        (0.123, 0.456),
    ];
    for grid in [&seed, &phys] {
        let radial = grid.radial_edges();
        let fan_p = grid.polar_edges();
        let fan_a = grid.azimuthal_edges();
        for &(p, q) in &offsets {
            for axis in 0..3 {
                // Direction e_axis; the offset in the two other coordinates (cyclic).
                let mut o = [0.0; 3];
                o[axis] = -2.0;
                o[(axis + 1) % 3] = p;
                o[(axis + 2) % 3] = q;
                let mut d = [0.0; 3];
                d[axis] = 1.0;
                let (o, d) = (DVec3::from_array(o), DVec3::from_array(d));
                let ray = Ray::new(o, d);
                let h = (p * p + q * q).sqrt();
                let w = (1.0 - h * h).sqrt();
                let (p_in, p_out) = (o + d * (2.0 - w), o + d * (2.0 + w));
                let shells = 2 * radial[1..1024].iter().filter(|&&r| r > h).count();
                // A fan in the plane (u, v): crossings of the arc from P_in to P_out.
                let fan = |edges: &[f64], u: usize, v: usize| -> usize {
                    let (du, dv) = (d[u], d[v]);
                    if du == 0.0 && dv == 0.0 {
                        return 0; // parallel to the fan's axis: constant angle
                    }
                    let sense = (o[u] * dv - o[v] * du).signum();
                    let a = fan_angle(p_in[u], p_in[v]);
                    let b = fan_angle(p_out[u], p_out[v]);
                    edges_swept(edges, a, b, sense)
                };
                let angular = if grid.convention() == Convention::Seed {
                    fan(fan_p, 0, 1) + fan(fan_a, 0, 2)
                } else {
                    let th = ThetaBins::new(grid.polar_edges());
                    let strictly = |lo: f64, hi: f64| {
                        th.edges
                            .iter()
                            .filter(|&&e| e > lo.min(hi) && e < lo.max(hi))
                            .count()
                    };
                    let cones = if axis == 2 {
                        strictly(theta_of(p_in), theta_of(p_out))
                    } else {
                        // Extreme theta at the closest point to the z axis (x or y = 0).
                        let mut c = o;
                        c[axis] = 0.0;
                        2 * strictly(theta_of(c), theta_of(p_in))
                    };
                    cones + fan(fan_a, 0, 1)
                };
                // Seed, along x: the polar edge pi/2 or 3pi/2 (x = 0, y >< 0) and the
                // azimuthal one (x = 0, z >< 0) are crossed at the same point, x = 0: one
                // transition. No other crossings coincide at these offsets.
                let coincident = usize::from(grid.convention() == Convention::Seed && axis == 0);
                let visits = grid.walk_vec(&ray).unwrap();
                let ctx = format!("{:?} {ray:?}", grid.convention());
                assert_eq!(visits.len(), 1 + shells + angular - coincident, "{ctx}");
                assert!(visits.len() > 100, "{ctx}");
                check_invariants(grid, &ray, &visits, &ctx);
                assert_chord(grid, &ray, &visits, &ctx);
                assert_contiguous(&visits, &ctx);
            }
        }
        // Along the x axis through the centre: 1024 shells in, 1024 out; polar and
        // azimuthal pi (bin 512) before, 0 after (seed); theta pi/2 (bin 512) throughout
        // with phi pi then 0 (physics).
        let ray = Ray::new(DVec3::new(-2.0, 0.0, 0.0), DVec3::X);
        let v = grid.walk_vec(&ray).unwrap();
        assert_eq!(v.len(), 2048);
        for (k, x) in v.iter().enumerate() {
            let r = if k < 1024 { 1023 - k } else { k - 1024 } as u32;
            let want = if grid.convention() == Convention::Seed {
                if k < 1024 {
                    vi(r, 512, 512)
                } else {
                    vi(r, 0, 0)
                }
            } else if k < 1024 {
                vi(r, 512, 512)
            } else {
                vi(r, 512, 0)
            };
            assert_eq!(x.index, want, "visit {k}");
        }
        for (k, x) in v.iter().enumerate().take(1024) {
            // Shell edges j / 1024 are exact: crossings at 2 - r and 2 + r.
            assert_close(x.t_enter, 2.0 - radial[1024 - k], 4.0 * EPS, "entry");
        }
        assert_chord(grid, &ray, &v, "x axis");
        assert_contiguous(&v, "x axis");
    }
}
