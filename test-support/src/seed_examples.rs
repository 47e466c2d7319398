//! The seed document's two worked examples: its grid, the rays and the voxel lists it
//! gives (seed indexing: radial 1 is the outermost shell).

use glam::DVec3;
use spherical_traversal::{Edges, Ray, SphericalGrid};

/// One worked example of the seed document.
#[derive(Clone, Copy, Debug)]
pub struct SeedExample {
    /// The ray's origin.
    pub origin: [f64; 3],
    /// Its direction.
    pub direction: [f64; 3],
    /// Where the walk starts.
    pub t_begin: f64,
    /// Where it ends.
    pub t_end: f64,
    /// The voxels the document lists, seed indexing.
    pub voxels: [[u32; 3]; 8],
}

impl SeedExample {
    /// The example's ray.
    pub fn ray(&self) -> Ray {
        Ray::with_range(
            DVec3::from_array(self.origin),
            DVec3::from_array(self.direction),
            self.t_begin,
            self.t_end,
        )
    }
}

/// The document's two examples, through the centre of [`seed_document_grid`].
pub const SEED_EXAMPLES: [SeedExample; 2] = [
    SeedExample {
        origin: [-13.0, -13.0, -13.0],
        direction: [1.0, 1.0, 1.0],
        t_begin: 0.0,
        t_end: 30.0,
        voxels: [
            [1, 2, 2],
            [2, 2, 2],
            [3, 2, 2],
            [4, 2, 2],
            [4, 0, 0],
            [3, 0, 0],
            [2, 0, 0],
            [1, 0, 0],
        ],
    },
    SeedExample {
        origin: [-15.0, 15.0, 15.0],
        direction: [1.0, -1.0, -1.0],
        t_begin: 0.01,
        t_end: 30.0,
        voxels: [
            [1, 1, 1],
            [2, 1, 1],
            [3, 1, 1],
            [4, 1, 1],
            [4, 3, 3],
            [3, 3, 3],
            [2, 3, 3],
            [1, 3, 3],
        ],
    },
];

/// The examples' grid: radius 10 around the origin, 4 x 4 x 4 uniform bins, the seed
/// convention (`min_bound` 0, `max_bound` `[10, 2 pi, 2 pi]`).
pub fn seed_document_grid() -> SphericalGrid {
    crate::seed_grid(Edges::uniform(0.0, 10.0, 4), 4, 4)
}
