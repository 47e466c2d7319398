//! Times whole images with every kernel (one thread unless THREADS is set; best of REPEATS)
//! and prints each one's time, its ratio to the scalar walker's and its largest difference
//! from the scalar walker's image (relative to the largest pixel), for `sum` and
//! emission-absorption:
//!
//!     cargo run --release -p spherical-traversal-tools --example images -- [REPEATS [SCENE]]
//!
//! `KERNEL=name` times that kernel alone (and the scalar walker, for the ratios).
//!
//! SCENE is `disc` (the benchmark's `disc-512x128`: 512 x 512 lines along (0.35, 1, -0.5)
//! across 128 log-spaced shells x 128 x 128, centred: the runs kernels serve two mirror
//! pixels per line), `shifted` (the same view, the image plane's centre moved off the
//! grid's: one line per pixel), `pinhole` (a pinhole camera outside the grid, three radii
//! from its centre along the same view, seeing all of it: one line per pixel, each with
//! its own direction), `inside` (a pinhole camera inside the grid: incoherent lines, which
//! the runs kernels leave to the packets) or `seed` (the benchmark's
//! `512x128` projection rows: the seed rays through the seed grid of 128 sections).

use glam::DVec3;
use spherical_traversal::{Camera, EmissionAbsorption, Integrator, Kernel, SphericalGrid, Sum};
use spherical_traversal_tools::{
    DISC_RADIUS, RADIUS, disc_camera, disc_grid, grid, image_difference, random_field,
};
use std::time::Instant;

/// The best time of `repeats` renders, in ms, and the last image's pixels.
fn best<I: Integrator>(
    grid: &SphericalGrid,
    camera: Camera,
    kernel: Kernel,
    threads: usize,
    integrator: &I,
    repeats: usize,
) -> (f64, Vec<f64>) {
    let mut best = f64::INFINITY;
    let mut pixels = Vec::new();
    for _ in 0..repeats {
        let start = Instant::now();
        let image = grid
            .projection(camera)
            .kernel(kernel)
            .threads(threads)
            .render(integrator)
            .expect("the scene's camera and fields are valid");
        best = best.min(start.elapsed().as_secs_f64() * 1e3);
        pixels = image.into_pixels();
    }
    (best, pixels)
}

fn main() {
    let mut args = std::env::args().skip(1);
    let repeats: usize = args.next().map_or(5, |a| a.parse().expect("REPEATS"));
    let scene = args.next().unwrap_or_else(|| "disc".to_string());
    let threads: usize = std::env::var("THREADS").map_or(1, |t| t.parse().expect("THREADS"));
    let (grid, radius) = if scene == "seed" {
        (grid(128), RADIUS)
    } else {
        (disc_grid(), DISC_RADIUS)
    };
    let camera = match scene.as_str() {
        "disc" => disc_camera(512),
        "shifted" => disc_camera(512).look_at(DVec3::new(0.01, -0.02, 0.015)),
        "pinhole" => {
            let view = DVec3::new(0.35, 1.0, -0.5).normalize();
            Camera::perspective(-3.0 * DISC_RADIUS * view, DVec3::ZERO)
                .fov_y(0.75)
                .size(512, 512)
        }
        "inside" => Camera::perspective(DVec3::new(0.1, -0.6, 0.2), DVec3::new(0.0, 1.0, -0.3))
            .fov_y(1.2)
            .size(512, 512),
        "seed" => spherical_traversal_tools::camera(512),
        other => panic!("unknown scene {other}: disc, shifted, pinhole, inside or seed"),
    };
    let density = random_field(&grid, 1, 0.0);
    let kappa: Vec<f32> = random_field(&grid, 2, 0.0)
        .iter()
        .map(|k| k / radius as f32)
        .collect();
    let ea = EmissionAbsorption::new(&density[..], &kappa[..]);
    println!("scene {scene}, {threads} thread(s), best of {repeats}");
    println!("kernel      sum ms  vs scalar  difference   e-a ms  e-a/sum  difference");
    let (scalar_sum, want_sum) = best(
        &grid,
        camera,
        Kernel::Scalar,
        threads,
        &Sum(&density[..]),
        repeats,
    );
    let (scalar_ea, want_ea) = best(&grid, camera, Kernel::Scalar, threads, &ea, repeats);
    let only: Option<Kernel> = std::env::var("KERNEL")
        .ok()
        .map(|k| k.parse().expect("KERNEL"));
    for &kernel in Kernel::CONCRETE
        .iter()
        .filter(|&&k| only.is_none_or(|o| o == k || k == Kernel::Scalar))
    {
        let (sum, sum_pixels) = if kernel == Kernel::Scalar {
            (scalar_sum, want_sum.clone())
        } else {
            best(&grid, camera, kernel, threads, &Sum(&density[..]), repeats)
        };
        let (e_a, ea_pixels) = if kernel == Kernel::Scalar {
            (scalar_ea, want_ea.clone())
        } else {
            best(&grid, camera, kernel, threads, &ea, repeats)
        };
        println!(
            "{:<10} {sum:7.1} {:10.2} {:11.1e} {e_a:8.1} {:8.2} {:11.1e}",
            kernel.name(),
            scalar_sum / sum,
            image_difference(&sum_pixels, &want_sum),
            e_a / sum,
            image_difference(&ea_pixels, &want_ea),
        );
    }
}
