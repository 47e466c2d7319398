//! Where a packet writes its visits: one region per lane in a flat buffer.
//!
//! The step loop writes a visit for every lane in every step that changes some lane's
//! voxel, and keeps only those that count ([`LaneVisits::put_step`] with `keep`), so it
//! needs no branch per lane; a single lane appends with [`LaneVisits::push`]. Each such step needs one free slot per lane: [`LaneVisits::make_room`] grows the
//! buffer when the lanes could be full. The buffer is reused from packet to packet.

use super::lanes::MAX_LANES;
use crate::voxel::{Visit, VoxelIndex};

const EMPTY: Visit = Visit {
    index: VoxelIndex {
        radial: 0,
        polar: 0,
        azimuthal: 0,
    },
    t_enter: 0.0,
    t_exit: 0.0,
};

/// The visits of the lanes of one packet.
#[derive(Debug)]
pub(crate) struct LaneVisits {
    /// Lane `i` owns `buf[i * stride..i * stride + cap]`.
    buf: Vec<Visit>,
    cap: usize,
    /// `cap` plus two: an odd number of cache lines between lanes, so that the lanes'
    /// current slots do not compete for the same cache sets.
    stride: usize,
    /// Index in `buf` of each lane's next slot (`lane * stride` plus its visit count).
    next: [usize; MAX_LANES],
    /// Slots handed out per lane since the last `clear` (at least every lane's count).
    handed: usize,
}

impl Default for LaneVisits {
    fn default() -> Self {
        LaneVisits {
            buf: Vec::new(),
            cap: 0,
            stride: 0,
            next: [0; MAX_LANES],
            handed: 0,
        }
    }
}

impl LaneVisits {
    /// Empties every lane (keeping the memory).
    pub fn clear(&mut self) {
        self.next = std::array::from_fn(|lane| lane * self.stride);
        self.handed = 0;
    }

    /// Number of visits lane `lane` holds.
    #[inline(always)]
    fn count(&self, lane: usize) -> usize {
        self.next[lane] - lane * self.stride
    }

    /// Makes sure every lane has room for one more visit.
    #[inline(always)]
    pub fn make_room(&mut self) {
        if self.handed == self.cap {
            self.grow();
        }
        self.handed += 1;
    }

    #[cold]
    fn grow(&mut self) {
        let cap = (self.cap * 2).max(64);
        let stride = cap + 2;
        let mut buf = vec![EMPTY; stride * MAX_LANES];
        for lane in 0..MAX_LANES {
            let (old, n) = (lane * self.stride, self.count(lane));
            buf[lane * stride..lane * stride + n].copy_from_slice(&self.buf[old..old + n]);
            self.next[lane] = lane * stride + n;
        }
        self.buf = buf;
        self.cap = cap;
        self.stride = stride;
    }

    /// Appends `visit` to lane `lane` alone (growing the buffer if that lane is full).
    #[inline]
    pub fn push(&mut self, lane: usize, visit: Visit) {
        if self.count(lane) == self.cap {
            self.grow();
        }
        let at = self.next[lane];
        self.buf[at] = visit;
        self.next[lane] = at + 1;
        self.handed = self.handed.max(self.count(lane));
    }

    /// Writes one step of the first `width` lanes: lane `i` gets the visit of voxel
    /// `bins[..][i]` from `t_enter[i]` to `t_exit[i]`, kept where bit `i` of `keep` is set
    /// (a slot must have been made by [`LaneVisits::make_room`]).
    #[inline(always)]
    pub fn put_step(
        &mut self,
        width: usize,
        keep: u32,
        bins: &[[i32; MAX_LANES]; 3],
        t_enter: &[f64; MAX_LANES],
        t_exit: &[f64; MAX_LANES],
    ) {
        for i in 0..width {
            let at = self.next[i];
            self.buf[at] = Visit {
                index: VoxelIndex::new(bins[0][i] as u32, bins[1][i] as u32, bins[2][i] as u32),
                t_enter: t_enter[i],
                t_exit: t_exit[i],
            };
            self.next[i] = at + ((keep >> i) & 1) as usize;
        }
    }

    /// The visits of lane `lane`, in order.
    pub fn lane(&self, lane: usize) -> &[Visit] {
        &self.buf[lane * self.stride..self.next[lane]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn visit(k: u32) -> Visit {
        Visit {
            index: VoxelIndex::new(k, 0, 0),
            t_enter: k as f64,
            t_exit: k as f64 + 1.0,
        }
    }

    #[test]
    fn lanes_keep_their_visits_in_order_across_growth() {
        let mut out = LaneVisits::default();
        for round in 0..2 {
            out.clear();
            for k in 0..300u32 {
                // Lane `lane` keeps every visit whose number is a multiple of lane + 1.
                let keep = (0..MAX_LANES)
                    .filter(|&lane| k % (lane as u32 + 1) == 0)
                    .fold(0u32, |m, lane| m | 1 << lane);
                let bins = [[k as i32; MAX_LANES], [0; MAX_LANES], [0; MAX_LANES]];
                let enter = [k as f64; MAX_LANES];
                let exit = [k as f64 + 1.0; MAX_LANES];
                out.make_room();
                out.put_step(MAX_LANES, keep, &bins, &enter, &exit);
            }
            // One lane alone goes on past the capacity: the buffer grows for it.
            for k in 300..700u32 {
                out.push(3, visit(k));
            }
            for lane in 0..MAX_LANES {
                let mut want: Vec<Visit> = (0..300u32)
                    .filter(|k| k % (lane as u32 + 1) == 0)
                    .map(visit)
                    .collect();
                if lane == 3 {
                    want.extend((300..700u32).map(visit));
                }
                assert_eq!(out.lane(lane), &want[..], "round {round}, lane {lane}");
            }
        }
    }
}
