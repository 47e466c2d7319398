//! The seed document's entry point, `walk_spherical_volume`, with its signature and
//! conventions (SPEC section 4).

use crate::grid::{BoundaryTie, Convention, Edges, GridError, SphericalGrid};
use crate::ray::{Ray, WalkError};
use glam::DVec3;
use std::fmt;

/// Why [`walk_spherical_volume`] failed: a bad grid or a bad ray.
#[derive(Clone, Debug, PartialEq)]
pub enum SeedError {
    /// The bounds or section counts do not describe a valid grid.
    Grid(GridError),
    /// The ray or its time range is invalid.
    Walk(WalkError),
}

impl fmt::Display for SeedError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SeedError::Grid(e) => write!(f, "bad grid: {e}"),
            SeedError::Walk(e) => write!(f, "bad ray: {e}"),
        }
    }
}

impl std::error::Error for SeedError {}

impl From<GridError> for SeedError {
    fn from(e: GridError) -> Self {
        SeedError::Grid(e)
    }
}

impl From<WalkError> for SeedError {
    fn from(e: WalkError) -> Self {
        SeedError::Walk(e)
    }
}

/// The seed document's traversal: the voxels `[radial, polar, azimuthal]` the ray
/// `ray_origin + t * ray_direction`, `t` in `[t_begin, t_end]`, passes through, in order.
///
/// Bounds are `[radial, polar, azimuthal]`; `max_bound[0]` is the sphere's radius. The
/// angles follow the seed convention ([`Convention::Seed`]) and the indices the seed
/// numbering: radial 1 is the outermost shell, angular bins count from 0 at `min_bound`.
/// A ray lying in an angular boundary belongs to the bin below it, as in the seed's
/// implementation ([`BoundaryTie::Below`]); SPEC section 4 lists where this function
/// still differs from the seed's.
///
/// ```
/// use spherical_traversal::walk_spherical_volume;
/// use std::f64::consts::TAU;
///
/// let voxels = walk_spherical_volume(
///     [-13.0, -13.0, -13.0], [1.0, 1.0, 1.0],
///     [0.0, 0.0, 0.0], [10.0, TAU, TAU],
///     4, 4, 4, [0.0, 0.0, 0.0], 0.0, 30.0,
/// )?;
/// assert_eq!(voxels, [[1, 2, 2], [2, 2, 2], [3, 2, 2], [4, 2, 2],
///                     [4, 0, 0], [3, 0, 0], [2, 0, 0], [1, 0, 0]]);
/// # Ok::<(), spherical_traversal::SeedError>(())
/// ```
#[allow(clippy::too_many_arguments)]
pub fn walk_spherical_volume(
    ray_origin: [f64; 3],
    ray_direction: [f64; 3],
    min_bound: [f64; 3],
    max_bound: [f64; 3],
    num_radial_sections: usize,
    num_polar_sections: usize,
    num_azimuthal_sections: usize,
    sphere_center: [f64; 3],
    t_begin: f64,
    t_end: f64,
) -> Result<Vec<[u32; 3]>, SeedError> {
    let grid = seed_grid(
        min_bound,
        max_bound,
        [
            num_radial_sections,
            num_polar_sections,
            num_azimuthal_sections,
        ],
        sphere_center,
    )?;
    let ray = Ray::with_range(
        DVec3::from_array(ray_origin),
        DVec3::from_array(ray_direction),
        t_begin,
        t_end,
    );
    let n = grid.radial_bins();
    let mut out = Vec::new();
    grid.walk(&ray, |v| out.push(v.index.to_seed(n)))?;
    Ok(out)
}

/// The grid [`walk_spherical_volume`] walks: the seed convention, centred at
/// `sphere_center`, with `sections[i]` uniform bins from `min_bound[i]` to `max_bound[i]`
/// on the axes `[radial, polar, azimuthal]`, rays lying in an angular boundary in the bin
/// below it ([`BoundaryTie::Below`]). Walk it with [`SphericalGrid::walk`] for
/// the visits' times as well; [`VoxelIndex::to_seed`](crate::VoxelIndex::to_seed) gives
/// the seed numbering.
///
/// ```
/// use spherical_traversal::{Ray, seed_grid};
/// use glam::DVec3;
/// use std::f64::consts::TAU;
///
/// let grid = seed_grid([0.0; 3], [10.0, TAU, TAU], [4, 4, 4], [0.0; 3])?;
/// let ray = Ray::with_range(DVec3::splat(-13.0), DVec3::ONE, 0.0, 30.0);
/// let visits = grid.walk_vec(&ray)?;
/// assert_eq!(visits.len(), 8);
/// assert_eq!(visits[0].index.to_seed(4), [1, 2, 2]);
/// assert_eq!(visits[3].t_exit, 13.0); // at the centre
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn seed_grid(
    min_bound: [f64; 3],
    max_bound: [f64; 3],
    sections: [usize; 3],
    sphere_center: [f64; 3],
) -> Result<SphericalGrid, GridError> {
    let axis = |i: usize| Edges::uniform(min_bound[i], max_bound[i], sections[i]);
    SphericalGrid::builder(Convention::Seed)
        .center(DVec3::from_array(sphere_center))
        .radial(axis(0))
        .polar(axis(1))
        .azimuthal(axis(2))
        .boundary_tie(BoundaryTie::Below)
        .build()
}
