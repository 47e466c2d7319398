//! What `f32` lanes need that `f64` lanes do not, all in one place. `f64` lanes compute
//! the scalar walker's own values, so every function here is the identity for them.
//!
//! `f32` lanes compute local times in single precision, so
//! * a crossing's ray time may round to before the lane's last transition or past its
//!   end: ray times are held to `[t_enter, t_end]` ([`hold`]), so that visits stay within
//!   `[t_begin, t_end]` and in order;
//! * a lane handed over to the scalar walker continues in `f64` from its rounded state:
//!   its pending angular crossings are recomputed in `f64` ([`handed_over`]), so that
//!   edges crossed at the same time (such as the seed convention's polar and azimuthal
//!   edges at pi/2, one plane) stay simultaneous; its visits are held to the lane's range
//!   like the packet's ([`Held`]); and a visit that continues the one the packet wrote
//!   last (the lane left a voxel in the packet and comes back to it at that same time,
//!   its pending crossing recomputed in `f64`) is joined to it ([`join`]).

use super::sink::LaneSink;
use crate::families::{Family, LaneFamily};
use crate::simd::Lanes;
use crate::voxel::Visit;
use wide::f64x4;

/// Ray times `t` of four lanes held to `[enter, end]`.
#[inline(always)]
pub(super) fn hold<L: Lanes>(t: f64x4, enter: f64x4, end: f64x4) -> f64x4 {
    if L::DOUBLE {
        t
    } else {
        t.fast_max(enter).fast_min(end)
    }
}

/// Lane `i`'s families as the scalar walker takes them over. The pending shell crossing
/// keeps its `f32` time: near tangency its `f64` time from the `f32`-rounded impact
/// distance would not match the inbound one.
#[inline(always)]
pub(super) fn handed_over<L: Lanes, S: LaneFamily<L>, P: LaneFamily<L>, A: LaneFamily<L>>(
    sh: &S,
    po: &P,
    az: &A,
    i: usize,
) -> (S::Scalar, P::Scalar, A::Scalar) {
    let (s, mut p, mut a) = (sh.lane(i), po.lane(i), az.lane(i));
    if !L::DOUBLE {
        p.refresh();
        a.refresh();
    }
    (s, p, a)
}

/// A handed-over lane's visits from the scalar walker, held to the lane's range.
pub(super) struct Held {
    /// The end of the lane's last visit (its `t_enter` at the hand-over).
    floor: f64,
    t_end: f64,
}

impl Held {
    /// For a lane that entered its current voxel at `t_enter` and ends at `t_end`.
    #[inline(always)]
    pub fn new(t_enter: f64, t_end: f64) -> Self {
        Held {
            floor: t_enter,
            t_end,
        }
    }

    /// `v` held to the lane's range, or `None` where nothing of it is left.
    #[inline(always)]
    pub fn admit<L: Lanes>(&mut self, mut v: Visit) -> Option<Visit> {
        if !L::DOUBLE {
            v.t_enter = v.t_enter.max(self.floor);
            v.t_exit = v.t_exit.min(self.t_end);
            if v.t_exit <= v.t_enter {
                return None;
            }
            self.floor = v.t_exit;
        }
        Some(v)
    }
}

/// Joins lane `i`'s visit `first` (its first from the scalar walker) to the one before
/// it where it continues it.
#[inline(always)]
pub(super) fn join<L: Lanes>(out: &mut impl LaneSink, i: usize, first: usize) {
    if !L::DOUBLE {
        out.join_at(i, first);
    }
}
