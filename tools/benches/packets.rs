//! The seed document's benchmark: orthographic rays through the whole sphere.
//!
//! Seed convention, centre (0,0,0), radius 100000, bounds (0,0,0)..(100000, 2pi, 2pi),
//! `Y` sections on every axis; `X * X` rays with direction (0,0,1) from
//! (-1000 + i*s, -1000 + j*s, -100001), `s = 2000 / X`, walked to the sphere's exit with
//! every voxel index and time written to memory. Ids: `packets/{kernel}/{threads}/{X}x{Y}`
//! (`1t` = one thread, `all` = every core), throughput in visited voxels.
//!
//! `csr/{kernel}/{threads}/512x64` returns the same walk as one CSR batch
//! (`Batch::walk_csr`), every visit in one array; `csr/{kernel}/{threads}/into/512x64`
//! into a reused one (`Batch::walk_csr_into`).
//!
//! Projections of the same lines (an orthographic camera along +z whose pixels' lines are
//! the seed rays) integrate a random `f32` field inside the walkers' loops, storing no
//! visit: `project/{integrator}/{kernel}/{threads}/{X}x{Y}` for `sum` and
//! `emission-absorption` (the absorption a second random field), X = 512. Rows
//! `project/{integrator}/{kernel}/{threads}/disc-512x128` render a whole image instead:
//! 512 x 512 orthographic lines along the oblique view (0.35, 1, -0.5) across a physics grid
//! of 128 log-spaced shells (a hollow core of a hundredth of the radius) x 128 x 128.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use spherical_traversal::Camera;
use spherical_traversal::{EmissionAbsorption, Integrator, Kernel, Ray, SphericalGrid, Sum};
use spherical_traversal_tools::{
    DISC_RADIUS, RADIUS, camera, disc_camera, disc_grid, grid, random_field, rays,
};
use std::hint::black_box;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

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
            for &kernel in Kernel::CONCRETE.iter().filter(|k| !k.is_runs()) {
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

/// `csr/{kernel}/{threads}/512x64`: the same walk as `packets/.../512x64` returned as one
/// CSR batch (`Batch::walk_csr`: every visit in one array, ray after ray);
/// `csr/{kernel}/{threads}/into/512x64` into one `Csr` reused from call to call
/// (`Batch::walk_csr_into`).
fn csr(c: &mut Criterion) {
    let mut group = c.benchmark_group("csr");
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(8));
    let (per_side, sections) = (512, 64);
    let grid = grid(sections);
    let rays = rays(per_side);
    let voxels = walk_all(&grid, &rays, Kernel::Scalar, 1);
    group.throughput(Throughput::Elements(voxels as u64));
    for &kernel in Kernel::CONCRETE.iter().filter(|k| !k.is_runs()) {
        for (label, threads) in [("1t", 1), ("all", 0)] {
            let batch = grid.batch().kernel(kernel).threads(threads);
            assert_eq!(batch.walk_csr(&rays[..]).visits.len(), voxels);
            group.bench_function(
                BenchmarkId::new(
                    format!("{}/{label}", kernel.name()),
                    format!("{per_side}x{sections}"),
                ),
                |b| b.iter(|| black_box(batch.walk_csr(&rays[..])).visits.len()),
            );
            let mut reused = batch.walk_csr(&rays[..]);
            group.bench_function(
                BenchmarkId::new(
                    format!("{}/{label}/into", kernel.name()),
                    format!("{per_side}x{sections}"),
                ),
                |b| {
                    b.iter(|| {
                        batch.walk_csr_into(&rays[..], &mut reused);
                        black_box(&reused).visits.len()
                    })
                },
            );
        }
    }
    group.finish();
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
            image_sum(&grid, &camera(per_side), Kernel::Scalar, 0, &Count),
            voxels as f64
        );
        bench_scene(
            &mut group,
            &grid,
            &camera(per_side),
            RADIUS,
            &format!("{per_side}x{sections}"),
        );
    }
    bench_scene(
        &mut group,
        &disc_grid(),
        &disc_camera(per_side),
        DISC_RADIUS,
        &format!("disc-{per_side}x128"),
    );
    group.finish();
}

/// The `sum` and `emission-absorption` rows of one scene (a random density, and an
/// absorption of about one e-fold across a sphere of `radius`), every kernel, one thread
/// and all; throughput in visits.
fn bench_scene(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    grid: &SphericalGrid,
    camera: &Camera,
    radius: f64,
    scene: &str,
) {
    let visits = image_sum(grid, camera, Kernel::Scalar, 0, &Count);
    println!("project/*/*/*/{scene}: {visits} voxels visited");
    group.throughput(Throughput::Elements(visits as u64));
    let density = random_field(grid, 1, 0.0);
    let kappa: Vec<f32> = random_field(grid, 2, 0.0)
        .iter()
        .map(|k| k / radius as f32)
        .collect();
    let ea = EmissionAbsorption::new(&density[..], &kappa[..]);
    let mut bench = |name: &str, integrator: &dyn Fn(Kernel, usize) -> f64| {
        for &kernel in Kernel::CONCRETE {
            for (label, threads) in [("1t", 1), ("all", 0)] {
                group.bench_function(
                    BenchmarkId::new(format!("{name}/{}/{label}", kernel.name()), scene),
                    |b| b.iter(|| integrator(kernel, threads)),
                );
            }
        }
    };
    bench("sum", &|k, t| {
        image_sum(grid, camera, k, t, &Sum(&density[..]))
    });
    bench("emission-absorption", &|k, t| {
        image_sum(grid, camera, k, t, &ea)
    });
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
    camera: &Camera,
    kernel: Kernel,
    threads: usize,
    integrator: &I,
) -> f64 {
    let image = grid
        .projection(*camera)
        .kernel(kernel)
        .threads(threads)
        .render(integrator)
        .expect("benchmark camera and field are valid");
    black_box(image.pixels()).iter().sum()
}

// No HTML plots: the tables in docs/ report the figures, and the plotters that draws them
// is built with `ab_glyph` text for `tools/examples/error_vs_time`, which has no font registered
// here.
criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = packets, csr, project
}
criterion_main!(benches);
