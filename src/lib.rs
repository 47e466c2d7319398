//! # spherical-traversal
//!
//! Walks rays through spherical-coordinate voxel grids (radial shells x polar sections x
//! azimuthal sections) and reports, in order, every voxel a ray passes through with the
//! times it enters and leaves it.
//!
//! * Grids: any centre, uniform or explicit (e.g. log-spaced) edges, hollow cores, angular
//!   sectors (narrow, wider than pi, straddling angle 0, or the full circle), in the seed
//!   document's angle convention or the physics one (theta cones, phi half-planes). See
//!   [`SphericalGrid`].
//! * Walks: exact interval semantics (SPEC section 2), watertight boundaries, merged
//!   simultaneous crossings, robust on tangent, far-away and axis-crossing rays. See
//!   [`SphericalGrid::walk`] and the walker's tolerance, [`SphericalGrid::time_tolerance`].
//! * The seed document's entry point [`walk_spherical_volume`], with its signature,
//!   convention and indexing.
//!
//! ## Scalar walk
//! ```
//! use spherical_traversal::{Convention, Edges, Ray, SphericalGrid};
//! use glam::DVec3;
//! use std::f64::consts::PI;
//!
//! // Physics convention: 8 log-spaced shells from r = 0.1 to 10, 4 theta cones, 8 phi planes.
//! let grid = SphericalGrid::builder(Convention::Physics)
//!     .radial(Edges::log_spaced(0.1, 10.0, 8))
//!     .polar(Edges::uniform(0.0, PI, 4))
//!     .azimuthal(Edges::uniform(0.0, 2.0 * PI, 8))
//!     .build()?;
//! let ray = Ray::new(DVec3::new(-20.0, 0.5, 0.3), DVec3::X);
//! let visits = grid.walk_vec(&ray)?;
//! // The ray skips the hollow core (r < 0.1) only if it passes inside it; this one does not.
//! let first = visits.first().unwrap();
//! assert_eq!(first.index.radial, 7); // outermost shell
//! for pair in visits.windows(2) {
//!     assert_eq!(pair[0].t_exit, pair[1].t_enter); // watertight
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! The visitor form [`SphericalGrid::walk`] allocates nothing:
//! ```
//! # use spherical_traversal::{Convention, Edges, Ray, SphericalGrid};
//! # use glam::DVec3;
//! # let grid = SphericalGrid::builder(Convention::Seed)
//! #     .radial(Edges::uniform(0.0, 1.0, 16)).build()?;
//! let field = vec![1.0; 16]; // one value per shell
//! let mut column = 0.0;
//! grid.walk(&Ray::new(DVec3::new(0.0, 0.0, -5.0), DVec3::Z), |v| {
//!     column += field[v.index.radial as usize] * (v.t_exit - v.t_enter);
//! })?;
//! assert!((column - 2.0).abs() < 1e-12);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

//!
//! ## Packets and batches
//! Host renderers hand over many rays at once. [`SphericalGrid::batch`] walks them on all
//! cores, with the scalar walker or a packet kernel ([`Kernel`]: 4 or 8 rays per packet in
//! `f64` lanes, which report exactly what the scalar walker reports, or 8 or 16 in `f32`
//! lanes, within a documented error), and returns CSR arrays, calls back per ray, or
//! streams every visit into per-thread accumulators:
//! ```
//! use spherical_traversal::{Convention, Edges, Kernel, Ray, SphericalGrid};
//! use glam::DVec3;
//!
//! let grid = SphericalGrid::builder(Convention::Seed)
//!     .radial(Edges::uniform(0.0, 1.0, 32))
//!     .polar(Edges::uniform(0.0, std::f64::consts::TAU, 32))
//!     .azimuthal(Edges::uniform(0.0, std::f64::consts::TAU, 32))
//!     .build()?;
//! // An orthographic 64 x 64 image plane looking along +z.
//! let rays: Vec<Ray> = (0..64 * 64)
//!     .map(|p| {
//!         let (x, y) = ((p % 64) as f64 / 32.0 - 1.0, (p / 64) as f64 / 32.0 - 1.0);
//!         Ray::new(DVec3::new(x, y, -2.0), DVec3::Z)
//!     })
//!     .collect();
//! let csr = grid.batch().kernel(Kernel::F64x4).walk_csr(&rays[..]);
//! assert_eq!(csr.visits_of(2080), &grid.walk_vec(&rays[2080])?[..]); // bit for bit
//!
//! // Integrate a field along every ray without storing the visits: one image per thread.
//! let (images, errors) = grid.batch().kernel(Kernel::F32x16).sample(
//!     &rays[..],
//!     || vec![0.0f64; rays.len()],
//!     |image, ray, voxel, t0, t1| image[ray] += (1 + voxel.radial) as f64 * (t1 - t0),
//! );
//! assert!(errors.is_empty());
//! let image: Vec<f64> = (0..rays.len()).map(|p| images.iter().map(|i| i[p]).sum()).collect();
//! assert!(image[2080] > 0.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![deny(unsafe_code)]
#![warn(missing_docs)]

// Layers, bottom to top; each imports only from those before it (docs/ARCHITECTURE.md):
// simd; ray, voxel; frame; grid; families; walk; packet; batch; project; seed.
mod batch;
mod families;
mod frame;
mod grid;
mod lanewise;
mod packet;
mod project;
mod ray;
mod seed;
mod simd;
mod voxel;
mod walk;

pub use batch::{Batch, Csr, Kernel, LengthMismatch, Rays, RaysSoa, UnknownKernel};
pub use frame::{EVENT_TOLERANCE, TIME_RESOLUTION};
pub use grid::{
    Axis, BoundaryTie, Convention, Edges, GridBuilder, GridError, LYING_TOLERANCE, MAX_ANGLE,
    MAX_BINS, SphericalGrid, UnknownBoundaryTie,
};
pub use project::{
    Builtin, BuiltinIntegrator, Camera, CameraParts, EmissionAbsorption, Field, Image, Integrator,
    Max, Mean, Min, MisplacedPart, ProjectError, Projection, Segment, Shape, Step, Sum,
    UnknownIntegrator, Value,
};
pub use ray::{Ray, WalkError};
pub use seed::{SeedError, seed_grid, walk_spherical_volume};
pub use voxel::{Indexing, Visit, VoxelIndex};

#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;
