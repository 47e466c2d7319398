//! Ray packets: several rays walked together in structure-of-arrays lanes.
//!
//! A packet kernel walks up to `L::WIDTH` rays at once ([`Lanes`]: `f64x4`, `f32x8`,
//! `f64x8`, `f32x16` from `wide`), one walker generic over the lane type (`walker.rs`).
//! * Set-up runs in `f64` lanes (`setup.rs`; eight at a time with AVX-512, else four):
//!   the local frame and start of every ray, then the shells' and fans' first states and
//!   their crossings within the tolerance of the start, each with the scalar walker's
//!   operations in its order, so each lane's state is the scalar walker's own. Cones and
//!   the rare lanes that need a scalar special case (a frame out of range, a line
//!   through a fan's axis, a ring that is not near-uniform) are set up by the scalar
//!   code. The rays of an orthographic packet (one direction for all) share the
//!   direction's terms of the local frame. The packet keeps its lanes' prepared walks as
//!   field arrays (written by masked vector stores); a lane that the scalar code takes
//!   over (the hybrid switch, a special case) reads its walk from them.
//! * The step loop keeps every family's next crossing, bin and state as lane vectors and
//!   updates them under masks with `select`: shells (uniform radii recomputed exactly),
//!   fans (rings with extra entries skip them in masked passes) and cones (both roots of
//!   the quadratic, the equator plane and the change of phase as masked selects). No lane
//!   branches; a family's step runs only when some lane crosses it. Simultaneous crossings
//!   merge within the scalar walker's tolerance, lane by lane.
//! * Shells and cones compute the crossing after the next one a step ahead, so that the
//!   square roots and divisions are off the loop's chain of dependent operations (the
//!   same look-ahead for fans measured no faster). Table lookups (ring and cone edge
//!   terms, explicit radii) are one hardware gather per family step where the build has
//!   AVX2 or AVX-512 (`gather.rs`).
//! * Lanes retire when they leave the grid for good or reach `t_end`. Once at most half of
//!   a packet's lanes are still walking, they finish with the scalar walker from their lane
//!   state (the hybrid switch; measured in `walker.rs`).
//! * Visits go to one reused buffer with a region per lane; every lane writes a slot in
//!   each step that changes some voxel and keeps it when it counts, so emission has no
//!   branch per lane either. With AVX2 each lane's 32-byte visit is built in registers
//!   (a 4 x 4 transposition; eight lanes at a time by two-source permutations with
//!   AVX-512) and stored whole.
//!
//! Kernels are chosen through [`crate::Batch::kernel`].
//!
//! # Precision
//! * `f64` lanes repeat the scalar walker's arithmetic operation for operation and report
//!   exactly its visits, bit for bit (tested on random grids of both conventions, ragged
//!   packets and the stiff cases, `tests/packets.rs`).
//! * `f32` lanes compute local times (grid units, re-based at the closest approach, so
//!   their magnitude is about the grid's crossing time `r_max / |d|`) in single precision
//!   and convert to ray time in `f64`. Measured on the test suite's random rays: times
//!   within `1.8e-6 (r_max / |d| + |t_closest|)` of the scalar walker's (bound asserted:
//!   `4e-6`). The voxel sequence is the same for every ray except:
//!   - two crossings closer than about `7.6e-6 r_max / |d|` (64 f32 ulps), which may swap
//!     or merge, or split a crossing that `f64` sees as one into two;
//!   - rays within `1e-6 r_max` of tangent to a shell, which f32 cannot tell from tangent;
//!   - rays within about `1e-6 r_max` of a fan's axis line, which takes in every ray
//!     lying in one of its planes, or within rounding of one: f32 places the line only to
//!     about `1e-7 r_max`, so it may pass the axis on the other side and sweep the bins
//!     beside it, or walk a ray along a sector's edge plane as inside the sector where
//!     `f64` has it just outside (or the reverse). Then even the time in the grid may
//!     differ, by up to the whole chord (seen: a ray along a sector's edge, reaching the
//!     axis at the sphere's exit, walked inside the sector instead of outside; a line
//!     through a theta cone of `1e-9` rad, which hugs the axis, whose visits after the
//!     axis were lost). The scalar walker and the `f64` kernels classify such rays
//!     exactly; use them where rays run along fan planes.
//!
//!   Other than on such rays, the time spent in the grid agrees to `1e-5 r_max / |d|` on
//!   the suites' fixed and stiff rays, and to `1e-4` on random ones, whose crossings at a
//!   grazing angle `a` carry an error of about `eps_f32 / a` (one in 600 000 came to
//!   `1.6e-5`). Lanes that the hybrid switch hands to the scalar walker continue in `f64`
//!   from their `f32` state, with their pending angular crossings recomputed in `f64`.
//!
//! # Speed
//! One thread, `target-cpu=native` on an AVX-512 machine (the README's tables): on the seed
//! benchmark (parallel rays) `f32x16` is about 2.4-2.6 times the scalar walker, `f64x8`
//! about 1.8-2.0 times and `f64x4` 1.2-1.3 times; on the physics convention `f32x16` and `f64x8`
//! are about 2.6 and 1.8 times; on incoherent rays about 1.6 and 1.3 times. In AVX2
//! halves (`x86-64-v3`) the `f64` kernels are about as fast as the scalar walker and the
//! `f32` ones about 1.5 times as fast.
//! [`crate::Kernel::Auto`] picks accordingly.

mod output;
mod single;
mod walker;

pub(crate) use output::LaneVisits;
pub(crate) use walker::walk_packet;
