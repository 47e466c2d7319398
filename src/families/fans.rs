//! Fans: half-planes through an axis (seed polar and azimuthal angles, physics phi).
//!
//! Projected onto the fan's plane, a line `P(s) = p0 + s D` sweeps its angle monotonically,
//! through exactly half a turn from the direction of `-D` to that of `D`; the sense is the
//! sign of the 2-D cross product `p0 x D`. An edge with unit vector `e` is crossed iff it
//! lies in that open half-turn, i.e. iff `sense * (e x D) > 0`, at `s = -(e x p0) / (e x D)`.
//! A line through the axis (`p0 x D = 0`) keeps its angle and jumps by pi where it meets
//! the axis; a line parallel to the axis (`D = 0`) never changes angle.
//!
//! A line that passes the axis within rounding of it starts (seen from far before the
//! axis) at an angle within rounding of that of `-D`. If an edge lies along `-D` too, the
//! rounded start point may be classified in the gap before that edge while the edge tests
//! `e x D` place the whole sweep after it: the sweep would never cross it and keep its
//! first bin to the exit. [`Fan::new`] detects a start gap that lies wholly outside the
//! sweep's half-turn ([`Fan::start_is_off_sweep`]) and moves the start across the edge.
//!
//! The edges are read from the axis' ring ([`FanAxis`]): unit vectors in counter-clockwise
//! order, with extra non-boundary entries so that no gap exceeds pi/2.

use super::{Family, LaneFamily};
use crate::frame::LocalRay;
use crate::frame::lanes::Frames;
use crate::grid::edges::search_from;
use crate::grid::fan_axis::{FanAxis, FanPlane, OUTSIDE, cross};
use crate::simd::angle::approx_atan2;
use crate::simd::exact::diff_of_products;
use crate::simd::{Int, Lanes, MAX_LANES, lanes_of};
use glam::{DVec2, DVec3};
use std::f64::consts::TAU;

impl FanAxis {
    /// Ring gap containing the direction `p` (half-open: a point on an edge belongs to the
    /// gap counter-clockwise of it, except on a sector's top edge, which closes the last
    /// bin). The zero vector has angle 0.
    pub fn classify(&self, p: DVec2) -> usize {
        self.classify_with(p, self.fast_angle)
    }

    /// [`FanAxis::classify`], with the first guess from [`approx_atan2`] (`fast`, for
    /// rings whose gaps allow it) or from `atan2`: the same result either way.
    fn classify_with(&self, p: DVec2, fast: bool) -> usize {
        let p = if p == DVec2::ZERO {
            DVec2::new(1.0, 0.0)
        } else {
            p
        };
        // A first guess (the exact predicates below settle it). For the usual ranges one
        // addition brings it into [0, 2 pi), far more cheaply than `rem_euclid`.
        let angle = if fast {
            approx_atan2(p.y, p.x)
        } else {
            p.y.atan2(p.x)
        };
        let rel = angle - self.lo;
        let rel = if (0.0..TAU).contains(&rel) {
            rel
        } else if (-TAU..0.0).contains(&rel) {
            (rel + TAU).min(TAU.next_down())
        } else if (TAU..2.0 * TAU).contains(&rel) {
            rel - TAU
        } else {
            rel.rem_euclid(TAU)
        };
        let mut g = if self.near_uniform {
            let guess = (rel * self.gaps_per_radian) as i32;
            Ord::max(search_from(&self.ring_rel, rel, guess, true), 0) as usize
        } else {
            self.ring_rel
                .partition_point(|&r| r <= rel)
                .saturating_sub(1)
        };
        // The guess is at most one gap off (atan2 is accurate to an ulp or so, the
        // approximation to far less than a gap); settle it with the exact edge predicates.
        for _ in 0..4 {
            if cross(self.ring[g], p) < 0.0 {
                g = self.prev_gap(g);
            } else if cross(self.ring[self.next_gap(g)], p) >= 0.0 {
                g = self.next_gap(g);
            } else {
                break;
            }
        }
        if Some(g) == self.top && cross(self.ring[g], p) == 0.0 {
            g = self.prev_gap(g);
        }
        g
    }
}

/// The fan family's state along one ray.
#[derive(Clone, Debug)]
pub(crate) struct Fan<'g> {
    pub(crate) axis: &'g FanAxis,
    pub(crate) n: i32,
    pub(crate) p0: DVec2,
    pub(crate) d: DVec2,
    /// +1 counter-clockwise sweep, -1 clockwise, 0 no sweep (jump or constant).
    pub(crate) sense: i32,
    pub(crate) gap: usize,
    pub(crate) bin: i32,
    pub(crate) next: f64,
    /// For a line through the axis: the gap after the jump.
    pub(crate) jump_gap: usize,
}

impl<'g> Fan<'g> {
    /// State at local time `s0`; it may lag by one crossing within rounding of `s0`.
    pub fn new(axis: &'g FanAxis, ray: &LocalRay<f64>, s0: f64) -> Self {
        let p0 = axis.plane.project(DVec3::from_array(ray.foot));
        let d = axis.plane.project(DVec3::from_array(ray.dir));
        let mut fan = Fan {
            axis,
            n: axis.n,
            p0,
            d,
            sense: 0,
            gap: 0,
            bin: OUTSIDE,
            next: f64::INFINITY,
            jump_gap: 0,
        };
        if d == DVec2::ZERO {
            // Parallel to the axis: constant angle (0 on the axis itself).
            fan.gap = axis.classify(p0);
        } else {
            let c = diff_of_products(p0.x, d.y, p0.y, d.x);
            if c == 0.0 {
                // Through the axis: angle of -D before, of D after.
                let s_axis = -p0.dot(d) / d.dot(d);
                let after = axis.classify(d);
                if s0 < s_axis {
                    fan.gap = axis.classify(-d);
                    fan.jump_gap = after;
                    if axis.gap_bin[fan.gap] != axis.gap_bin[after] {
                        fan.next = s_axis;
                    }
                } else {
                    fan.gap = after;
                }
            } else {
                fan.sense = if c > 0.0 { 1 } else { -1 };
                fan.gap = axis.classify(p0 + d * s0);
                fan.find_next();
                if fan.start_is_off_sweep() {
                    // The start is within rounding of the edge the sweep begins at, on
                    // the wrong side of it (see the module docs): across it (the gap
                    // after it in the sweep's sense); the sweep then crosses the next.
                    fan.gap = fan.gap_across(fan.sweep_edge());
                    fan.find_next();
                }
            }
        }
        fan.bin = axis.gap_bin[fan.gap];
        fan
    }

    /// Ring index of the edge the sweep meets on leaving the current gap.
    #[inline(always)]
    fn sweep_edge(&self) -> usize {
        if self.sense > 0 {
            self.axis.next_gap(self.gap)
        } else {
            self.gap
        }
    }

    /// The gap beyond ring entry `e_idx` in the sweep's sense.
    #[inline(always)]
    fn gap_across(&self, e_idx: usize) -> usize {
        if self.sense > 0 {
            e_idx
        } else {
            self.axis.prev_gap(e_idx)
        }
    }

    /// Whether a sweep that crosses nothing more (`next` infinite) is in a gap the line
    /// never enters: the gap's edge behind the sweep lies past `D` (the sweep's end), and
    /// the edge ahead lies along `-D` (the sweep's start). Only a start classified within
    /// rounding of `-D` does this.
    fn start_is_off_sweep(&self) -> bool {
        if self.sense == 0 || self.next != f64::INFINITY {
            return false;
        }
        let ax = self.axis;
        let behind = if self.sense > 0 {
            self.gap
        } else {
            ax.next_gap(self.gap)
        };
        let past_end = self.sense as f64 * cross(ax.ring[behind], self.d) < 0.0;
        past_end && ax.ring[self.sweep_edge()].dot(self.d) < 0.0
    }

    /// Sets `next` to the time of the next bin-changing edge of the sweep, skipping
    /// non-boundary ring entries (which do not change the bin).
    #[inline(always)]
    fn find_next(&mut self) {
        let ax = self.axis;
        loop {
            let e_idx = self.sweep_edge();
            let e = ax.ring[e_idx];
            let ed = cross(e, self.d);
            let crossed = if self.sense > 0 { ed > 0.0 } else { ed < 0.0 };
            if !crossed {
                self.next = f64::INFINITY;
                return;
            }
            if !ax.changes[e_idx] {
                self.gap = self.gap_across(e_idx);
                continue;
            }
            self.next = -cross(e, self.p0) / ed;
            return;
        }
    }
}

impl Family for Fan<'_> {
    #[inline(always)]
    fn next(&self) -> f64 {
        self.next
    }

    #[inline(always)]
    fn advance(&mut self) {
        let ax = self.axis;
        if self.sense == 0 {
            self.gap = self.jump_gap;
            self.next = f64::INFINITY;
        } else {
            self.gap = if self.sense > 0 {
                ax.next_gap(self.gap)
            } else {
                ax.prev_gap(self.gap)
            };
            self.find_next();
        }
        self.bin = ax.gap_bin[self.gap];
    }

    fn refresh(&mut self) {
        // A jump (or no change at all) keeps its time.
        if self.sense != 0 {
            self.find_next();
        }
    }

    #[inline(always)]
    fn bin(&self) -> i32 {
        self.bin
    }

    #[inline(always)]
    fn bins(&self) -> i32 {
        self.n
    }
}

/// Per-lane scalar fan states, collected lane by lane (field by field, so that no whole
/// state is copied) and then loaded into [`FanLanes`]. Unset lanes are unused: never
/// advanced.
pub(crate) struct FanLanesBuilder<'g> {
    axis: &'g FanAxis,
    v: [[f64; MAX_LANES]; 9],
}

impl<'g> FanLanesBuilder<'g> {
    /// No lane set yet.
    pub fn new(axis: &'g FanAxis) -> Self {
        let mut v = [[0.0; MAX_LANES]; 9];
        v[4] = [f64::INFINITY; MAX_LANES];
        v[7] = [OUTSIDE as f64; MAX_LANES];
        FanLanesBuilder { axis, v }
    }

    /// Lane `i` takes the state `f`.
    #[inline(always)]
    pub fn set(&mut self, i: usize, f: &Fan<'g>) {
        let v = &mut self.v;
        v[0][i] = f.p0.x;
        v[1][i] = f.p0.y;
        v[2][i] = f.d.x;
        v[3][i] = f.d.y;
        v[4][i] = f.next;
        v[5][i] = f.sense as f64;
        v[6][i] = f.gap as f64;
        v[7][i] = f.bin as f64;
        v[8][i] = f.jump_gap as f64;
    }
}

impl FanAxis {
    /// `g + 1` cyclically, in lanes.
    #[inline(always)]
    fn next_gap_lanes<G: Lanes>(&self, g: G) -> G {
        let up = g + G::splat(1.0);
        G::select(up.eq(G::splat(self.ring.len() as f64)), G::splat(0.0), up)
    }

    /// `g - 1` cyclically, in lanes.
    #[inline(always)]
    fn prev_gap_lanes<G: Lanes>(&self, g: G) -> G {
        let len = G::splat(self.ring.len() as f64);
        G::select(g.eq(G::splat(0.0)), len - G::splat(1.0), g - G::splat(1.0))
    }

    /// Ring entry `g` (for `g` in `0..len`), in lanes.
    #[inline(always)]
    fn entry_lanes<G: Lanes>(&self, g: G) -> (G, G) {
        let at = g + G::splat(self.ring.len() as f64);
        (self.ring_x.at_lanes(at), self.ring_y.at_lanes(at))
    }

    /// [`FanAxis::classify`] of the directions `(x, y)` in the lanes of `live`, for rings
    /// that are `fast_angle` and `near_uniform`: the same gaps. Also returns the lanes
    /// whose first guess falls outside the ranges handled here (to be classified one by
    /// one).
    #[inline(always)]
    fn classify_lanes<G: Lanes>(&self, x: G, y: G, live: u32) -> (G, u32) {
        debug_assert!(self.fast_angle && self.near_uniform);
        let (zero, one) = (G::splat(0.0), G::splat(1.0));
        let origin = x.eq(zero) & y.eq(zero);
        let (x, y) = (G::select(origin, one, x), G::select(origin, zero, y));
        let rel = approx_atan2(y, x) - G::splat(self.lo);
        let tau = G::splat(TAU);
        let within = zero.le(rel) & rel.lt(tau);
        let below = (-tau).le(rel) & rel.lt(zero);
        let above = tau.le(rel) & rel.lt(tau + tau);
        let rel = G::select(
            below,
            (rel + tau).min(G::splat(TAU.next_down())),
            G::select(above, rel - tau, rel),
        );
        let odd = G::bits(!(within | below | above)) & live;
        let live = live & !odd;
        let guess = (rel * G::splat(self.gaps_per_radian)).floor();
        let mut g = search_from(&self.ring_rel, rel, guess.to_int(), G::mask(live))
            .to_real()
            .max(zero);
        // The exact edge predicates, as in the scalar loop: at most four moves.
        let cross_at = |g: G| {
            let (ex, ey) = self.entry_lanes(g);
            ex * y - ey * x
        };
        let mut moving = G::mask(live);
        for _ in 0..4 {
            let back = moving & cross_at(g).lt(zero);
            let next = self.next_gap_lanes(g);
            let forward = moving & !back & zero.le(cross_at(next));
            g = G::select(back, self.prev_gap_lanes(g), G::select(forward, next, g));
            moving = back | forward;
            if G::bits(moving) == 0 {
                break;
            }
        }
        if let Some(top) = self.top {
            let on_top = g.eq(G::splat(top as f64)) & cross_at(g).eq(zero);
            g = G::select(on_top, self.prev_gap_lanes(g), g);
        }
        (g, odd)
    }

    /// [`Fan::find_next`] in the lanes of `live` (all sweeping: `sense` is +1 or -1):
    /// returns the next crossing (`+inf` in the other lanes) and the gap (moved past the
    /// ring's extra entries).
    #[inline(always)]
    fn find_next_lanes<G: Lanes>(
        &self,
        mut gap: G,
        sense: G,
        p0: (G, G),
        d: (G, G),
        live: u32,
    ) -> (G, G) {
        let zero = G::splat(0.0);
        let inf = G::splat(f64::INFINITY);
        let ccw = zero.lt(sense);
        let mut next = inf;
        let mut pending = G::mask(live);
        loop {
            let e_idx = G::select(ccw, self.next_gap_lanes(gap), gap);
            let (ex, ey) = self.entry_lanes(e_idx);
            let ed = ex * d.1 - ey * d.0;
            let crossed = (ccw & zero.lt(ed)) | (!ccw & ed.lt(zero));
            let skip = if self.simple {
                zero.lt(zero)
            } else {
                let at = e_idx + G::splat(self.ring.len() as f64);
                crossed & self.changes_f.at_lanes(at).eq(zero)
            };
            let t = -(ex * p0.1 - ey * p0.0) / ed;
            next = G::select(pending & !skip, G::select(crossed, t, inf), next);
            pending = pending & skip;
            if G::bits(pending) == 0 {
                return (next, gap);
            }
            gap = G::select(
                pending,
                G::select(ccw, e_idx, self.prev_gap_lanes(e_idx)),
                gap,
            );
        }
    }
}

impl<'g> FanLanesBuilder<'g> {
    /// Every lane of `fr.live` takes the state [`Fan::new`] gives at the lane's start
    /// (`fr`: the lanes' prepared walks), brought to the start as the scalar walker's
    /// `start` does: computed in lanes of `G` with the same operations where the ring
    /// allows it (a fast, near-uniform ring; a line that sweeps or is parallel to the
    /// axis), by the scalar family itself elsewhere.
    pub fn start_lanes<G: Lanes>(&mut self, fr: &Frames) {
        let axis = self.axis;
        let zero = G::splat(0.0);
        let one = G::splat(1.0);
        let in_lanes = axis.fast_angle && axis.near_uniform;
        for o in (0..fr.count).step_by(G::WIDTH) {
            let live = (fr.live >> o) & ((1u32 << G::WIDTH) - 1);
            if live == 0 {
                continue;
            }
            let mut one_by_one = live;
            if in_lanes {
                let at = |x: &[f64; MAX_LANES]| G::load(&x[o..]);
                let (a, b) = match axis.plane {
                    FanPlane::Xy => (0, 1),
                    FanPlane::Xz => (0, 2),
                };
                let p0 = (at(&fr.walk.local.foot[a]), at(&fr.walk.local.foot[b]));
                let d = (at(&fr.walk.local.dir[a]), at(&fr.walk.local.dir[b]));
                let s0 = at(&fr.walk.s_start);
                let c = diff_of_products(p0.0, d.1, p0.1, d.0);
                // Parallel to the axis: a constant angle, that of `p0`. Through the axis:
                // one by one.
                let parallel = d.0.eq(zero) & d.1.eq(zero);
                let through = !parallel & c.eq(zero);
                let sense = G::select(parallel, zero, G::select(zero.lt(c), one, -one));
                let start = (
                    G::select(parallel, p0.0, p0.0 + d.0 * s0),
                    G::select(parallel, p0.1, p0.1 + d.1 * s0),
                );
                let in_lanes = live & !G::bits(through);
                let (gap, odd) = axis.classify_lanes(start.0, start.1, in_lanes);
                let in_lanes = in_lanes & !odd;
                let sweeps = in_lanes & !G::bits(parallel);
                let (next, gap) = axis.find_next_lanes(gap, sense, p0, d, sweeps);
                // Starts off their sweep (`Fan::start_is_off_sweep`): one by one.
                let off_sweep = {
                    let ccw = zero.lt(sense);
                    let behind = G::select(ccw, gap, axis.next_gap_lanes(gap));
                    let ahead = G::select(ccw, axis.next_gap_lanes(gap), gap);
                    let (bx, by) = axis.entry_lanes(behind);
                    let (ax_, ay) = axis.entry_lanes(ahead);
                    let past_end = (sense * (bx * d.1 - by * d.0)).lt(zero);
                    let against = (ax_ * d.0 + ay * d.1).lt(zero);
                    G::bits(next.eq(G::splat(f64::INFINITY)) & past_end & against) & sweeps
                };
                let in_lanes = in_lanes & !off_sweep;
                let sweeps = sweeps & !off_sweep;
                let bin = axis
                    .gap_bin_f
                    .at_lanes(gap + G::splat(axis.ring.len() as f64));
                // The scalar walker's `start`: crossings within the tolerance of the start.
                let fields = [p0.0, p0.1, d.0, d.1, next, sense, gap, bin, zero];
                let mut lanes = FanLanes::<G>::from_fields(axis, fields);
                lanes.settle(s0 + at(&fr.walk.tol), G::mask(sweeps));
                let m = G::mask(in_lanes);
                for (field, x) in self.v.iter_mut().zip(lanes.fields()) {
                    x.store_where(m, &mut field[o..]);
                }
                one_by_one &= !in_lanes;
            }
            for j in lanes_of(one_by_one) {
                let (i, s_start) = (o + j, fr.walk.s_start[o + j]);
                let mut fan = Fan::new(axis, &fr.local(i), s_start);
                fan.settle(s_start + fr.walk.tol[i], &mut 0);
                self.set(i, &fan);
            }
        }
    }
}

/// Packets of at most this many lanes step fans without extra ring entries with the lazy
/// look-ahead ([`FanLanes::step_ahead`]). Measured on the seed benchmark (256^2 x 64^3,
/// one thread, against stepping without it): f64x4 0.92, f32x8 0.955, f64x8 0.91 of the
/// time, but f32x16 1.06: with sixteen lanes some stale lane crosses again in nearly every
/// step, so the look-ahead saves no work and costs registers.
const LAZY_LANES: usize = 8;

/// The fan family for the lanes of a packet, with the scalar family's arithmetic (so
/// double-precision lanes reproduce it bit for bit). Gaps, senses and bins are whole
/// numbers in lanes; ring entries are gathered per lane. Rings with extra entries skip
/// them in lanes too, one masked pass per entry.
///
/// A lane's gap is not taken modulo the ring length as it sweeps: a line crosses each
/// ring entry at most once, so from a start in `0..len` it stays in `-len..2 * len`,
/// where the three-turn tables of [`FanAxis`] hold it. Only the bin is wrapped.
pub(crate) struct FanLanes<'g, L> {
    axis: &'g FanAxis,
    len: L,
    p0x: L,
    p0y: L,
    dx: L,
    dy: L,
    /// +1, -1 or 0 per lane.
    sense: L,
    /// Offset from a lane's gap to the table entry of the next edge it sweeps to: `len`
    /// plus 1 counter-clockwise (the gap's upper edge), `len` clockwise (its lower one).
    edge_base: L,
    gap: L,
    bin: L,
    jump_gap: L,
    next: L,
    /// Rings without extra entries in packets of at most `LAZY_LANES` lanes only (unused,
    /// and so dropped by the compiler, in wider ones): the crossing after `next` (the next
    /// edge's neighbour in the sweep), computed lazily: valid except in the lanes of `stale`
    /// (bits), which crossed since it was last computed. A step brings `after` up to date
    /// only when a stale lane crosses again, for all stale lanes at once, so lanes that
    /// cross the fan in different steps share that work.
    after: L,
    stale: u32,
}

impl<'g, L: Lanes> FanLanes<'g, L> {
    /// Lanes from the per-lane scalar states collected in `b`.
    pub fn new(b: &FanLanesBuilder<'g>) -> Self {
        Self::from_fields(b.axis, std::array::from_fn(|k| L::load(&b.v[k])))
    }

    /// Lanes from the fields of [`FanLanesBuilder`] (`p0x, p0y, dx, dy, next, sense, gap,
    /// bin, jump_gap`).
    #[inline(always)]
    fn from_fields(axis: &'g FanAxis, v: [L; 9]) -> Self {
        let [p0x, p0y, dx, dy, next, sense, gap, bin, jump_gap] = v;
        let len = L::splat(axis.ring.len() as f64);
        let ccw = L::splat(0.0).lt(sense);
        let mut lanes = FanLanes {
            axis,
            len,
            p0x,
            p0y,
            dx,
            dy,
            next,
            sense,
            edge_base: L::select(ccw, len + L::splat(1.0), len),
            gap,
            bin,
            jump_gap,
            after: L::splat(f64::INFINITY),
            stale: 0,
        };
        if axis.simple && L::WIDTH <= LAZY_LANES {
            let every = L::all_lanes();
            lanes.after = lanes.crossing(lanes.gap + lanes.sense, every, lanes.after);
        }
        lanes
    }

    /// The time at which each lane of `mask` crosses the edge it meets on leaving gap `g`
    /// (`+inf` if it never does); `old` in the other lanes.
    #[inline(always)]
    fn crossing(&self, g: L, mask: L, old: L) -> L {
        let zero = L::splat(0.0);
        let e_idx = g + self.edge_base;
        let ex = self.axis.ring_x.at_lanes(e_idx);
        let ey = self.axis.ring_y.at_lanes(e_idx);
        let ed = ex * self.dy - ey * self.dx;
        let crossed = (zero.lt(self.sense) & zero.lt(ed)) | (self.sense.lt(zero) & ed.lt(zero));
        let t = -(ex * self.p0y - ey * self.p0x) / ed;
        L::select(mask, L::select(crossed, t, L::splat(f64::INFINITY)), old)
    }

    /// The bins of the lanes of `mask`, whose gaps have moved.
    #[inline(always)]
    fn moved(&mut self, mask: L) {
        self.check_gaps(mask);
        self.bin = if self.axis.bin_is_gap {
            self.wrap(self.gap)
        } else {
            L::select(
                mask,
                self.axis.gap_bin_f.at_lanes(self.gap + self.len),
                self.bin,
            )
        };
    }

    /// Checks (in debug builds) that the gaps of the lanes of `mask` lie where the
    /// three-turn tables hold them.
    #[inline(always)]
    fn check_gaps(&self, mask: L) {
        debug_assert_eq!(
            L::bits(mask & (self.gap.lt(-self.len) | !self.gap.lt(self.len + self.len))),
            0,
            "a lane's gap left the three-turn tables"
        );
    }

    /// [`FanLanes::step`] for rings without extra entries, with the lazy look-ahead
    /// (`after`): the same states.
    #[inline(always)]
    fn step_ahead(&mut self, mask: L, bits: u32) {
        if bits & self.stale != 0 {
            let stale = L::mask(self.stale);
            self.after = self.crossing(self.gap + self.sense, stale, self.after);
            self.stale = 0;
        }
        let sweeping = !self.sense.eq(L::splat(0.0));
        let stepped = L::select(sweeping, self.gap + self.sense, self.jump_gap);
        self.gap = L::select(mask, stepped, self.gap);
        let next = L::select(sweeping, self.after, L::splat(f64::INFINITY));
        self.next = L::select(mask, next, self.next);
        self.stale |= bits & L::bits(sweeping);
        self.moved(mask);
    }

    /// The fields of [`FanLanesBuilder`], as [`FanLanes::from_fields`] takes them.
    #[inline(always)]
    fn fields(&self) -> [L; 9] {
        [
            self.p0x,
            self.p0y,
            self.dx,
            self.dy,
            self.next,
            self.sense,
            self.gap,
            self.bin,
            self.jump_gap,
        ]
    }

    /// `g` taken modulo the ring length, for `g` in `-len..2 * len`.
    #[inline(always)]
    fn wrap(&self, g: L) -> L {
        let g = L::select(g.lt(L::splat(0.0)), g + self.len, g);
        L::select(g.lt(self.len), g, g - self.len)
    }

    /// The scalar family's step in every lane of `mask`: lanes that sweep move one gap and
    /// find their next bin-changing edge, skipping the ring's extra entries (all lanes
    /// together, one pass per entry skipped); lanes through the axis take their jump.
    #[inline(always)]
    fn step(&mut self, mask: L) {
        let zero = L::splat(0.0);
        let inf = L::splat(f64::INFINITY);
        let sweeping = !self.sense.eq(zero);
        let ccw = zero.lt(self.sense);
        let cw = self.sense.lt(zero);
        let stepped = L::select(sweeping, self.gap + self.sense, self.jump_gap);
        self.gap = L::select(mask, stepped, self.gap);
        self.next = L::select(mask & !sweeping, inf, self.next);
        let mut todo = mask & sweeping;
        loop {
            let e_idx = self.gap + self.edge_base;
            let ex = self.axis.ring_x.at_lanes(e_idx);
            let ey = self.axis.ring_y.at_lanes(e_idx);
            let ed = ex * self.dy - ey * self.dx;
            let crossed = (ccw & zero.lt(ed)) | (cw & ed.lt(zero));
            let skip = if self.axis.simple {
                zero.lt(zero)
            } else {
                todo & crossed & self.axis.changes_f.at_lanes(e_idx).eq(zero)
            };
            let t = -(ex * self.p0y - ey * self.p0x) / ed;
            let crossing = L::select(crossed, t, inf);
            self.next = L::select(todo & !skip, crossing, self.next);
            if self.axis.simple || L::bits(skip) == 0 {
                break;
            }
            self.gap = L::select(skip, self.gap + self.sense, self.gap);
            todo = skip;
        }
        self.moved(mask);
    }
}

impl<'g, L: Lanes> LaneFamily<L> for FanLanes<'g, L> {
    type Scalar = Fan<'g>;

    fn lane(&self, i: usize) -> Fan<'g> {
        Fan {
            axis: self.axis,
            n: self.axis.n,
            p0: DVec2::new(self.p0x.lane(i), self.p0y.lane(i)),
            d: DVec2::new(self.dx.lane(i), self.dy.lane(i)),
            sense: self.sense.lane(i) as i32,
            gap: (self.gap.lane(i) as i64).rem_euclid(self.axis.ring.len() as i64) as usize,
            bin: self.bin.lane(i) as i32,
            next: self.next.lane(i),
            jump_gap: self.jump_gap.lane(i) as usize,
        }
    }

    #[inline(always)]
    fn next(&self) -> L {
        self.next
    }

    #[inline(always)]
    fn advance(&mut self, mask: L, bits: u32) {
        if self.axis.simple && L::WIDTH <= LAZY_LANES {
            self.step_ahead(mask, bits);
        } else {
            self.step(mask);
        }
    }

    #[inline(always)]
    fn bins(&self) -> L {
        self.bin
    }

    #[inline(always)]
    fn count(&self) -> f64 {
        self.axis.n as f64
    }

    fn always_inside(&self) -> bool {
        self.axis.top.is_none()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Axis;

    /// A deterministic sequence of points spread over the plane (a simple LCG).
    fn points(n: usize) -> Vec<DVec2> {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        (0..n).map(|_| DVec2::new(next(), next())).collect()
    }

    #[test]
    fn fast_and_exact_classification_agree() {
        let uniform: Vec<f64> = (0..=64).map(|k| TAU * k as f64 / 64.0).collect();
        let sector = [0.3, 0.5, 1.0, 2.5, 2.6];
        for edges in [&uniform[..], &sector[..]] {
            let axis = FanAxis::new(FanPlane::Xy, edges, Axis::Azimuthal).expect("valid");
            assert!(axis.fast_angle);
            let mut probes = points(20_000);
            // Points on every ring entry and a hair to either side.
            for e in &axis.ring {
                let normal = DVec2::new(-e.y, e.x);
                for off in [0.0, 1e-12, -1e-12, 1e-9, -1e-9] {
                    probes.push(*e + normal * off);
                    probes.push((*e + normal * off) * 1e-3);
                }
            }
            for p in probes {
                assert_eq!(
                    axis.classify_with(p, true),
                    axis.classify_with(p, false),
                    "p {p:?}"
                );
            }
        }
    }
}
