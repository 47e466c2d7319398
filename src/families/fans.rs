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
//! sweep's half-turn and moves the start across the edge.
//!
//! The edges are read from the axis' ring ([`FanAxis`]): unit vectors in counter-clockwise
//! order, with extra non-boundary entries so that no gap exceeds pi/2. One state, [`Fan`],
//! serves the scalar walker (`f64`) and the packet kernels (lanes), its arithmetic written
//! once, so `f64` lanes compute the scalar walker's crossings bit for bit.

use super::{Family, LaneFamily};
use crate::frame::LocalRay;
use crate::frame::lanes::Frames;
use crate::grid::edges::search_from;
use crate::grid::fan_axis::{FanAxis, FanPlane, OUTSIDE};
use crate::grid::{BoundaryTie, LYING_TOLERANCE};
use crate::lanewise::lanewise;
use crate::simd::angle::approx_atan2;
use crate::simd::exact::diff_of_products;
use crate::simd::{Int, Lanes, Real};
use std::borrow::Borrow;
use std::f64::consts::TAU;

/// Packets of at most this many lanes step fans without extra ring entries with the lazy
/// look-ahead ([`Fan::step_ahead`]); with sixteen lanes some stale lane crosses again in
/// nearly every step, so that it saves no work and costs registers
/// (docs/performance-notes.md).
const LAZY_LANES: usize = 8;

impl FanAxis {
    /// Ring gap (in `0..len`) of the direction `(x, y)` in the lanes of `live` (others
    /// unspecified): half-open, a direction on an edge belongs to the gap counter-clockwise
    /// of it, except on a sector's top edge, which closes the last bin. The zero vector has
    /// angle 0.
    #[inline(always)]
    pub fn classify<R: Real>(&self, x: R, y: R, live: R::Mask) -> R::Int {
        self.classify_with(x, y, live, self.fast_angle)
    }

    /// [`FanAxis::classify`], with the first guess from [`approx_atan2`] (`fast`, for
    /// rings whose gaps allow it) or from `atan2`: the same result either way.
    #[inline(always)]
    fn classify_with<R: Real>(&self, x: R, y: R, live: R::Mask, fast: bool) -> R::Int {
        let (zero, one) = (R::splat(0.0), R::splat(1.0));
        let origin = x.eq(zero) & y.eq(zero);
        let (x, y) = (R::select(origin, one, x), R::select(origin, zero, y));
        // A first guess (the exact predicates below settle it), brought into [0, 2 pi) by
        // one addition for the usual ranges, far more cheaply than a remainder.
        let angle = if fast {
            approx_atan2(y, x)
        } else {
            y.per_lane2(x, f64::atan2)
        };
        let rel = angle - R::splat(self.lo);
        let tau = R::splat(TAU);
        let within = zero.le(rel) & rel.lt(tau);
        let below = (-tau).le(rel) & rel.lt(zero);
        let above = tau.le(rel) & rel.lt(tau + tau);
        let mut rel = R::select(
            below,
            (rel + tau).min(R::splat(TAU.next_down())),
            R::select(above, rel - tau, rel),
        );
        let far = live & !(within | below | above);
        if R::any(far) {
            rel = R::select(far, rel.per_lane(|r| r.rem_euclid(TAU)), rel);
        }
        let guess = if self.near_uniform {
            let near = (rel * R::splat(self.gaps_per_radian)).floor().to_int();
            search_from(&self.ring_rel, rel, near, live)
        } else {
            R::search(&self.ring_rel, rel, live)
        };
        let mut g = guess.at_least(R::Int::splat(0));
        // The guess is at most one gap off (atan2 is accurate to an ulp or so, the
        // approximation to far less than a gap); settle it with the exact edge predicates.
        let cross_at = |g: R::Int| {
            let (ex, ey) = self.entry(g);
            ex * y - ey * x
        };
        let mut moving = live;
        for _ in 0..4 {
            let back = moving & cross_at(g).lt(zero);
            let next = self.next_gap(g);
            let forward = moving & !back & zero.le(cross_at(next));
            g = R::Int::select(back, self.prev_gap(g), R::Int::select(forward, next, g));
            moving = back | forward;
            if !R::any(moving) {
                break;
            }
        }
        if let Some(top) = self.top {
            let on_top = g.eq(R::Int::splat(top)) & cross_at(g).eq(zero);
            g = R::Int::select(on_top, self.prev_gap(g), g);
        }
        g
    }

    /// [`FanAxis::classify`] of a direction along which the line lies in the fan's
    /// boundaries (a line through the axis, or the foot of a line parallel to it): where
    /// it lies in a bin-changing edge (exactly in a coordinate half-plane, within
    /// [`LYING_TOLERANCE`] of the others), the grid's [`BoundaryTie`] picks the gap on one
    /// side of the edge. The range's lowest edge opens the first bin, and a sector's top
    /// edge closes the last, under either rule.
    #[inline(always)]
    pub fn classify_lying<R: Real>(&self, x: R, y: R, live: R::Mask) -> R::Int {
        let g = self.classify(x, y, live);
        self.tie(x, y, g)
    }

    /// The gap of a direction `(x, y)` along which a line lies in the fan's boundaries,
    /// from its gap `g` by [`FanAxis::classify`]: [`FanAxis::classify_lying`]'s rule. Out of
    /// line: lying lines are rare, and the walkers' set-up stays small.
    #[inline(never)]
    fn tie<R: Real>(&self, x: R, y: R, g: R::Int) -> R::Int {
        let (lower, upper) = self.lying_on(x, y, g);
        let one = R::Int::splat(1);
        let next = g + one;
        let changes = |e: R::Int| self.changes.at(e + R::Int::splat(self.len)).eq(one);
        let top = R::Int::splat(self.top.unwrap_or(-1));
        let (up, down) = match self.tie {
            // Up across an upper edge the direction lies in, unless it is a sector's top;
            // down to the last bin from within the tolerance above a sector's top.
            BoundaryTie::Above => (upper & changes(next) & !next.eq(top), lower & g.eq(top)),
            // Down across a lower edge it lies in, unless it is the range's lowest; up to
            // the first bin from within the tolerance below the lowest edge.
            BoundaryTie::Below => (
                upper & next.eq(R::Int::splat(self.len)),
                lower & changes(g) & !g.eq(R::Int::splat(0)),
            ),
        };
        R::Int::select(
            up,
            self.next_gap(g),
            R::Int::select(down, self.prev_gap(g), g),
        )
    }

    /// Whether the direction `(x, y)`, in ring gap `g`, lies in the gap's lower edge
    /// (exactly, or within its slack) and, if not, whether it lies within the slack below
    /// its upper edge.
    #[inline(always)]
    fn lying_on<R: Real>(&self, x: R, y: R, g: R::Int) -> (R::Mask, R::Mask) {
        let size = x.abs().max(y.abs());
        let on = |e: R::Int| {
            let (ex, ey) = self.entry(e);
            let slack = self.slack.at(e + R::Int::splat(self.len));
            (ex * y - ey * x).abs().le(slack * size)
        };
        let lower = on(g);
        (lower, !lower & on(g + R::Int::splat(1)))
    }

    /// Whether the direction `(x, y)` lies within the slack of an edge that is not a
    /// coordinate half-plane and changes the bin: a line along it passing within
    /// [`LYING_TOLERANCE`] of the axis lies in that edge's half-plane.
    #[inline(never)]
    fn lies_near_edge<R: Real>(&self, x: R, y: R, live: R::Mask) -> R::Mask {
        let g = self.classify(x, y, live);
        let (lower, upper) = self.lying_on(x, y, g);
        let len = R::Int::splat(self.len);
        let one = R::Int::splat(1);
        let inexact = R::splat(0.0).lt(self.slack.at(g + len));
        let changes = |e: R::Int| self.changes.at(e + len).eq(one);
        (lower & inexact & changes(g)) | (upper & changes(g + one))
    }

    /// Ring entry `g`'s unit vector, for any `g` in `-len..2 * len`.
    #[inline(always)]
    fn entry<I: Int>(&self, g: I) -> (I::Real, I::Real) {
        let at = g + I::splat(self.len);
        self.ring.pair_at(at)
    }

    /// `g + 1` cyclically, for `g` in `0..len`.
    #[inline(always)]
    fn next_gap<I: Int>(&self, g: I) -> I {
        let up = g + I::splat(1);
        I::select(up.eq(I::splat(self.len)), I::splat(0), up)
    }

    /// `g - 1` cyclically, for `g` in `0..len`.
    #[inline(always)]
    fn prev_gap<I: Int>(&self, g: I) -> I {
        I::select(g.eq(I::splat(0)), I::splat(self.len - 1), g - I::splat(1))
    }

    /// The bin of ring gap `g`, for any `g` in `-len..2 * len`.
    #[inline(always)]
    fn bin_of<I: Int>(&self, g: I) -> I {
        if self.bin_is_gap {
            // `g` taken modulo the ring length: two selects instead of a lookup.
            let len = I::splat(self.len);
            let g = I::select(g.lt(I::splat(0)), g + len, g);
            I::select(g.lt(len), g, g - len)
        } else {
            self.gap_bin.at(g + I::splat(self.len))
        }
    }
}

/// The line's foot and direction projected onto a fan's plane: fixed for the ray.
#[derive(Clone, Copy, Debug)]
pub(crate) struct FanLine<T> {
    p0x: T,
    p0y: T,
    dx: T,
    dy: T,
}

lanewise! {
    impl FanLine<T> => FanLine<U> {
        p0x: number, p0y: number, dx: number, dy: number,
    }
}

impl<R: Real> FanLine<R> {
    /// `ray` projected onto the plane of `axis`.
    #[inline(always)]
    pub fn of(axis: &FanAxis, ray: &LocalRay<R>) -> Self {
        let (a, b) = match axis.plane {
            FanPlane::Xy => (0, 1),
            FanPlane::Xz => (0, 2),
        };
        FanLine {
            p0x: ray.foot[a],
            p0y: ray.foot[b],
            dx: ray.dir[a],
            dy: ray.dir[b],
        }
    }
}

/// The fan family's state along a ray (numbers `T = f64`, indices `I = i32`, masks
/// `M = bool`), along the rays of a packet's lanes (all three the lane type), or as
/// per-lane columns while a packet is set up ([`Column`](crate::frame::lanes::Column)s, masks as `u32` bits).
///
/// The line `Q` is held by value, or by reference where the scalar walker keeps it in
/// memory (`walk.rs`).
///
/// The ring gap is not taken modulo the ring length as the line sweeps: from a start in
/// `0..len` it stays in `-len..2 * len`, where the three-turn tables of [`FanAxis`] hold
/// it. Only the bin is wrapped.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Fan<'g, T, I = i32, M = bool, Q = FanLine<T>> {
    axis: &'g FanAxis,
    /// The line's foot and direction projected onto the fan's plane.
    line: Q,
    /// +1 counter-clockwise sweep, -1 clockwise, 0 no sweep (jump or constant).
    sense: I,
    gap: I,
    bin: I,
    /// For a line through the axis: the gap after the jump.
    jump_gap: I,
    /// Local time of the next bin-changing crossing, `+inf` if none.
    next: T,
    /// Lanes only, rings without extra entries in packets of at most `LAZY_LANES` lanes
    /// ([`Fan::step_ahead`]): the crossing after `next`, computed lazily: valid except in
    /// the lanes of `stale`, which crossed since it was last computed.
    after: T,
    stale: M,
}

lanewise! {
    impl Fan<'g, T, I, M> => Fan<'g, U, J, N> {
        axis: copy, line: nest, sense: index, gap: index, bin: index, jump_gap: index,
        next: number, after: number, stale: mask,
    }
}

impl<'g, R: Real, Q: Borrow<FanLine<R>>> Fan<'g, R, R::Int, R::Mask, Q> {
    /// State at local time `s0` in the lanes of `live`; it may lag by one crossing within
    /// rounding of `s0`.
    #[inline(always)]
    pub fn new(axis: &'g FanAxis, line: Q, s0: R, live: R::Mask) -> Self {
        let (zero, inf) = (R::splat(0.0), R::splat(f64::INFINITY));
        let FanLine { p0x, p0y, dx, dy } = *line.borrow();
        // Parallel to the axis: a constant angle, that of `p0` (0 on the axis itself).
        let parallel = dx.eq(zero) & dy.eq(zero);
        let c = diff_of_products(p0x, dy, p0y, dx);
        let mut through = !parallel & c.eq(zero);
        // A line within the tolerance of the axis along an edge that is not a coordinate
        // half-plane lies in that edge's half-plane: it goes through the axis.
        let reach = R::splat(LYING_TOLERANCE) * dx.abs().max(dy.abs());
        let near = live & !parallel & !through & c.abs().le(reach);
        if R::any(near) {
            let along = axis.lies_near_edge(dx, dy, near) | axis.lies_near_edge(-dx, -dy, near);
            through = through | (near & along);
        }
        let sweeps = !parallel & !through;
        let one = R::Int::splat(1);
        let sense = R::Int::select(
            sweeps,
            R::Int::select(zero.lt(c), one, -one),
            R::Int::splat(0),
        );
        let start = (
            R::select(parallel, p0x, p0x + dx * s0),
            R::select(parallel, p0y, p0y + dy * s0),
        );
        let mut gap = axis.classify(start.0, start.1, live & !through);
        if R::any(live & parallel) {
            // A line parallel to the axis lies in a half-plane where its foot is on an edge.
            gap = R::Int::select(parallel, axis.tie(p0x, p0y, gap), gap);
        }
        let mut fan = Fan {
            axis,
            line,
            sense,
            gap,
            bin: R::Int::splat(OUTSIDE),
            jump_gap: R::Int::splat(0),
            next: inf,
            after: inf,
            stale: !R::all_lanes(),
        };
        if R::any(live & through) {
            // Through the axis: the angle of -D before, of D after.
            let through = live & through;
            let s_axis = -(p0x * dx + p0y * dy) / (dx * dx + dy * dy);
            let after = axis.classify_lying(dx, dy, through);
            let before = axis.classify_lying(-dx, -dy, through);
            let first = through & s0.lt(s_axis);
            fan.gap = R::Int::select(through, R::Int::select(first, before, after), fan.gap);
            fan.jump_gap = R::Int::select(first, after, fan.jump_gap);
            let jumps = first & !axis.bin_of(before).eq(axis.bin_of(after));
            fan.next = R::select(jumps, s_axis, fan.next);
        }
        let sweeps = live & sweeps;
        fan.find_next(sweeps);
        // A start within rounding of the edge the sweep begins at, on the wrong side of it
        // (see the module docs), crosses nothing more though its gap lies outside the
        // sweep: its edge behind the sweep lies past `D` (the sweep's end), and the edge
        // ahead lies along `-D` (the sweep's start). It starts across that edge; the sweep
        // then crosses the next.
        let stuck = sweeps & fan.next.eq(inf);
        if R::any(stuck) {
            let ccw = R::Int::splat(0).lt(sense);
            let behind = fan.gap + R::Int::select(ccw, R::Int::splat(0), one);
            let ahead = fan.gap + R::Int::select(ccw, one, R::Int::splat(0));
            let (bx, by) = axis.entry(behind);
            let (ax, ay) = axis.entry(ahead);
            let past_end = (sense.to_real() * (bx * dy - by * dx)).lt(zero);
            let against = (ax * dx + ay * dy).lt(zero);
            let off_sweep = stuck & past_end & against;
            fan.gap = R::Int::select(off_sweep, fan.gap + sense, fan.gap);
            fan.find_next(off_sweep);
        }
        fan.bin = axis.bin_of(fan.gap);
        if fan.looks_ahead() {
            fan.after = fan.crossing(fan.gap + fan.sense);
        }
        fan
    }

    /// Whether the state keeps the lazy look-ahead of [`Fan::step_ahead`].
    #[inline(always)]
    fn looks_ahead(&self) -> bool {
        R::WIDTH > 1 && R::WIDTH <= LAZY_LANES && self.axis.simple
    }

    /// The time at which the line crosses the edge it meets on leaving gap `g` (`+inf` if
    /// it never does; rings without extra entries).
    #[inline(always)]
    fn crossing(&self, g: R::Int) -> R {
        let (ex, ey) = self.edge(g);
        let l = self.line.borrow();
        let ed = ex * l.dy - ey * l.dx;
        let t = -(ex * l.p0y - ey * l.p0x) / ed;
        R::select(self.crossed(ed), t, R::splat(f64::INFINITY))
    }

    /// Whether an edge with `e x D = ed` lies ahead in the sweep.
    #[inline(always)]
    fn crossed(&self, ed: R) -> R::Mask {
        let (zero, none) = (R::splat(0.0), R::Int::splat(0));
        let (ccw, cw) = (none.lt(self.sense), self.sense.lt(none));
        if R::all(ccw) {
            return zero.lt(ed);
        }
        if R::all(cw) {
            return ed.lt(zero);
        }
        (ccw & zero.lt(ed)) | (cw & ed.lt(zero))
    }

    /// Offset from the gap to the table entry of the edge the sweep meets on leaving it:
    /// `len` plus 1 counter-clockwise (the gap's upper edge), `len` clockwise.
    #[inline(always)]
    fn edge_base(&self) -> R::Int {
        let len = R::Int::splat(self.axis.len);
        R::Int::select(R::Int::splat(0).lt(self.sense), len + R::Int::splat(1), len)
    }

    /// The unit vector of the edge the sweep meets on leaving gap `g`.
    #[inline(always)]
    fn edge(&self, g: R::Int) -> (R, R) {
        let e = g + self.edge_base();
        self.axis.ring.pair_at(e)
    }

    /// Sets `next`, in the lanes of `todo` (all sweeping), to the time of the next
    /// bin-changing edge of the sweep, moving the gap past the ring's extra entries (all
    /// lanes together, one pass per entry skipped).
    #[inline(always)]
    fn find_next(&mut self, mut todo: R::Mask) {
        if !R::any(todo) {
            return;
        }
        let inf = R::splat(f64::INFINITY);
        loop {
            let e = self.gap + self.edge_base();
            let (ex, ey) = self.axis.ring.pair_at(e);
            let l = self.line.borrow();
            let ed = ex * l.dy - ey * l.dx;
            let crossed = self.crossed(ed);
            let t = -(ex * l.p0y - ey * l.p0x) / ed;
            if self.axis.simple {
                self.next = R::select(todo, R::select(crossed, t, inf), self.next);
                return;
            }
            let skip = todo & crossed & self.axis.changes.at(e).eq(R::Int::splat(0));
            self.next = R::select(todo & !skip, R::select(crossed, t, inf), self.next);
            if !R::any(skip) {
                return;
            }
            self.gap = R::Int::select(skip, self.gap + self.sense, self.gap);
            todo = skip;
        }
    }

    /// Crosses the next edge where `mask` holds: lanes that sweep move one gap and find
    /// their next bin-changing edge; lanes through the axis take their jump.
    #[inline(always)]
    fn advance_where(&mut self, mask: R::Mask) {
        if self.looks_ahead() {
            return self.step_ahead(mask);
        }
        let sweeping = !self.sense.eq(R::Int::splat(0));
        if R::all(sweeping) {
            // Every lane sweeps (in one ray, a branch the processor predicts).
            self.gap = R::Int::select(mask, self.gap + self.sense, self.gap);
            self.find_next(mask);
        } else {
            let stepped = R::Int::select(sweeping, self.gap + self.sense, self.jump_gap);
            self.gap = R::Int::select(mask, stepped, self.gap);
            self.next = R::select(mask & !sweeping, R::splat(f64::INFINITY), self.next);
            self.find_next(mask & sweeping);
        }
        self.bin = R::Int::select(mask, self.axis.bin_of(self.gap), self.bin);
    }

    /// [`Fan::advance_where`] with the lazy look-ahead (lanes only; rings without extra
    /// entries): the crossing after the next is brought up to date only when a stale lane
    /// crosses again, for all stale lanes at once, so that lanes crossing the fan in
    /// different steps share that work. The same states.
    #[inline(always)]
    fn step_ahead(&mut self, mask: R::Mask) {
        if R::any(mask & self.stale) {
            let fresh = self.crossing(self.gap + self.sense);
            self.after = R::select(self.stale, fresh, self.after);
            self.stale = !R::all_lanes();
        }
        let sweeping = !self.sense.eq(R::Int::splat(0));
        let stepped = R::Int::select(sweeping, self.gap + self.sense, self.jump_gap);
        self.gap = R::Int::select(mask, stepped, self.gap);
        let next = R::select(sweeping, self.after, R::splat(f64::INFINITY));
        self.next = R::select(mask, next, self.next);
        self.stale = self.stale | (mask & sweeping);
        self.bin = R::Int::select(mask, self.axis.bin_of(self.gap), self.bin);
    }
}

impl<'g, L: Lanes> Fan<'g, L, L::Int, L> {
    /// Every live lane of `fr` takes the state [`Fan::new`] gives at its start, brought to
    /// the start as the scalar walker's `start` does: computed in lanes of `G`, so that
    /// each lane's state is the scalar walker's own.
    pub fn start<G: Lanes>(axis: &'g FanAxis, fr: &Frames) -> Self {
        let inf = f64::INFINITY;
        let unset: Fan<f64> = Fan {
            axis,
            line: FanLine {
                p0x: 0.0,
                p0y: 0.0,
                dx: 0.0,
                dy: 0.0,
            },
            sense: 0,
            gap: 0,
            bin: OUTSIDE,
            jump_gap: 0,
            next: inf,
            after: inf,
            stale: false,
        };
        let mut fan: Self = super::start::<_, _, G, L>(&unset, fr, |walk, m| {
            Fan::new(axis, FanLine::of(axis, &walk.local), walk.s_start, m)
        });
        fan.stale = !L::all_lanes();
        if fan.looks_ahead() {
            fan.after = fan.crossing(fan.gap + fan.sense);
        }
        fan
    }
}

impl<Q: Borrow<FanLine<f64>>> Family for Fan<'_, f64, i32, bool, Q> {
    #[inline(always)]
    fn next(&self) -> f64 {
        self.next
    }

    #[inline(always)]
    fn advance(&mut self) {
        self.advance_where(true);
    }

    fn refresh(&mut self) {
        // A jump (or no change at all) keeps its time.
        self.find_next(self.sense != 0);
    }

    #[inline(always)]
    fn bin(&self) -> i32 {
        self.bin
    }

    #[inline(always)]
    fn bins(&self) -> i32 {
        self.axis.n
    }
}

impl<'g, L: Lanes> LaneFamily<L> for Fan<'g, L, L::Int, L> {
    type Scalar = Fan<'g, f64>;

    fn lane(&self, i: usize) -> Fan<'g, f64> {
        let mut fan: Self::Scalar = super::lane_of(self, i);
        // The look-ahead is the lanes' alone.
        fan.stale = false;
        fan
    }

    #[inline(always)]
    fn next(&self) -> L {
        self.next
    }

    #[inline(always)]
    fn advance(&mut self, mask: L, _bits: u32) {
        self.advance_where(mask);
    }

    #[inline(always)]
    fn bins(&self) -> L {
        self.bin.to_real()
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
    use crate::simd::angle::test_points as points;

    /// The ring gap of `(x, y)` from the edge predicates alone, with no first guess: the
    /// gap whose lower entry has `(x, y)` on or counter-clockwise of it and whose upper
    /// entry has it strictly clockwise (every gap is under pi), a sector's top edge
    /// closing the last bin.
    fn reference_gap(axis: &FanAxis, x: f64, y: f64) -> i32 {
        let (x, y) = if x == 0.0 && y == 0.0 {
            (1.0, 0.0)
        } else {
            (x, y)
        };
        let cross = |g: i32| {
            let (ex, ey) = axis.entry(g);
            ex * y - ey * x
        };
        let mut gaps = (0..axis.len).filter(|&g| cross(g) >= 0.0 && cross(g + 1) < 0.0);
        let g = gaps.next().expect("a gap");
        assert_eq!(gaps.next(), None, "({x}, {y}) in two gaps");
        match axis.top {
            Some(top) if g == top && cross(g) == 0.0 => g - 1,
            _ => g,
        }
    }

    #[test]
    fn classification_agrees_with_the_edge_predicates_in_every_path() {
        let uniform: Vec<f64> = (0..=64).map(|k| TAU * k as f64 / 64.0).collect();
        let sector = [0.3, 0.5, 1.0, 2.5, 2.6];
        let far = [1000.0, 1000.5, 1001.0, 1003.0];
        let uneven = [0.0, 0.001, 0.002, 3.0, TAU];
        // Gaps of two ulps of the angle, within a few of atan2's error on their directions.
        let narrow = [0.0, 1.0, 1.0 + 4e-16, 1.0 + 8e-16, 1.0 + 1.2e-15, 2.0, TAU];
        for edges in [
            &uniform[..],
            &sector[..],
            &far[..],
            &uneven[..],
            &narrow[..],
        ] {
            let axis = FanAxis::new(FanPlane::Xy, edges, Axis::Azimuthal, BoundaryTie::Above)
                .expect("valid");
            let mut probes = points(20_000);
            probes.push((0.0, 0.0));
            // Points on every ring entry, a hair to either side, and an ulp away in either
            // coordinate (on either side of the entry, their angles round to its own).
            let ulp = [f64::next_down, |v| v, f64::next_up];
            for g in 0..axis.len {
                let (ex, ey) = axis.entry(g);
                for off in [0.0, 1e-12, -1e-12, 1e-9, -1e-9] {
                    let (x, y) = (ex - ey * off, ey + ex * off);
                    probes.push((x, y));
                    probes.push((x * 1e-3, y * 1e-3));
                }
                for (fx, fy) in ulp.iter().flat_map(|fx| ulp.iter().map(move |fy| (fx, fy))) {
                    probes.push((fx(ex), fy(ey)));
                }
            }
            for &(x, y) in &probes {
                let exact = axis.classify_with(x, y, true, false);
                assert_eq!(exact, reference_gap(&axis, x, y), "{edges:?}: ({x}, {y})");
                if axis.fast_angle {
                    assert_eq!(axis.classify_with(x, y, true, true), exact, "({x}, {y})");
                }
            }
            for chunk in probes.chunks_exact(4) {
                let x = wide::f64x4::new(std::array::from_fn(|k| chunk[k].0));
                let y = wide::f64x4::new(std::array::from_fn(|k| chunk[k].1));
                let got = axis.classify(x, y, wide::f64x4::all_lanes()).to_array();
                for (k, &(xk, yk)) in chunk.iter().enumerate() {
                    assert_eq!(got[k], axis.classify(xk, yk, true) as f64, "({xk}, {yk})");
                }
            }
        }
    }
}
