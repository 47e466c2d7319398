//! Grids the suites use often.

use spherical_traversal::{Convention, Edges, SphericalGrid};
use std::f64::consts::{PI, TAU};

/// Seed-convention grid with full angular ranges.
pub fn seed_grid(radial: Edges, n_polar: usize, n_azimuthal: usize) -> SphericalGrid {
    SphericalGrid::builder(Convention::Seed)
        .radial(radial)
        .polar(Edges::uniform(0.0, TAU, n_polar))
        .azimuthal(Edges::uniform(0.0, TAU, n_azimuthal))
        .build()
        .unwrap()
}

/// Physics-convention grid with full angular ranges.
pub fn physics_grid(radial: Edges, n_theta: usize, n_phi: usize) -> SphericalGrid {
    SphericalGrid::builder(Convention::Physics)
        .radial(radial)
        .polar(Edges::uniform(0.0, PI, n_theta))
        .azimuthal(Edges::uniform(0.0, TAU, n_phi))
        .build()
        .unwrap()
}
