//! Incoherent rays: every kernel on rays with random origins and directions, so that the
//! lanes of a packet cross different numbers of voxels and finish at different times
//! (the opposite of the seed benchmark, whose parallel rays finish together).
//!
//! ```text
//! cargo run --release -p spherical-traversal-tools --example incoherent -- [RAYS [SECTIONS [REPEATS]]]
//! ```
//! Defaults: 200 000 rays, 64 sections per axis, best of 3 runs. The grid is the seed
//! benchmark's (seed convention, radius 1e5). Rays start on a sphere of twice the radius
//! and aim at uniformly random points of the ball, so they hit with chords from grazing
//! to diametral; a quarter of them stop at a random time inside. Prints, per kernel, the
//! voxels visited, the best time on one thread, and ns per voxel.

use glam::DVec3;
use spherical_traversal::{Convention, Edges, Kernel, Ray, SphericalGrid};
use std::f64::consts::TAU;
use std::hint::black_box;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;
use test_support::Rng;

const RADIUS: f64 = 100_000.0;

fn rays(n: usize) -> Vec<Ray> {
    let mut rng = Rng(0x1234_5678);
    (0..n)
        .map(|i| {
            let origin = rng.in_ball(1.0).normalize_or(DVec3::X) * 2.0 * RADIUS;
            let target = rng.in_ball(RADIUS);
            let direction = (target - origin) / RADIUS;
            let t_end = if i % 4 == 0 {
                // Stop somewhere between entering and leaving.
                1.0 + 3.0 * rng.unit()
            } else {
                f64::INFINITY
            };
            Ray::with_range(origin, direction, 0.0, t_end)
        })
        .collect()
}

fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("arguments are integers"))
        .collect();
    let n = args.first().copied().unwrap_or(200_000);
    let sections = args.get(1).copied().unwrap_or(64);
    let repeats = args.get(2).copied().unwrap_or(3).max(1);
    let grid = SphericalGrid::builder(Convention::Seed)
        .radial(Edges::uniform(0.0, RADIUS, sections))
        .polar(Edges::uniform(0.0, TAU, sections))
        .azimuthal(Edges::uniform(0.0, TAU, sections))
        .build()
        .expect("valid grid");
    let rays = rays(n);
    for &kernel in Kernel::CONCRETE.iter().filter(|k| !k.is_runs()) {
        let mut best = f64::INFINITY;
        let mut voxels = 0;
        for _ in 0..repeats {
            let total = AtomicUsize::new(0);
            let start = Instant::now();
            grid.batch()
                .kernel(kernel)
                .threads(1)
                .for_each_ray(&rays[..], |_, v| {
                    let v = v.expect("valid ray");
                    total.fetch_add(black_box(v).len(), Ordering::Relaxed);
                });
            best = best.min(start.elapsed().as_secs_f64());
            voxels = total.into_inner();
        }
        println!(
            "{} {n} rays x {sections}: {voxels} voxels, {:.1} ms, {:.2} ns/voxel",
            kernel.name(),
            best * 1e3,
            best * 1e9 / voxels as f64
        );
    }
}
