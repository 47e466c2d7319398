//! What the tests, the examples and the fuzzer of spherical-traversal share; not published.
//! Nothing the references use calls the walker except to get the documented event
//! tolerance (`SphericalGrid::time_tolerance`).
//!
//! Two independent reference walkers, so that a walker bug has to be made twice to pass:
//! * [`reference_walk`] (`reference.rs`): every boundary crossing of the line solved on its
//!   own in double-double arithmetic ([`DD`], [`LineDD`]), each piece classified by the
//!   [`Classifier`] (SPEC section 1 computed by brute force): the fixed and stiff cases'
//!   reference, exact to the last digits.
//! * [`oracle::walk`] (`oracle.rs`): plain `f64` in the ray's own time, written for clarity
//!   and for the many cases of the property tests.
//!
//! And: single crossings to 256 bits ([`Precise`], `precise.rs`), the checks of a walk's
//! invariants and chord (`checks.rs`), grids the suites use
//! often (`grids.rs`), one random generator ([`Rng`], SplitMix64), the random and stiff rays the kernel
//! comparisons share (`rays.rs`), the proptest
//! strategies of random grids and rays (`strategies.rs`), the seed document's worked
//! examples ([`SEED_EXAMPLES`]) and what the timing examples time
//! ([`count_visits`], `timing.rs`).

mod checks;
mod classify;
mod exact;
mod grids;
mod kernels;
pub mod oracle;
mod precise;
mod rays;
mod reference;
mod rng;
mod seed_examples;
pub mod strategies;
mod timing;

pub use checks::*;
pub use classify::*;
pub use exact::*;
pub use grids::*;
pub use kernels::{bits, f32_packet_kernels, f64_packet_kernels, same_bits, same_csr_bits};
pub use precise::{Crossing, Precise};
pub use rays::{mixed_rays, stiff_rays};
pub use reference::*;
pub use rng::Rng;
pub use seed_examples::{SEED_EXAMPLES, SeedExample, seed_document_grid};
pub use timing::count_visits;
