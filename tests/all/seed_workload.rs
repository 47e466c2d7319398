//! The seed benchmark's workload (see `tools/benches/packets.rs`): every ray's visit count equals
//! the analytic count, the 128x64 total equals the seed implementation's 2,584,832, and a
//! sample of the walks (every 61st ray) equals the double-double reference walk in voxels
//! and times.

use glam::DVec3;
use spherical_traversal::{Edges, Ray};
use std::f64::consts::TAU;
use test_support::{EPS, assert_same_walk, reference_walk, seed_grid};

const R: f64 = 100_000.0;

/// Visits of the ray `(x, y, -100001) + t (0, 0, 1)` through `y_sections` uniform sections
/// per axis: one per radial interval (in to the innermost shell reached and out again),
/// plus one per azimuthal (x-z angle) boundary crossed inside the sphere. The polar (x-y)
/// angle of a line parallel to z never changes. A ray in the plane x = 0 meets the
/// azimuthal fan's axis (the y axis) and jumps from 3pi/2 to pi/2 there: one transition.
fn analytic_visits(x: f64, y: f64, sections: usize) -> usize {
    let h = x.hypot(y);
    let width = R / sections as f64;
    let innermost = (h / width).floor() as usize;
    let radial_transitions = 2 * (sections - 1 - innermost);
    let azimuthal_transitions = if x == 0.0 {
        1
    } else {
        let z_out = ((R - h) * (R + h)).sqrt();
        (0..sections)
            .filter(|&k| {
                let a = TAU * k as f64 / sections as f64;
                let c = a.cos();
                // The edge's half-plane is on the ray's side of the axis and crossed inside.
                c.abs() > 1e-12 && c.signum() == x.signum() && {
                    let z = x * a.tan();
                    z > -z_out && z < z_out
                }
            })
            .count()
    };
    1 + radial_transitions + azimuthal_transitions
}

fn check(per_side: usize, sections: usize) -> usize {
    let grid = seed_grid(Edges::uniform(0.0, R, sections), sections, sections);
    let s = 2000.0 / per_side as f64;
    let mut total = 0;
    let mut buf = Vec::new();
    for i in 0..per_side {
        for j in 0..per_side {
            let (x, y) = (-1000.0 + i as f64 * s, -1000.0 + j as f64 * s);
            buf.clear();
            grid.walk_into(&Ray::new(DVec3::new(x, y, -100_001.0), DVec3::Z), &mut buf)
                .unwrap();
            assert_eq!(
                buf.len(),
                analytic_visits(x, y, sections),
                "ray at x = {x}, y = {y}"
            );
            if (i * per_side + j).is_multiple_of(61) {
                let ray = Ray::new(DVec3::new(x, y, -100_001.0), DVec3::Z);
                let want = reference_walk(&grid, &ray);
                // 8 ulps of the times (about 2e5) and of the grid's crossing time.
                let tol = 8.0 * EPS * (2.0 * R + R);
                assert_same_walk(&buf, &want, tol, &format!("ray at x = {x}, y = {y}"));
            }
            total += buf.len();
        }
    }
    total
}

#[test]
fn seed_workload_128x64_matches_the_seed_total() {
    assert_eq!(check(128, 64), 2_584_832);
}

#[test]
fn seed_workload_256x128_matches_the_analytic_counts() {
    check(256, 128);
}

/// The seed implementation reports 41,403,384 here; the analytic count, ray by ray, is 8
/// higher (see the README's benchmark section).
#[test]
fn seed_workload_512x64_matches_the_analytic_counts() {
    assert_eq!(check(512, 64), 41_403_392);
}
