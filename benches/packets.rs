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
//!
//! Scene specialisation (`GridBuilder::specialise`), each scene walked as above with the
//! specialisation on and off, one thread: `scenes/{scene}/{on|off}/{kernel}`, where
//! `shells-only` is the seed sphere with 128 shells and one angular bin (spherically
//! symmetric) and `axisymmetric` the same sphere in the physics convention, 128 shells by
//! 128 theta bins by one phi bin; 256 x 256 parallel rays across the sphere, oblique to the
//! axes.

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

/// Every concrete kernel, in the tables' order.
const KERNELS: [Kernel; 5] = [
    Kernel::Scalar,
    Kernel::F64x4,
    Kernel::F32x8,
    Kernel::F64x8,
    Kernel::F32x16,
];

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
            for kernel in KERNELS {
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
        let ea = EmissionAbsorption {
            emission: &density[..],
            absorption: &kappa[..],
        };
        let mut bench = |name: &str, integrator: &dyn Fn(Kernel, usize) -> f64| {
            for kernel in KERNELS {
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

/// The grids of the `scenes` group, with the specialisation on or off.
fn scene_grid(scene: &str, on: bool) -> SphericalGrid {
    let b = SphericalGrid::builder;
    let radial = Edges::uniform(0.0, RADIUS, 128);
    let builder = match scene {
        "shells-only" => b(Convention::Seed).radial(radial),
        _ => b(Convention::Physics).radial(radial).polar(Edges::uniform(
            0.0,
            std::f64::consts::PI,
            128,
        )),
    };
    builder.specialise(on).build().expect("scene grid is valid")
}

/// `per_side^2` parallel rays across the whole sphere, along a direction oblique to the
/// axes.
fn rays_across(per_side: usize) -> Vec<Ray> {
    let d = DVec3::new(1.0, 0.3, 0.2).normalize();
    let u = d.any_orthonormal_vector();
    let v = d.cross(u);
    let s = 2.0 * RADIUS / per_side as f64;
    let mut out = Vec::with_capacity(per_side * per_side);
    for i in 0..per_side {
        for j in 0..per_side {
            let (a, b) = ((i as f64 + 0.5) * s - RADIUS, (j as f64 + 0.5) * s - RADIUS);
            out.push(Ray::new(u * a + v * b - d * (2.0 * RADIUS), d));
        }
    }
    out
}

fn scenes(c: &mut Criterion) {
    let mut group = c.benchmark_group("scenes");
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(3));
    let rays = rays_across(256);
    for scene in ["shells-only", "axisymmetric"] {
        let (on, off) = (scene_grid(scene, true), scene_grid(scene, false));
        let voxels = walk_all(&off, &rays, Kernel::Scalar, 1);
        group.throughput(Throughput::Elements(voxels as u64));
        for kernel in KERNELS {
            let general = walk_all(&off, &rays, kernel, 1);
            for (label, grid) in [("on", &on), ("off", &off)] {
                assert_eq!(walk_all(grid, &rays, kernel, 1), general);
                group.bench_function(
                    BenchmarkId::new(format!("{scene}/{label}"), kernel.name()),
                    |b| b.iter(|| walk_all(grid, &rays, kernel, 1)),
                );
            }
        }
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

criterion_group!(benches, packets, project, scenes);
criterion_main!(benches);
