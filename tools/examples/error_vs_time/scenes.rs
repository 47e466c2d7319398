//! The scenes of the report: a grid, the rays walked through it and, where the rays are a
//! camera's, that camera (for the projections).

use glam::DVec3;
use spherical_traversal::{Camera, Convention, Edges, Ray, SphericalGrid};
use std::f64::consts::{PI, TAU};
use test_support::Rng;

/// One scene of the report.
pub struct Scene {
    /// The name in the table and the plot.
    pub name: &'static str,
    /// What the scene is, for the table's notes.
    pub about: &'static str,
    pub grid: SphericalGrid,
    /// The rays of the walk comparison.
    pub rays: Vec<Ray>,
    /// The camera whose pixels' lines are `rays`, for scenes that are pictures.
    pub camera: Option<Camera>,
}

/// A physics grid of `n` bins per axis, radius `r`, centre `c`, uniform edges.
fn physics(c: DVec3, r: f64, n: usize) -> SphericalGrid {
    SphericalGrid::builder(Convention::Physics)
        .center(c)
        .radial(Edges::uniform(0.0, r, n))
        .polar(Edges::uniform(0.0, PI, n))
        .azimuthal(Edges::uniform(0.0, TAU, n))
        .build()
        .expect("scene grid is valid")
}

/// The rays of `camera`'s pixels over `grid`, row by row.
fn pixel_rays(grid: &SphericalGrid, camera: &Camera) -> Vec<Ray> {
    let (px, py) = camera.pixels();
    (0..py)
        .flat_map(|row| (0..px).map(move |col| (row, col)))
        .map(|(row, col)| camera.ray(grid, row, col).expect("scene camera is valid"))
        .collect()
}

/// A scene whose rays are `camera`'s.
fn picture(name: &'static str, about: &'static str, grid: SphericalGrid, camera: Camera) -> Scene {
    Scene {
        name,
        about,
        rays: pixel_rays(&grid, &camera),
        grid,
        camera: Some(camera),
    }
}

/// An orthographic camera of `px` x `px` pixels over the whole grid, along a direction
/// oblique to every axis.
fn oblique(px: usize) -> Camera {
    Camera::orthographic(DVec3::new(1.0, 0.3, 0.2))
        .up(DVec3::Z)
        .size(px, px)
}

/// Every scene, `scale` setting the number of rays (1 for the report's figures).
pub fn all(scale: f64) -> Vec<Scene> {
    let side = |n: f64| ((n * scale.sqrt()).round() as usize).max(4);
    let count = |n: f64| ((n * scale).round() as usize).max(16);
    let seed_grid = SphericalGrid::builder(Convention::Seed)
        .radial(Edges::uniform(0.0, 1e5, 64))
        .polar(Edges::uniform(0.0, TAU, 64))
        .azimuthal(Edges::uniform(0.0, TAU, 64))
        .build()
        .expect("seed grid is valid");
    // The seed benchmark's rays are the lines of an orthographic camera along +z.
    let seed_px = side(256.0);
    let s = 2000.0 / seed_px as f64;
    let seed_camera = Camera::orthographic(DVec3::Z)
        .look_at(DVec3::new(-s / 2.0, -s / 2.0, 0.0))
        .extent(2000.0, 2000.0)
        .size(seed_px, seed_px);
    let log_shells = SphericalGrid::builder(Convention::Physics)
        .radial(Edges::log_spaced(1e-3, 1.0, 128))
        .polar(Edges::uniform(0.0, PI, 128))
        .azimuthal(Edges::uniform(0.0, TAU, 128))
        .build()
        .expect("scene grid is valid");
    let unit = physics(DVec3::ZERO, 1.0, 64);
    let far_eye = DVec3::new(0.6, -0.7, 0.4).normalize() * 1e6;
    let far_camera = Camera::perspective(far_eye, DVec3::ZERO)
        .fov_y(2.2e-6)
        .size(side(256.0), side(256.0));
    vec![
        picture(
            "seed benchmark",
            "the seed document's: seed convention, radius 1e5, 64 bins per axis, parallel rays along +z near the axis",
            seed_grid,
            seed_camera,
        ),
        picture(
            "log shells",
            "physics, 128 log-spaced shells from 1e-3 to 1, 128 theta and phi bins, parallel oblique rays",
            log_shells,
            oblique(side(256.0)),
        ),
        Scene {
            name: "incoherent",
            about: "physics unit sphere, 64 bins per axis, random origins and directions (a quarter end inside)",
            rays: incoherent(count(65536.0)),
            grid: physics(DVec3::ZERO, 1.0, 64),
            camera: None,
        },
        picture(
            "camera 1e6 radii away",
            "physics unit sphere, 64 bins per axis, a pinhole camera a million radii away",
            unit,
            far_camera,
        ),
        picture(
            "unit sphere at 1e7",
            "physics unit sphere centred at (1e7, -1e7, 3e6), 64 bins per axis, parallel oblique rays",
            physics(DVec3::new(1e7, -1e7, 3e6), 1.0, 64),
            oblique(side(256.0)),
        ),
        picture(
            "radius 1e-9",
            "physics sphere of radius 1e-9, 64 bins per axis, parallel oblique rays",
            physics(DVec3::ZERO, 1e-9, 64),
            oblique(side(256.0)),
        ),
        Scene {
            name: "near-tangent",
            about: "physics unit sphere, 64 bins per axis, rays tangent to a shell to within 1e-12 to 1e-6 of its radius",
            rays: near_tangent(count(65536.0), 64),
            grid: physics(DVec3::ZERO, 1.0, 64),
            camera: None,
        },
        picture(
            "1024 bins",
            "physics unit sphere, 1024 bins per axis, parallel oblique rays",
            physics(DVec3::ZERO, 1.0, 1024),
            oblique(side(48.0)),
        ),
    ]
}

/// Rays from a sphere of radius 2 to random points of the unit ball; a quarter stop inside.
fn incoherent(n: usize) -> Vec<Ray> {
    let mut rng = Rng(0x1234_5678);
    (0..n)
        .map(|i| {
            let origin = rng.in_ball(1.0).normalize_or(DVec3::X) * 2.0;
            let direction = rng.in_ball(1.0) - origin;
            let t_end = if i % 4 == 0 {
                0.5 + rng.unit()
            } else {
                f64::INFINITY
            };
            Ray::with_range(origin, direction, 0.0, t_end)
        })
        .collect()
}

/// Rays tangent to one of the `shells` uniform shells of the unit sphere, missing or
/// cutting it by a relative `10^-u`, `u` uniform in `[6, 12]`, in random directions.
fn near_tangent(n: usize, shells: usize) -> Vec<Ray> {
    let mut rng = Rng(0x7a9e_0001);
    (0..n)
        .map(|_| {
            let k = 1 + rng.below(shells);
            let radius = k as f64 / shells as f64;
            let off = 10f64.powf(-rng.range(6.0, 12.0)) * if rng.chance(0.5) { 1.0 } else { -1.0 };
            let d = rng.direction();
            let (u, a) = (d.any_orthonormal_vector(), rng.range(0.0, TAU));
            let foot = (u * a.cos() + d.cross(u) * a.sin()) * (radius * (1.0 + off));
            Ray::new(foot - d * 2.0, d)
        })
        .collect()
}
