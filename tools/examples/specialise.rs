//! What each scene specialisation gains: every kernel on a scene where it applies, with the
//! specialisation on and off, in interleaved pairs of runs (so that both see the same
//! machine), one thread.
//!
//! ```text
//! cargo run --release -p spherical-traversal-tools --example specialise -- [PAIRS]
//! ```
//! Default 11 pairs; prints a Markdown table of the median times and their ratio.
//! Scenes (the seed benchmark's sphere, radius 1e5, 128 shells):
//! * `shells only`: seed convention, one polar and one azimuthal bin (spherically
//!   symmetric), 256 x 256 parallel rays across the sphere, oblique to the axes, visits
//!   counted (`GridBuilder::specialise` on and off);
//! * `axisymmetric`: physics convention, 128 theta bins, one phi bin, the same rays;
//! * `opaque, stop below 1e-3`: the emission-absorption image (256 x 256) of the seed grid
//!   with 128 bins per axis, seen along +z near the axis, absorption about ten e-folds
//!   along a diameter, lines stopped below a transmittance of 1e-3 (on) or run to their
//!   end (off).

use glam::DVec3;
use spherical_traversal::{
    Camera, Convention, Edges, EmissionAbsorption, Kernel, Ray, SphericalGrid,
};
use std::f64::consts::{PI, TAU};
use std::hint::black_box;
use std::time::Instant;
use test_support::{Rng, count_visits};

const RADIUS: f64 = 100_000.0;

/// The walk scenes' grids, with the specialisation on or off.
fn grid(scene: &str, on: bool) -> SphericalGrid {
    let b = SphericalGrid::builder;
    let radial = Edges::uniform(0.0, RADIUS, 128);
    let builder = match scene {
        "shells only" => b(Convention::Seed).radial(radial),
        _ => b(Convention::Physics)
            .radial(radial)
            .polar(Edges::uniform(0.0, PI, 128)),
    };
    builder.specialise(on).build().expect("scene grid is valid")
}

/// `per_side^2` parallel rays across the whole sphere, oblique to the axes.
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

/// The median of `pairs` interleaved timings of `on` and `off` (milliseconds).
fn paired(pairs: usize, mut on: impl FnMut(), mut off: impl FnMut()) -> (f64, f64) {
    let time = |f: &mut dyn FnMut()| {
        let start = Instant::now();
        f();
        start.elapsed().as_secs_f64() * 1e3
    };
    let (mut a, mut b) = (Vec::new(), Vec::new());
    on();
    off();
    for _ in 0..pairs {
        a.push(time(&mut on));
        b.push(time(&mut off));
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    (median(&mut a), median(&mut b))
}

fn main() {
    let pairs: usize = std::env::args()
        .nth(1)
        .map(|a| a.parse().expect("PAIRS is a positive integer"))
        .unwrap_or(11)
        .max(1);
    println!("| scene | kernel | on, ms | off, ms | off / on |");
    println!("|---|---|--:|--:|--:|");
    let row = |scene: &str, kernel: Kernel, (on, off): (f64, f64)| {
        println!(
            "| {scene} | {kernel} | {on:.1} | {off:.1} | {:.2} |",
            off / on
        );
    };
    let rays = rays_across(256);
    for scene in ["shells only", "axisymmetric"] {
        let (on, off) = (grid(scene, true), grid(scene, false));
        for &kernel in Kernel::CONCRETE {
            assert_eq!(
                count_visits(&on, &rays, kernel),
                count_visits(&off, &rays, kernel)
            );
            let times = paired(
                pairs,
                || {
                    count_visits(&on, &rays, kernel);
                },
                || {
                    count_visits(&off, &rays, kernel);
                },
            );
            row(scene, kernel, times);
        }
    }
    let seed = SphericalGrid::builder(Convention::Seed)
        .radial(Edges::uniform(0.0, RADIUS, 128))
        .polar(Edges::uniform(0.0, TAU, 128))
        .azimuthal(Edges::uniform(0.0, TAU, 128))
        .build()
        .expect("seed grid is valid");
    let voxels: usize = seed.shape().iter().product();
    let mut rng = Rng(1);
    let emission: Vec<f32> = (0..voxels).map(|_| rng.unit() as f32).collect();
    let absorption: Vec<f32> = (0..voxels)
        .map(|_| rng.unit() as f32 * 10.0 / RADIUS as f32)
        .collect();
    let camera = Camera::orthographic(DVec3::Z)
        .extent(2000.0, 2000.0)
        .size(256, 256);
    let ea = EmissionAbsorption::new(&emission[..], &absorption[..]);
    for &kernel in Kernel::CONCRETE {
        let render = |cutoff: f64| {
            let image = seed.projection(camera).kernel(kernel).threads(1);
            let image = image.render(&ea.stop_below(cutoff)).expect("valid scene");
            black_box(image.pixels().iter().sum::<f64>())
        };
        let times = paired(
            pairs,
            || {
                render(1e-3);
            },
            || {
                render(0.0);
            },
        );
        row("opaque, stop below 1e-3", kernel, times);
    }
}
