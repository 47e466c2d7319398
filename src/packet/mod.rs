//! Ray packets: several rays walked together in structure-of-arrays lanes.
//!
//! A packet kernel walks up to `L::WIDTH` rays at once (`f64x4`, `f32x8`, `f64x8`,
//! `f32x16` from `wide`), one walker generic over the lane type (`walker.rs`).
//! * Set-up runs in `f64` lanes (eight at a time with AVX-512, else four): the local frame
//!   and start of every ray (`crate::frame::lanes`), then each family's first state and
//!   its crossings within the tolerance of the start, by the families' own code (the same
//!   as the scalar walker's), so each lane's state is the scalar walker's own. Lanes that
//!   need a scalar special case of the frame (a scale out of range, times that overflow)
//!   are prepared by the scalar code. The rays of an orthographic packet (one direction
//!   for all) share the direction's terms of the local frame.
//! * The step loop keeps every family's next crossing, bin and state as lane vectors and
//!   updates them under masks: shells (uniform radii recomputed exactly), fans (rings with
//!   extra entries skip them in masked passes) and cones (both roots of the quadratic, the
//!   equator plane and the change of phase as masked selects). A family's step runs only
//!   when some lane crosses it. Simultaneous crossings merge within the scalar walker's
//!   tolerance, lane by lane.
//! * Shells and cones compute the crossing after the next one a step ahead, so that the
//!   square roots and divisions are off the loop's chain of dependent operations. Table
//!   lookups (ring and cone edge terms, explicit radii) are one hardware gather per
//!   family step where the build has AVX2 or AVX-512.
//! * Lanes retire when they leave the grid for good or reach `t_end`. Once at most half of
//!   a packet's lanes are still walking, they finish with the scalar walker from their lane
//!   state (the hybrid switch).
//! * Visits go to one reused buffer with a region per lane (`output.rs`); every lane writes
//!   a slot in each step that changes some voxel and keeps it when it counts, so emission
//!   has no branch per lane either. With AVX2 each lane's 32-byte visit is built in
//!   registers (a 4 x 4 transposition; eight lanes at a time by two-source permutations
//!   with AVX-512) and stored whole.
//! * What `f32` lanes need beyond that is in `single.rs`. Their error bound is documented
//!   on [`crate::Kernel`].

mod output;
mod single;
mod sink;
mod walker;

pub(crate) use output::LaneVisits;
pub(crate) use sink::{LaneSink, PacketStep};
pub(crate) use walker::walk_packet;
