//! The packet walker: up to `L::WIDTH` rays walked together, one lane each.
//!
//! Each family's next-crossing times are lane vectors; each step takes the per-lane
//! minimum, lets every family whose next crossing is within the tolerance cross in the
//! lanes that need it (a bit mask per family, updates by `select`), and writes the
//! finished interval of every lane whose voxel changed to the lane's region of the
//! [`LaneVisits`] buffer. A lane retires when it leaves the grid for good or reaches
//! `t_end`; once at most half the lanes are left, they finish with the scalar walker's own
//! loop ([`resume`]) from their lane state, the hybrid switch.
//!
//! Set-up (validation, local frame, first bins) computes the scalar walker's own values
//! in `f64` lanes (`setup.rs`; the direction's terms once for an orthographic packet), and
//! the step arithmetic mirrors the scalar families operation for operation: with `f64`
//! lanes a packet reports exactly what the scalar walker reports for each of its rays.
//! With `f32` lanes the local times are single precision (see [`crate::packet`] for the
//! error bound); times are converted to ray time in `f64`.

use super::output::LaneVisits;
use super::single::{Held, handed_over, hold, join};
use crate::families::LaneFamily;
use crate::families::cones::Cone;
use crate::families::fans::Fan;
use crate::families::shells::Shells;
use crate::frame::DirectionTerms;
use crate::frame::lanes::{self as setup, Frames, Wide};
use crate::grid::{PolarAxis, SphericalGrid};
use crate::ray::{Ray, WalkError};
use crate::simd::{Lanes, MAX_LANES, Real, lanes_of};
use crate::voxel::Visit;
use crate::walk::{WalkState, make_visit, resume};
use wide::{f64x4, f64x8, i64x4, i64x8};

/// Walks `rays` (at most `L::WIDTH`) as one packet. Lane `i`'s visits are left in
/// `out.lane(i)`, in order, and `status[i]` is set to its result (its visits count only if
/// that is `Ok`).
pub(crate) fn walk_packet<L: Lanes>(
    grid: &SphericalGrid,
    rays: &[Ray],
    status: &mut [Result<(), WalkError>],
    out: &mut LaneVisits,
) {
    if L::WIDTH >= Wide::WIDTH {
        walk_packet_with::<L, Wide>(grid, rays, status, out);
    } else {
        walk_packet_with::<L, f64x4>(grid, rays, status, out);
    }
}

/// [`walk_packet`], set up in lanes of `G`.
fn walk_packet_with<L: Lanes, G: Lanes>(
    grid: &SphericalGrid,
    rays: &[Ray],
    status: &mut [Result<(), WalkError>],
    out: &mut LaneVisits,
) {
    debug_assert!(rays.len() <= L::WIDTH);
    out.clear();
    // Orthographic packets (one direction for every ray) compute the direction's terms
    // once.
    let Some(first) = rays.first() else { return };
    let shared = rays
        .iter()
        .all(|r| r.direction == first.direction)
        .then(|| DirectionTerms::new(&grid.frame, first.direction));
    let frames = setup::frames::<G>(&grid.frame, rays, shared.as_ref(), status);
    // The families' first states at each lane's start.
    let sh = Shells::<L, L::Int, L>::start::<G>(&grid.shells, &frames);
    let az = Fan::<L, L::Int, L>::start::<G>(&grid.azimuthal, &frames);
    match &grid.polar {
        PolarAxis::Fan(axis) => {
            let po = Fan::<L, L::Int, L>::start::<G>(axis, &frames);
            Walk::new(grid, &frames, sh, po, az).run(status, out);
        }
        PolarAxis::Cone(axis) => {
            let po = Cone::<L, L::Int, L>::start::<G>(axis, &frames);
            Walk::new(grid, &frames, sh, po, az).run(status, out);
        }
    }
}

/// Mask of the lanes whose bins `b` lie in `0..count`.
#[inline(always)]
fn inside_of<L: Lanes>(b: L, count: f64) -> L {
    !b.lt(L::splat(0.0)) & b.lt(L::splat(count))
}

/// Lanes of `f` that are outside its range with no crossing left.
#[inline(always)]
fn gone<L: Lanes, F: LaneFamily<L>>(f: &F) -> u32 {
    let outside = !inside_of(f.bins(), f.count());
    L::bits(outside & f.next().eq(L::splat(f64::INFINITY)))
}

/// A packet's walk in progress: its families, each lane's voxel and bookkeeping.
struct Walk<'a, L: Lanes, S, P, A> {
    grid: &'a SphericalGrid,
    fr: &'a Frames,
    sh: S,
    po: P,
    az: A,
    /// Each lane's current voxel, as bins of the three families.
    cur: [L; 3],
    /// Local time of each lane's last transition (or start).
    s_cur: L,
    /// Each lane's event tolerance, and the local time where its walk stops.
    tol: L,
    s_stop: L,
    /// Ray time at which each lane entered its current voxel.
    t_enter: [f64; MAX_LANES],
    /// The lanes still walking, as bits and as a mask (rebuilt only when a lane retires).
    active: u32,
    active_mask: L,
    /// The lanes whose current voxel is inside the grid.
    inside: u32,
    /// Crossings so far, of all lanes together, and their bound.
    steps: usize,
    limit: usize,
}

impl<'a, L: Lanes, S: LaneFamily<L>, P: LaneFamily<L>, A: LaneFamily<L>> Walk<'a, L, S, P, A> {
    /// The walk of the prepared lanes `fr` from the families' first states.
    #[inline(always)]
    fn new(grid: &'a SphericalGrid, fr: &'a Frames, sh: S, po: P, az: A) -> Self {
        let s_stop: [f64; MAX_LANES] = std::array::from_fn(|i| fr.walk.s_end[i] - fr.walk.tol[i]);
        let mut t_enter = [0.0; MAX_LANES];
        for i in lanes_of(fr.live) {
            t_enter[i] = fr.prepared(i).t_start();
        }
        let cur = [sh.bins(), po.bins(), az.bins()];
        let mut walk = Walk {
            grid,
            fr,
            sh,
            po,
            az,
            cur,
            s_cur: L::load(&fr.walk.s_start),
            tol: L::load(&fr.walk.tol),
            s_stop: L::load(&s_stop),
            t_enter,
            active: fr.live,
            active_mask: L::mask(fr.live),
            inside: 0,
            steps: 0,
            limit: grid.step_limit() * L::WIDTH,
        };
        walk.inside = walk.inside_bits(cur) & walk.active;
        walk
    }

    /// The packet loop: each step retires the lanes that left the grid for good, ends
    /// those that reach their end, crosses the next boundaries and records the finished
    /// visits; the last few lanes finish with the scalar walker.
    #[inline(always)]
    fn run(mut self, status: &mut [Result<(), WalkError>], out: &mut LaneVisits) {
        while self.active != 0 {
            if self.active.count_ones() as usize <= hybrid_lanes(L::WIDTH) {
                return self.hand_over(status, out);
            }
            self.retire_gone();
            // The scalar walker's `min(min(sh, po), az)`, whose `min(a, b)` is
            // `b < a ? b : a`: the lanes' x86 `min` takes its operands the other way
            // round, so that a tie of `0.0` and `-0.0` (a ray through the centre at time
            // zero) gives the scalar walker's zero.
            let s_next = self.az.next().min(self.po.next().min(self.sh.next()));
            if !self.end_stopped(s_next, status, out) {
                return;
            }
            if !self.cross(s_next, status) {
                return;
            }
            self.record(s_next, out);
        }
    }

    /// Mask bits of the lanes whose voxel `bins` is inside the grid.
    #[inline(always)]
    fn inside_bits(&self, bins: [L; 3]) -> u32 {
        let mut inside = inside_of(bins[0], self.sh.count());
        // Full circles of fans need no test of whether their bins are inside.
        if !self.po.always_inside() {
            inside = inside & inside_of(bins[1], self.po.count());
        }
        if !self.az.always_inside() {
            inside = inside & inside_of(bins[2], self.az.count());
        }
        L::bits(inside)
    }

    /// Retires the lanes outside the grid with no crossing left in some family.
    #[inline(always)]
    fn retire_gone(&mut self) {
        let outside = self.active & !self.inside;
        if outside != 0 {
            let left = outside & (gone(&self.sh) | gone(&self.po) | gone(&self.az));
            if left != 0 {
                self.retire(left);
            }
        }
    }

    /// Ends the walks of `lanes`.
    #[inline(always)]
    fn retire(&mut self, lanes: u32) {
        self.active &= !lanes;
        self.active_mask = L::mask(self.active);
    }

    /// Ends the lanes whose next crossing `s_next` is at or past their end, each with
    /// its last visit (to `t_end`); returns whether any lane walks on.
    #[inline(always)]
    fn end_stopped(
        &mut self,
        s_next: L,
        status: &mut [Result<(), WalkError>],
        out: &mut LaneVisits,
    ) -> bool {
        let stop = L::bits(self.s_stop.le(s_next)) & self.active;
        if stop == 0 {
            return true;
        }
        let bins = self.bins_of(self.cur);
        for i in lanes_of(stop & self.inside) {
            let t_end = self.fr.walk.t_end[i];
            if !t_end.is_finite() {
                status[i] = Err(WalkError::StepLimit);
            } else if t_end > self.t_enter[i] {
                out.push(i, visit(&bins, i, self.t_enter[i], t_end));
            }
        }
        self.retire(stop);
        self.active != 0
    }

    /// Crosses, in every walking lane, each family's boundaries up to the step's time
    /// `s_e` (the next crossing) and its tolerance; returns whether the walk is within
    /// its step bound (else every walking lane's status is the error).
    #[inline(always)]
    fn cross(&mut self, s_e: L, status: &mut [Result<(), WalkError>]) -> bool {
        // The scalar walker's `max(s_next, s_cur)` is `s_next` here: every settle leaves
        // each family's next crossing beyond `s_e + tol`, so `s_next >= s_cur` in every
        // active lane (for f32 lanes too: their start is rounded as their crossings are,
        // monotonically), and on a tie `max` returns `s_next`. Leaving it out shortens the
        // loop's chain of dependent operations.
        debug_assert_eq!(L::bits(s_e.lt(self.s_cur)) & self.active, 0);
        let lim = s_e + self.tol;
        let active = self.active_mask;
        self.steps += self.sh.settle(lim, active);
        self.steps += self.po.settle(lim, active);
        self.steps += self.az.settle(lim, active);
        if self.steps > self.limit {
            for i in lanes_of(self.active) {
                status[i] = Err(WalkError::StepLimit);
            }
            return false;
        }
        self.s_cur = L::select(active, s_e, self.s_cur);
        true
    }

    /// Records the visits that the step at `s_e` finished: every lane writes a slot, and
    /// the lanes that changed voxel, were inside it and spent time in it keep theirs.
    #[inline(always)]
    fn record(&mut self, s_e: L, out: &mut LaneVisits) {
        let new = [self.sh.bins(), self.po.bins(), self.az.bins()];
        let same = new[0].eq(self.cur[0]) & new[1].eq(self.cur[1]) & new[2].eq(self.cur[2]);
        let changed_mask = self.active_mask & !same;
        let changed = L::bits(changed_mask);
        if changed == 0 {
            return;
        }
        let mut s_e_arr = [0.0; MAX_LANES];
        s_e.store(&mut s_e_arr);
        let bins = self.bins_of(self.cur);
        // Ray times of the step, and which lanes spent time in the voxel they leave.
        let (t_e, later) = ray_times::<L>(&s_e_arr, self.fr, &self.t_enter);
        out.make_room();
        let keep = changed & self.inside & later;
        out.put_step(L::WIDTH, keep, &bins, &self.t_enter, &t_e);
        update_where(&mut self.t_enter, &t_e, changed, L::WIDTH);
        let now_inside = self.inside_bits(new);
        self.inside = (self.inside & !changed) | (now_inside & changed);
        for (c, n) in self.cur.iter_mut().zip(new) {
            *c = L::select(changed_mask, n, *c);
        }
    }

    /// The bins `b` as whole numbers, lane by lane.
    #[inline(always)]
    fn bins_of(&self, b: [L; 3]) -> [[i32; MAX_LANES]; 3] {
        let mut bins = [[0; MAX_LANES]; 3];
        for (out, b) in bins.iter_mut().zip(b) {
            b.store_ints(out);
        }
        bins
    }

    /// Embree's hybrid switch: the walking lanes finish with the scalar walker's loop
    /// from their lane states.
    #[inline(always)]
    fn hand_over(self, status: &mut [Result<(), WalkError>], out: &mut LaneVisits) {
        let mut s_cur = [0.0; MAX_LANES];
        self.s_cur.store(&mut s_cur);
        let bins = self.bins_of(self.cur);
        for i in lanes_of(self.active) {
            let state = WalkState {
                s_cur: s_cur[i],
                t_enter: self.t_enter[i],
                cur: (bins[0][i], bins[1][i], bins[2][i]),
                inside: self.inside & (1 << i) != 0,
                // The packet counts crossings for all lanes together, so the lane's own
                // count starts afresh: the limit guards against a walk that never ends,
                // which no valid walk comes near.
                steps: 0,
            };
            let mut held = Held::new(self.t_enter[i], self.fr.walk.t_end[i]);
            let first = out.count(i);
            let mut put = |v: Visit| {
                if let Some(v) = held.admit::<L>(v) {
                    out.push(i, v)
                }
            };
            let (s, p, a) = handed_over(&self.sh, &self.po, &self.az, i);
            let p_i = self.fr.prepared(i);
            if let Err(e) = resume(&p_i, s, p, a, state, self.grid.step_limit(), &mut put) {
                status[i] = Err(e);
            }
            join::<L>(out, i, first);
        }
    }
}

/// Ray times `(tau_closest + s) * time_scale` of the first `L::WIDTH` lanes (held to
/// `[t_enter, t_end]` for `f32` lanes, [`hold`]), and the bits of the lanes where that is
/// later than `t_enter`; four lanes at a time (groups of eight measured slower on
/// AVX-512). `f64` lanes, like the scalar walker, never leave that range: the crossings
/// within the tolerance of the start are taken at the start.
#[inline(always)]
fn ray_times<L: Lanes>(
    s: &[f64; MAX_LANES],
    fr: &Frames,
    t_enter: &[f64; MAX_LANES],
) -> ([f64; MAX_LANES], u32) {
    let quads = |a: &[f64; MAX_LANES]| -> [f64x4; MAX_LANES / 4] { bytemuck::cast(*a) };
    let (s, tau, scale, enter, end) = (
        quads(s),
        quads(&fr.walk.tau_closest),
        quads(&fr.walk.time_scale),
        quads(t_enter),
        quads(&fr.walk.t_end),
    );
    let mut t = [f64x4::ZERO; MAX_LANES / 4];
    let mut later = 0;
    for q in 0..(L::WIDTH / 4).min(MAX_LANES / 4) {
        t[q] = hold::<L>((tau[q] + s[q]) * scale[q], enter[q], end[q]);
        later |= t[q].simd_gt(enter[q]).to_bitmask() << (4 * q);
    }
    (bytemuck::cast(t), later)
}

/// `dst[i] = src[i]` for the lanes `i < width` whose bit is set in `bits`; in groups of
/// eight lanes or, for four-lane packets, of four.
#[inline(always)]
fn update_where(dst: &mut [f64; MAX_LANES], src: &[f64; MAX_LANES], bits: u32, width: usize) {
    macro_rules! in_groups {
        ($g:ty, $i:ty, $n:expr) => {{
            let mut d: [$g; MAX_LANES / $n] = bytemuck::cast(*dst);
            let s: [$g; MAX_LANES / $n] = bytemuck::cast(*src);
            let lane_bit = <$i>::new(std::array::from_fn(|k| 1 << k));
            for q in 0..(width / $n).min(MAX_LANES / $n) {
                let set = <$i>::splat(((bits >> ($n * q)) & ((1 << $n) - 1)) as i64) & lane_bit;
                let mask: $g = bytemuck::cast(!set.simd_eq(<$i>::ZERO));
                d[q] = wide::Select::select(mask, s[q], d[q]);
            }
            *dst = bytemuck::cast(d);
        }};
    }
    if width >= 8 {
        in_groups!(f64x8, i64x8, 8)
    } else {
        in_groups!(f64x4, i64x4, 4)
    }
}

/// Lane `i`'s visit of the voxel `bins[..][i]`.
#[inline(always)]
fn visit(bins: &[[i32; MAX_LANES]; 3], i: usize, t_enter: f64, t_exit: f64) -> Visit {
    make_visit((bins[0][i], bins[1][i], bins[2][i]), t_enter, t_exit)
}

/// The hybrid switch: once at most this many lanes of a packet are still walking, they
/// finish with the scalar walker (half the width: measured best on incoherent rays,
/// docs/performance-notes.md; the seed benchmark's lanes finish together).
const fn hybrid_lanes(width: usize) -> usize {
    width / 2
}
