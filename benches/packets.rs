//! The seed document's benchmark: orthographic rays through the whole sphere.
//!
//! Seed convention, centre (0,0,0), radius 100000, bounds (0,0,0)..(100000, 2pi, 2pi),
//! `Y` sections on every axis; `X * X` rays with direction (0,0,1) from
//! (-1000 + i*s, -1000 + j*s, -100001), `s = 2000 / X`, walked to the sphere's exit with
//! every voxel index and time written to memory. Ids: `packets/{kernel}/{threads}/{X}x{Y}`
//! (`1t` = one thread, `all` = every core), throughput in visited voxels.
//!
//! Projections of the same lines (an orthographic camera along +z whose pixels' lines are
//! the seed rays) integrate a random `f32` field inside the walkers' loops, storing no
//! visit: `project/{integrator}/{kernel}/{threads}/{X}x{Y}` for `sum` and
//! `emission-absorption` (the absorption a second random field), X = 512.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use glam::DVec3;
use spherical_traversal::{
    Camera, Convention, Edges, EmissionAbsorption, Integrator, Kernel, Ray, SphericalGrid, Sum,
};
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
            for &kernel in Kernel::CONCRETE {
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

/// The camera whose pixels' lines are the seed rays of [`rays`] (in another order).
fn camera(per_side: usize) -> Camera {
    // Pixel centres lie at (k + 1/2 - X/2) s across a 2000-wide image plane; the seed
    // rays at -1000 + i s: shifted by half a pixel (right is -x, up is +y).
    let s = 2000.0 / per_side as f64;
    Camera::orthographic(DVec3::Z)
        .look_at(DVec3::new(-s / 2.0, -s / 2.0, 0.0))
        .extent(2000.0, 2000.0)
        .size(per_side, per_side)
}

/// A reproducible random field in `[lo, lo + 1]` (rounded to f32), one value per voxel.
fn random_field(grid: &SphericalGrid, seed: u64, lo: f32) -> Vec<f32> {
    let n: usize = grid.shape().iter().product();
    let mut rng = test_support::Rng(seed);
    (0..n).map(|_| lo + rng.unit() as f32).collect()
}

fn project(c: &mut Criterion) {
    let mut group = c.benchmark_group("project");
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(5));
    let per_side = 512;
    for sections in [64, 128] {
        let grid = grid(sections);
        let voxels = walk_all(&grid, &rays(per_side), Kernel::Scalar, 1);
        // The camera's lines are the seed rays: they visit as many voxels.
        assert_eq!(
            image_sum(&grid, per_side, Kernel::Scalar, 0, &Count),
            voxels as f64
        );
        group.throughput(Throughput::Elements(voxels as u64));
        let density = random_field(&grid, 1, 0.0);
        // Absorption per world unit: about one e-fold across the sphere.
        let kappa: Vec<f32> = random_field(&grid, 2, 0.0)
            .iter()
            .map(|k| k / RADIUS as f32)
            .collect();
        let ea = EmissionAbsorption::new(&density[..], &kappa[..]);
        let mut bench = |name: &str, integrator: &dyn Fn(Kernel, usize) -> f64| {
            for &kernel in Kernel::CONCRETE {
                for (label, threads) in [("1t", 1), ("all", 0)] {
                    group.bench_function(
                        BenchmarkId::new(
                            format!("{name}/{}/{label}", kernel.name()),
                            format!("{per_side}x{sections}"),
                        ),
                        |b| b.iter(|| integrator(kernel, threads)),
                    );
                }
            }
        };
        bench("sum", &|k, t| {
            image_sum(&grid, per_side, k, t, &Sum(&density[..]))
        });
        bench("emission-absorption", &|k, t| {
            image_sum(&grid, per_side, k, t, &ea)
        });
    }
    group.finish();
}

/// Counts every line's visits.
struct Count;

impl Integrator for Count {
    type State = u32;
    fn start(&self) -> u32 {
        0
    }
    fn visit(&self, n: &mut u32, _: &spherical_traversal::Segment) {
        *n += 1;
    }
    fn finish(&self, n: &u32) -> f64 {
        *n as f64
    }
}

/// Renders the projection and returns the sum of its pixels (kept from being optimised
/// away).
fn image_sum<I: Integrator>(
    grid: &SphericalGrid,
    per_side: usize,
    kernel: Kernel,
    threads: usize,
    integrator: &I,
) -> f64 {
    let image = grid
        .projection(camera(per_side))
        .kernel(kernel)
        .threads(threads)
        .render(integrator)
        .expect("benchmark camera and field are valid");
    black_box(image.pixels()).iter().sum()
}

// No HTML plots: the tables in docs/ report the figures, and the plotters that draws them
// is built with `ab_glyph` text for `examples/error_vs_time`, which has no font registered
// here.
criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = packets, project
}
criterion_main!(benches);
