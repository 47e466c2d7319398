//! The bottom layer: exact floating-point helpers and the lane types of the packet
//! kernels. Nothing here knows about grids or rays.
//!
//! * `exact.rs`: power-of-two scaling, the exact product and the accurate difference of
//!   products, for `f64` and lanes alike.
//! * `real.rs`: [`Real`], the arithmetic `f64` and every lane type share, so that the
//!   families' arithmetic is written once for the scalar walker and the packet kernels.
//! * `lanes.rs`: [`Lanes`], a trait over `wide`'s `f64x4`, `f32x8`, `f64x8` and `f32x16`.
//! * `gather.rs`: table lookups for every lane at once (hardware gathers where the build
//!   has them; the crate's `unsafe` code, each block with its reason).
//! * `expm1.rs`: `exp(x) - 1` for `x <= 0` in any of them (emission-absorption).
//! * `angle.rs`: a fast approximation of `atan2` (a first guess the fans settle).
//! * `table.rs`: [`Table`], a lookup table kept in both precisions.

pub(crate) mod angle;
pub(crate) mod exact;
mod expm1;
// Hardware gathers; the reason for its `unsafe` is in the module.
#[allow(unsafe_code)]
mod gather;
mod lanes;
mod real;
mod table;

pub(crate) use expm1::exp_m1_nonpositive;
pub(crate) use lanes::{Lanes, MAX_LANES, RegisterF32, RegisterF64, lanes_of};
pub(crate) use real::{Int, IntTable, Real};
pub(crate) use table::Table;
