//! The seed document's benchmark workload (`tools/benches/packets.rs` measures it): the grid, its rays,
//! the camera whose pixels' lines are those rays, and random fields.

use glam::DVec3;
use spherical_traversal::{Camera, Convention, Edges, Ray, SphericalGrid};
use std::f64::consts::TAU;

/// The sphere's radius.
pub const RADIUS: f64 = 100_000.0;

/// The seed grid of `sections` bins on every axis.
pub fn grid(sections: usize) -> SphericalGrid {
    SphericalGrid::builder(Convention::Seed)
        .radial(Edges::uniform(0.0, RADIUS, sections))
        .polar(Edges::uniform(0.0, TAU, sections))
        .azimuthal(Edges::uniform(0.0, TAU, sections))
        .build()
        .expect("benchmark grid is valid")
}

/// The `per_side x per_side` rays along +z.
pub fn rays(per_side: usize) -> Vec<Ray> {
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

/// The camera whose pixels' lines are the seed rays of [`rays`] (in another order).
pub fn camera(per_side: usize) -> Camera {
    // Pixel centres lie at (k + 1/2 - X/2) s across a 2000-wide image plane; the seed
    // rays at -1000 + i s: shifted by half a pixel (right is -x, up is +y).
    let s = 2000.0 / per_side as f64;
    Camera::orthographic(DVec3::Z)
        .look_at(DVec3::new(-s / 2.0, -s / 2.0, 0.0))
        .extent(2000.0, 2000.0)
        .size(per_side, per_side)
}

/// A reproducible random field in `[lo, lo + 1]` (rounded to f32), one value per voxel.
pub fn random_field(grid: &SphericalGrid, seed: u64, lo: f32) -> Vec<f32> {
    let n: usize = grid.shape().iter().product();
    let mut rng = test_support::Rng(seed);
    (0..n).map(|_| lo + rng.unit() as f32).collect()
}

/// The disc workload's sphere radius (its grid's outer edge).
pub const DISC_RADIUS: f64 = 1.0;

/// The disc workload's grid: physics convention, 128 log-spaced shells from `DISC_RADIUS /
/// 100` to `DISC_RADIUS` (a hollow core), 128 polar and 128 azimuthal sections.
pub fn disc_grid() -> SphericalGrid {
    SphericalGrid::builder(Convention::Physics)
        .radial(Edges::log_spaced(DISC_RADIUS / 100.0, DISC_RADIUS, 128))
        .polar(Edges::uniform(0.0, std::f64::consts::PI, 128))
        .azimuthal(Edges::uniform(0.0, TAU, 128))
        .build()
        .expect("disc grid is valid")
}

/// The disc workload's camera: `per_side x per_side` orthographic lines along the oblique
/// view `(0.35, 1, -0.5)`, the image spanning the whole sphere.
pub fn disc_camera(per_side: usize) -> Camera {
    Camera::orthographic(DVec3::new(0.35, 1.0, -0.5))
        .extent(2.0 * DISC_RADIUS, 2.0 * DISC_RADIUS)
        .size(per_side, per_side)
}

/// The largest `|a - b|` of two images, relative to the largest `|b|` (absolute where `b`
/// is all zero).
pub fn image_difference(a: &[f64], b: &[f64]) -> f64 {
    let peak = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let worst = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    if peak > 0.0 { worst / peak } else { worst }
}
