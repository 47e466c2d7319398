//! Far origins and extreme direction magnitudes.

use super::*;

#[test]
fn far_origins_match_the_near_ray() {
    for grid in [grid444(Convention::Seed), grid444(Convention::Physics)] {
        for near in near_rays() {
            let vn = grid.walk_vec(&near).unwrap();
            assert!(vn.len() >= 4, "{near:?}");
            check_invariants(&grid, &near, &vn, "near");
            assert_chord(&grid, &near, &vn, "near");
            let speed = near.direction.length();
            for m in [14, 20, 27, 34, 42] {
                let k = 2f64.powi(m); // 1.6e4 .. 4.4e12 in units of |d|, r_max = 4
                // Origin moved back along the line by k: times shift by +k.
                let far = Ray::new(exact_shift(near.origin, near.direction, k), near.direction);
                // Origin moved forward by k, walked from -k - 16: times shift by -k.
                let ahead = Ray::with_range(
                    exact_shift(near.origin, near.direction, -k),
                    near.direction,
                    -k - 16.0,
                    f64::INFINITY,
                );
                for (ray, shift) in [(far, k), (ahead, -k)] {
                    let ctx = format!("m {m}, {ray:?}");
                    let tol_far = grid.time_tolerance(&ray).unwrap();
                    // Precondition: the near ray's crossings are much farther apart than
                    // the far ray's (larger) event tolerance, so no merge differs.
                    assert!(vn.iter().all(|v| v.dt() > 2.0 * tol_far), "{ctx}");
                    let vf = grid.walk_vec(&ray).unwrap();
                    assert_eq!(indices(&vf), indices(&vn), "{ctx}");
                    // The far ray's times are f64 near k: rounded to ulps of k (twice:
                    // closest-approach time and final sum), plus the near ray's own error.
                    for (f, n) in vf.iter().zip(&vn) {
                        for (tf, tn) in [(f.t_enter, n.t_enter), (f.t_exit, n.t_exit)] {
                            let tol = 8.0 * EPS * tf.abs() + time_bound(tn, 4.0, speed);
                            assert_close(tf, tn + shift, tol, &ctx);
                        }
                    }
                    check_invariants(&grid, &ray, &vf, &ctx);
                    assert_chord(&grid, &ray, &vf, &ctx);
                    assert_contiguous(&vf, &ctx);
                }
            }
        }
    }
}

#[test]
fn direction_magnitudes_from_1e_minus_30_to_1e30() {
    for grid in [grid444(Convention::Seed), grid444(Convention::Physics)] {
        for near in near_rays() {
            let v1 = grid.walk_vec(&near).unwrap();
            let speed = near.direction.length();
            // Powers of two: the walk is exactly the same, times scaled exactly.
            for e in [-100, -64, -30, -1, 1, 30, 64, 100] {
                let s = 2f64.powi(e); // 7.9e-31 .. 1.3e30
                let ray = Ray::new(near.origin, near.direction * s);
                let ctx = format!("scale 2^{e}: {ray:?}");
                let vs = grid.walk_vec(&ray).unwrap();
                assert_eq!(indices(&vs), indices(&v1), "{ctx}");
                for (a, b) in vs.iter().zip(&v1) {
                    assert_eq!(a.t_enter, b.t_enter / s, "{ctx}");
                    assert_eq!(a.t_exit, b.t_exit / s, "{ctx}");
                }
                check_invariants(&grid, &ray, &vs, &ctx);
                assert_chord(&grid, &ray, &vs, &ctx);
            }
            // Other factors: the rounded direction d*s is a slightly different line (by
            // half an ulp per component), moving each crossing by about eps |t| / sin of
            // the incidence (at least 1/32 for these rays), plus both walks' own errors.
            for s in [1e-30, 3.3e-17, 1e-5, 7.0, 1.7e11, 1e30] {
                let ray = Ray::new(near.origin, near.direction * s);
                let ctx = format!("scale {s:e}: {ray:?}");
                let vs = grid.walk_vec(&ray).unwrap();
                assert_eq!(indices(&vs), indices(&v1), "{ctx}");
                for (a, b) in vs.iter().zip(&v1) {
                    let tol = 64.0 * EPS * (b.t_exit.abs() + 4.0 / speed);
                    assert_close(a.t_enter * s, b.t_enter, tol, &ctx);
                    assert_close(a.t_exit * s, b.t_exit, tol, &ctx);
                }
                check_invariants(&grid, &ray, &vs, &ctx);
                assert_chord(&grid, &ray, &vs, &ctx);
            }
        }
    }
}
