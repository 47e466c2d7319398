//! A small grid and a ray across it, for the unit tests of the layers above.

use super::{Convention, Edges, SphericalGrid};
use crate::ray::Ray;
use glam::DVec3;

/// Four uniform shells over `[0, 1]`, nothing else.
pub(crate) fn four_shells() -> SphericalGrid {
    SphericalGrid::builder(Convention::Seed)
        .radial(Edges::uniform(0.0, 1.0, 4))
        .build()
        .unwrap()
}

/// The line `y = 0.1` from `x = -2` along `+x`, from time 0 to `t_end` (at `t_end = 2` it
/// is at its closest approach to the centre, in the innermost shell).
pub(crate) fn past_the_centre(t_end: f64) -> Ray {
    Ray::with_range(DVec3::new(-2.0, 0.1, 0.0), DVec3::X, 0.0, t_end)
}
