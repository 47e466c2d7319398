//! Where a packet's walk delivers its lanes' visits: stored per lane ([`LaneVisits`]) for
//! walks, or taken in on the spot by a projection's integrator.
//!
//! [`LaneVisits`]: super::LaneVisits

use crate::simd::MAX_LANES;
use crate::voxel::Visit;

/// One step of a packet's first `width` lanes: lane `i` has finished its visit of voxel
/// `bins[..][i]` from `t_enter[i]` to `t_exit[i]` where bit `i` of `keep` is set; the
/// other lanes' entries mean nothing (their voxels may lie outside the grid).
#[derive(Clone, Copy, Debug)]
pub(crate) struct PacketStep<'a> {
    pub width: usize,
    pub keep: u32,
    pub bins: &'a [[i32; MAX_LANES]; 3],
    pub t_enter: &'a [f64; MAX_LANES],
    pub t_exit: &'a [f64; MAX_LANES],
}

/// Receives the visits of the lanes of one packet, in order per lane.
pub(crate) trait LaneSink {
    /// Starts a packet: every lane has no visits yet.
    fn clear(&mut self);

    /// Called before each [`LaneSink::put_step`]: makes sure every lane can take one more
    /// visit.
    #[inline(always)]
    fn make_room(&mut self) {}

    /// Lane `lane` alone has finished `visit`.
    fn push(&mut self, lane: usize, visit: Visit);

    /// One step of the packet's lanes.
    fn put_step(&mut self, step: &PacketStep<'_>);

    /// Whether the walk of some lane may end before its last visit ([`LaneSink::done`]);
    /// the default, for sinks that take every visit: never.
    #[inline(always)]
    fn stops(&self) -> bool {
        false
    }

    /// Whether lane `lane` needs no more visits (a projection's line whose integrator
    /// state is final); asked only where [`LaneSink::stops`].
    #[inline(always)]
    fn done(&self, lane: usize) -> bool {
        let _ = lane;
        false
    }

    /// Number of visits lane `lane` has taken since the last [`LaneSink::clear`], where
    /// the sink keeps them (0 where it does not).
    fn count(&self, lane: usize) -> usize;

    /// Joins lane `lane`'s visit `k` to its visit `k - 1` where it continues it (the same
    /// voxel, entered when that one was left); returns whether it did. Sinks that do not
    /// keep visits take the two parts as they came.
    fn join_at(&mut self, lane: usize, k: usize) -> bool;
}
