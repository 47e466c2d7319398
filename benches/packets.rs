//! The seed document's benchmark: orthographic rays through the whole sphere.
//!
//! Seed convention, centre (0,0,0), radius 100000, bounds (0,0,0)..(100000, 2pi, 2pi),
//! `Y` sections on every axis; `X * X` rays with direction (0,0,1) from
//! (-1000 + i*s, -1000 + j*s, -100001), `s = 2000 / X`, walked to the sphere's exit with
//! every voxel index and time written to memory. Ids: `packets/{kernel}/{threads}/{X}x{Y}`
//! (`1t` = one thread, `all` = every core), throughput in visited voxels.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use glam::DVec3;
use spherical_traversal::{Convention, Edges, Kernel, Ray, SphericalGrid};
use std::f64::consts::TAU;
use std::hint::black_box;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

const RADIUS: f64 = 100_000.0;

fn grid(sections: usize) -> SphericalGrid {
    SphericalGrid::builder(Convention::Seed)
        .radial(Edges::uniform(0.0, RADIUS, sections))
        .polar(Edges::uniform(0.0, TAU, sections))
        .azimuthal(Edges::uniform(0.0, TAU, sections))
        .build()
        .expect("benchmark grid is valid")
}

fn rays(per_side: usize) -> Vec<Ray> {
    let s = 2000.0 / per_side as f64;
    let mut out = Vec::with_capacity(per_side * per_side);
    for i in 0..per_side {
        for j in 0..per_side {
            let origin = DVec3::new(-1000.0 + i as f64 * s, -1000.0 + j as f64 * s, -100_001.0);
            out.push(Ray::new(origin, DVec3::Z));
        }
    }
    out
}

/// A visit counter on a cache line of its own.
#[repr(align(128))]
#[derive(Default)]
struct Counter(AtomicUsize);

/// Most worker threads with a counter of their own (more share them).
const COUNTERS: usize = 64;

/// Walks every ray with `kernel` on `threads` threads (0 = all), each ray's visits
/// written to a per-thread buffer and kept from being optimised away; returns the voxel
/// count. Each thread counts into its own counter: one counter shared by all threads,
/// updated for every ray, made the two cores contend for its cache line and cost the
/// all-threads cells up to 13%.
fn walk_all(grid: &SphericalGrid, rays: &[Ray], kernel: Kernel, threads: usize) -> usize {
    let counters: Vec<Counter> = (0..COUNTERS).map(|_| Counter::default()).collect();
    grid.batch()
        .kernel(kernel)
        .threads(threads)
        .for_each_ray(rays, |_, visits| {
            let visits = visits.expect("benchmark rays are valid");
            let own = rayon::current_thread_index().unwrap_or(0) % COUNTERS;
            counters[own]
                .0
                .fetch_add(black_box(visits).len(), Ordering::Relaxed);
        });
    counters.iter().map(|c| c.0.load(Ordering::Relaxed)).sum()
}

fn packets(c: &mut Criterion) {
    let mut group = c.benchmark_group("packets");
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(5));
    for sections in [64, 128] {
        let grid = grid(sections);
        for per_side in [128, 256, 512] {
            let rays = rays(per_side);
            let voxels = walk_all(&grid, &rays, Kernel::Scalar, 1);
            println!("packets/*/*/{per_side}x{sections}: {voxels} voxels visited");
            group.throughput(Throughput::Elements(voxels as u64));
            for kernel in [
                Kernel::Scalar,
                Kernel::F64x4,
                Kernel::F32x8,
                Kernel::F64x8,
                Kernel::F32x16,
            ] {
                for (label, threads) in [("1t", 1), ("all", 0)] {
                    assert_eq!(walk_all(&grid, &rays, kernel, threads), voxels);
                    group.bench_function(
                        BenchmarkId::new(
                            format!("{}/{label}", kernel.name()),
                            format!("{per_side}x{sections}"),
                        ),
                        |b| b.iter(|| walk_all(&grid, &rays, kernel, threads)),
                    );
                }
            }
        }
    }
    group.finish();
}

criterion_group!(benches, packets);
criterion_main!(benches);
