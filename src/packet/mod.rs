//! Ray packets: several rays walked together in structure-of-arrays lanes.
//!
//! A packet kernel walks up to `L::WIDTH` rays at once ([`Lanes`]: `f64x4`, `f32x8`,
//! `f64x8`, `f32x16` from `wide`). Each lane's set-up is the scalar walker's; the step
//! loop keeps every family's next crossing as a lane vector and updates it under masks
//! (see `walker.rs`). Kernels are chosen through [`crate::Batch::kernel`].
//!
//! # Precision
//! * `f64` lanes repeat the scalar walker's arithmetic operation for operation and report
//!   exactly its visits, bit for bit.
//! * `f32` lanes compute local times (grid units, re-based at the closest approach, so
//!   their magnitude is about the grid's crossing time `r_max / |d|`) in single precision
//!   and convert to ray time in `f64`. Measured on the test suite's random rays: times
//!   within `1.1e-6 (r_max / |d| + |t_closest|)` of the scalar walker's (bound asserted:
//!   `4e-6`), the same voxel sequence for every ray except those with two crossings closer
//!   than about `7.6e-6 r_max / |d|` (64 f32 ulps), which may swap or merge, and rays within
//!   `1e-8` of tangent to a shell, which f32 cannot tell from tangent. The time spent in the
//!   grid agrees to `1e-5 r_max / |d|` on every ray (`tests/packets.rs`).
//!
//! # Speed
//! This first packet walker gathers ring entries and emits visits lane by lane; on the seed
//! benchmark `f32x16` is about 1.2 times the scalar walker and the `f64` kernels about equal
//! to it (see the README's tables), so [`crate::Kernel::Auto`] picks the scalar walker.

pub(crate) mod lanes;
pub(crate) mod output;
pub(crate) mod walker;

pub use lanes::Lanes;
