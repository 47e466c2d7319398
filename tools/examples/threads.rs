//! How the batch call scales with threads: the seed benchmark's 512^2 rays x 64^3 voxels
//! walked with one kernel through `Batch::for_each_ray` on one thread, on all threads
//! (rayon), and as two plain threads each walking half of the rays with one-thread
//! batches (the ideal split for these evenly loaded rays). Prints the best of five runs
//! of each.
//!
//! ```text
//! cargo run --release -p spherical-traversal-tools --example threads -- [KERNEL]
//! ```

use glam::DVec3;
use spherical_traversal::{Convention, Edges, Kernel, Ray, SphericalGrid};
use std::f64::consts::TAU;
use std::hint::black_box;
use std::time::Instant;

fn main() {
    let kernel = std::env::args()
        .nth(1)
        .map_or(Ok(Kernel::Auto), |k| k.parse())
        .expect("a kernel name");
    let grid = SphericalGrid::builder(Convention::Seed)
        .radial(Edges::uniform(0.0, 100_000.0, 64))
        .polar(Edges::uniform(0.0, TAU, 64))
        .azimuthal(Edges::uniform(0.0, TAU, 64))
        .build()
        .expect("valid grid");
    let x = 512;
    let s = 2000.0 / x as f64;
    let rays: Vec<Ray> = (0..x * x)
        .map(|n| {
            let (i, j) = (n / x, n % x);
            let o = DVec3::new(-1000.0 + i as f64 * s, -1000.0 + j as f64 * s, -100_001.0);
            Ray::new(o, DVec3::Z)
        })
        .collect();
    let walk = |rays: &[Ray], threads: usize| {
        grid.batch()
            .kernel(kernel)
            .threads(threads)
            .for_each_ray(rays, |_, v| {
                black_box(v.expect("valid ray").len());
            });
    };
    let best = |run: &dyn Fn()| {
        (0..5)
            .map(|_| {
                let start = Instant::now();
                run();
                start.elapsed().as_secs_f64() * 1e3
            })
            .fold(f64::INFINITY, f64::min)
    };
    let one = best(&|| walk(&rays, 1));
    let all = best(&|| walk(&rays, 0));
    let halves = best(&|| {
        let (a, b) = rays.split_at(rays.len() / 2);
        std::thread::scope(|scope| {
            scope.spawn(|| walk(a, 1));
            walk(b, 1);
        });
    });
    println!(
        "{}: one thread {one:.1} ms, all threads {all:.1} ms, two halves {halves:.1} ms",
        kernel.name()
    );
}
