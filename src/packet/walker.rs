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
//! Set-up (validation, local frame, first states) computes the scalar walker's own values
//! in `f64` lanes (`crate::frame::lanes` and each family's `start`; the direction's terms
//! once for an orthographic packet), and the step arithmetic is the scalar families' own:
//! with `f64` lanes a packet reports exactly what the scalar walker reports for each of
//! its rays. With `f32` lanes the local times are single precision (`crate::Kernel`
//! documents the error bound, `single.rs` holds what they need beyond `f64` lanes); times
//! are converted to ray time in `f64`.

use super::single::{Held, handed_over, hold, join};
use super::sink::{LaneSink, PacketStep};
use crate::families::LaneFamily;
use crate::families::cones::Cone;
use crate::families::fans::Fan;
use crate::families::shells::Shells;
use crate::families::whole::Whole;
use crate::frame::DirectionTerms;
use crate::frame::lanes::{self, Frames, Wide};
use crate::grid::{PolarAxis, SphericalGrid};
use crate::ray::{Ray, WalkError};
use crate::simd::{Lanes, MAX_LANES, Real, lanes_of};
use crate::voxel::Visit;
use crate::walk::{WalkState, make_visit, resume};
use wide::{f64x4, f64x8, i64x4, i64x8};

/// Per-lane bookkeeping that is neither a family's nor the prepared walk's ([`Frames`]).
struct LaneState {
    /// Ray time at which each lane entered its current voxel.
    t_enter: [f64; MAX_LANES],
    /// Lanes still walking.
    active: u32,
    /// Lanes whose current voxel is inside the grid.
    inside: u32,
}

/// Walks `rays` (at most `L::WIDTH`) as one packet. Lane `i`'s visits go to `out` as lane
/// `i`, in order, and `status[i]` is set to its result (its visits count only if that is
/// `Ok`).
pub(crate) fn walk_packet<L: Lanes, O: LaneSink>(
    grid: &SphericalGrid,
    rays: &[Ray],
    status: &mut [Result<(), WalkError>],
    out: &mut O,
) {
    if L::WIDTH >= Wide::WIDTH {
        walk_packet_with::<L, Wide, O>(grid, rays, status, out);
    } else {
        walk_packet_with::<L, f64x4, O>(grid, rays, status, out);
    }
}

/// [`walk_packet`], set up in lanes of `G`.
fn walk_packet_with<L: Lanes, G: Lanes, O: LaneSink>(
    grid: &SphericalGrid,
    rays: &[Ray],
    status: &mut [Result<(), WalkError>],
    out: &mut O,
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
    let frames = lanes::frames::<G>(&grid.frame, rays, shared.as_ref(), status);
    let lanes = LaneState::new(&frames);
    // The families' first states at each lane's start, in lanes where the scalar cases
    // allow it.
    // An angular axis of one bin over its whole range has no boundary: its family is left
    // out ([`Whole`]).
    let sh = Shells::<L, L::Int, L>::start::<G>(&grid.shells, &frames);
    if grid.azimuthal.whole {
        if grid.polar.is_whole() {
            return run(grid, &frames, lanes, sh, Whole, Whole, status, out);
        }
        return match &grid.polar {
            PolarAxis::Fan(axis) => {
                let po = Fan::<L, L::Int, L>::start::<G>(axis, &frames);
                run(grid, &frames, lanes, sh, po, Whole, status, out)
            }
            PolarAxis::Cone(axis) => {
                let po = Cone::<L, L::Int, L>::start::<G>(axis, &frames);
                run(grid, &frames, lanes, sh, po, Whole, status, out)
            }
        };
    }
    let az = Fan::<L, L::Int, L>::start::<G>(&grid.azimuthal, &frames);
    match &grid.polar {
        PolarAxis::Fan(axis) => {
            let po = Fan::<L, L::Int, L>::start::<G>(axis, &frames);
            run(grid, &frames, lanes, sh, po, az, status, out);
        }
        PolarAxis::Cone(axis) => {
            let po = Cone::<L, L::Int, L>::start::<G>(axis, &frames);
            run(grid, &frames, lanes, sh, po, az, status, out);
        }
    }
}

impl LaneState {
    /// The lane bookkeeping of the prepared walks `fr` (`inside` is left for the loop).
    fn new(fr: &Frames) -> Self {
        let mut t_enter = [0.0; MAX_LANES];
        for i in lanes_of(fr.live) {
            t_enter[i] = fr.prepared(i).t_start();
        }
        LaneState {
            t_enter,
            active: fr.live,
            inside: 0,
        }
    }

    /// Ends the walks of the lanes of `stop`, whose next crossing lies at or past their
    /// end, in the voxels `bins`: each with its last visit, to `t_end`.
    #[inline(always)]
    fn end<O: LaneSink>(
        &mut self,
        fr: &Frames,
        stop: u32,
        bins: &[[i32; MAX_LANES]; 3],
        status: &mut [Result<(), WalkError>],
        out: &mut O,
    ) {
        for i in lanes_of(stop & self.inside) {
            let t_end = fr.walk.t_end[i];
            if !t_end.is_finite() {
                status[i] = Err(WalkError::StepLimit);
            } else if t_end > self.t_enter[i] {
                out.push(i, visit(bins, i, self.t_enter[i], t_end));
            }
        }
        self.active &= !stop;
    }

    /// Ends every walking lane with the step limit's error (SPEC section 3).
    #[inline(always)]
    fn fail(&self, status: &mut [Result<(), WalkError>]) {
        for i in lanes_of(self.active) {
            status[i] = Err(WalkError::StepLimit);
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

/// The packet loop.
#[allow(clippy::too_many_arguments)]
fn run<L: Lanes, S: LaneFamily<L>, P: LaneFamily<L>, A: LaneFamily<L>, O: LaneSink>(
    grid: &SphericalGrid,
    fr: &Frames,
    mut lanes: LaneState,
    mut sh: S,
    mut po: P,
    mut az: A,
    status: &mut [Result<(), WalkError>],
    out: &mut O,
) {
    let s_stop: [f64; MAX_LANES] = std::array::from_fn(|i| fr.walk.s_end[i] - fr.walk.tol[i]);
    let tol = L::load(&fr.walk.tol);
    let mut s_cur = L::load(&fr.walk.s_start);
    let s_stop = L::load(&s_stop);
    let counts = (sh.count(), po.count(), az.count());
    // Full circles of fans need no test of whether their bins are inside.
    let always_inside = (po.always_inside(), az.always_inside());
    let inside = |rb: L, pb: L, ab: L| {
        let mut inside = inside_of(rb, counts.0);
        if !always_inside.0 {
            inside = inside & inside_of(pb, counts.1);
        }
        if !always_inside.1 {
            inside = inside & inside_of(ab, counts.2);
        }
        L::bits(inside)
    };
    // `L::mask(lanes.active)`, rebuilt only when a lane retires.
    let mut active = L::mask(lanes.active);
    let mut steps = 0;
    let (mut cur_r, mut cur_p, mut cur_a) = (sh.bins(), po.bins(), az.bins());
    lanes.inside = inside(cur_r, cur_p, cur_a) & lanes.active;
    let limit = grid.step_limit() * L::WIDTH;
    let mut s_e_arr = [0.0; MAX_LANES];
    let mut cur_arr = [[0; MAX_LANES]; 3];
    let hybrid = hybrid_lanes(L::WIDTH);
    while lanes.active != 0 {
        if lanes.active.count_ones() as usize <= hybrid {
            s_cur.store(&mut s_e_arr);
            cur_r.store_ints(&mut cur_arr[0]);
            cur_p.store_ints(&mut cur_arr[1]);
            cur_a.store_ints(&mut cur_arr[2]);
            let states = (&s_e_arr, &cur_arr);
            return hand_over(grid, fr, &lanes, (&sh, &po, &az), states, status, out);
        }
        let outside = lanes.active & !lanes.inside;
        if outside != 0 {
            let left = outside & (gone(&sh) | gone(&po) | gone(&az));
            if left != 0 {
                lanes.active &= !left;
                active = L::mask(lanes.active);
            }
        }
        // The scalar walker's `min(min(sh, po), az)`, whose `min(a, b)` is `b < a ? b : a`:
        // the lanes' x86 `min` takes its operands the other way round, so that a tie of
        // `0.0` and `-0.0` (a ray through the centre at time zero) gives the scalar
        // walker's zero.
        let s_next = az.next().min(po.next().min(sh.next()));
        let stop = L::bits(s_stop.le(s_next)) & lanes.active;
        if stop != 0 {
            cur_r.store_ints(&mut cur_arr[0]);
            cur_p.store_ints(&mut cur_arr[1]);
            cur_a.store_ints(&mut cur_arr[2]);
            lanes.end(fr, stop, &cur_arr, status, out);
            if lanes.active == 0 {
                break;
            }
            active = L::mask(lanes.active);
        }
        // The scalar walker's `max(s_next, s_cur)` is `s_next` here: every settle leaves
        // each family's next crossing beyond `s_e + tol`, so `s_next >= s_cur` in every
        // active lane (for f32 lanes too: their start is rounded as their crossings are,
        // monotonically), and on a tie `max` returns `s_next`. Leaving it out shortens the
        // loop's chain of dependent operations.
        debug_assert_eq!(L::bits(s_next.lt(s_cur)) & lanes.active, 0);
        let s_e = s_next;
        let lim = s_e + tol;
        steps += sh.settle(lim, active);
        steps += po.settle(lim, active);
        steps += az.settle(lim, active);
        if steps > limit {
            return lanes.fail(status);
        }
        s_cur = L::select(active, s_e, s_cur);
        let (rb, pb, ab) = (sh.bins(), po.bins(), az.bins());
        let same = rb.eq(cur_r) & pb.eq(cur_p) & ab.eq(cur_a);
        let changed_mask = active & !same;
        let changed = L::bits(changed_mask);
        if changed == 0 {
            continue;
        }
        s_e.store(&mut s_e_arr);
        cur_r.store_ints(&mut cur_arr[0]);
        cur_p.store_ints(&mut cur_arr[1]);
        cur_a.store_ints(&mut cur_arr[2]);
        // Ray times of the step, and which lanes spent time in the voxel they leave.
        let (t_e, later) = ray_times::<L>(&s_e_arr, fr, &lanes.t_enter);
        // Every lane writes a slot; the lanes that changed voxel, were inside it and spent
        // time in it keep theirs.
        out.make_room();
        out.put_step(&PacketStep {
            width: L::WIDTH,
            keep: changed & lanes.inside & later,
            bins: &cur_arr,
            t_enter: &lanes.t_enter,
            t_exit: &t_e,
        });
        update_where(&mut lanes.t_enter, &t_e, changed, L::WIDTH);
        let now_inside = inside(rb, pb, ab);
        lanes.inside = (lanes.inside & !changed) | (now_inside & changed);
        cur_r = L::select(changed_mask, rb, cur_r);
        cur_p = L::select(changed_mask, pb, cur_p);
        cur_a = L::select(changed_mask, ab, cur_a);
        // Lanes whose sink needs no more of their visits retire (projections that stop
        // early).
        if out.stops() {
            let done = lanes_of(changed & lanes.active)
                .filter(|&i| out.done(i))
                .fold(0, |bits, i| bits | 1 << i);
            if done != 0 {
                lanes.active &= !done;
                active = L::mask(lanes.active);
            }
        }
    }
}

/// Embree's hybrid switch: the walking lanes of `lanes` finish with the scalar walker's
/// loop from their lane states (`s_cur`: the local time of each lane's last transition,
/// `cur`: its voxel), the families' states taken over lane by lane.
fn hand_over<L: Lanes, S: LaneFamily<L>, P: LaneFamily<L>, A: LaneFamily<L>, O: LaneSink>(
    grid: &SphericalGrid,
    fr: &Frames,
    lanes: &LaneState,
    (sh, po, az): (&S, &P, &A),
    (s_cur, cur): (&[f64; MAX_LANES], &[[i32; MAX_LANES]; 3]),
    status: &mut [Result<(), WalkError>],
    out: &mut O,
) {
    for i in lanes_of(lanes.active) {
        let state = WalkState {
            s_cur: s_cur[i],
            t_enter: lanes.t_enter[i],
            cur: (cur[0][i], cur[1][i], cur[2][i]),
            inside: lanes.inside & (1 << i) != 0,
            // The packet counts crossings for all lanes together, so the lane's own count
            // starts afresh: the limit guards against a walk that never ends, which no
            // valid walk comes near.
            steps: 0,
        };
        let mut held = Held::new(lanes.t_enter[i], fr.walk.t_end[i]);
        let first = out.count(i);
        let mut put = |v: Visit| {
            if let Some(v) = held.admit::<L>(v) {
                out.push(i, v);
            }
            !(out.stops() && out.done(i))
        };
        let (s, p, a) = handed_over(sh, po, az, i);
        if let Err(e) = resume(&fr.prepared(i), s, p, a, state, grid.step_limit(), &mut put) {
            status[i] = Err(e);
        }
        join::<L>(out, i, first);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::fixtures::{four_shells, past_the_centre};
    use crate::grid::{Convention, Edges};
    use crate::packet::LaneVisits;
    use glam::DVec3;
    use std::f64::consts::TAU;

    #[test]
    fn a_lane_that_entered_its_voxel_at_its_end_ends_with_no_more_visits() {
        // Single-precision lanes hold their times to each ray's range, so a lane can enter
        // its last voxel at `t_end` itself: that voxel has no length and no visit.
        let grid = four_shells();
        let ray = past_the_centre(2.0);
        let rays = [ray, ray];
        let mut status = [Ok(()), Ok(())];
        let fr = lanes::frames::<f64x4>(&grid.frame, &rays, None, &mut status);
        let mut lanes = LaneState::new(&fr);
        lanes.t_enter[0] = ray.t_end;
        lanes.inside = 0b11;
        let mut out = LaneVisits::default();
        out.clear();
        let bins = [[0; MAX_LANES]; 3];
        lanes.end(&fr, 0b11, &bins, &mut status, &mut out);
        assert_eq!(status, [Ok(()), Ok(())]);
        assert_eq!(out.count(0), 0);
        // The other lane, entered at its start, has its one visit to the end.
        let whole = make_visit((0, 0, 0), lanes.t_enter[1], ray.t_end);
        assert_eq!(out.lane(1), [whole]);
        assert_eq!(lanes.active, 0);
    }

    /// Keeps each lane's visits until it has `limit[lane]` of them (then it is done) and
    /// counts the visits it is given after that.
    struct FirstVisits {
        visits: LaneVisits,
        limit: [usize; MAX_LANES],
        late: usize,
    }

    impl LaneSink for FirstVisits {
        fn clear(&mut self) {
            self.visits.clear();
            self.late = 0;
        }
        fn make_room(&mut self) {
            self.visits.make_room();
        }
        fn push(&mut self, lane: usize, visit: Visit) {
            self.late += usize::from(self.done(lane));
            self.visits.push(lane, visit);
        }
        fn put_step(&mut self, step: &PacketStep<'_>) {
            self.late += lanes_of(step.keep).filter(|&i| self.done(i)).count();
            LaneSink::put_step(&mut self.visits, step);
        }
        fn stops(&self) -> bool {
            true
        }
        fn done(&self, lane: usize) -> bool {
            self.visits.count(lane) >= self.limit[lane]
        }
        fn count(&self, lane: usize) -> usize {
            self.visits.count(lane)
        }
        fn join_at(&mut self, lane: usize, k: usize) -> bool {
            self.visits.join_at(lane, k)
        }
    }

    #[test]
    fn a_lane_whose_sink_is_done_retires_with_no_more_visits() {
        // Lanes 1 and 0 are done after one and two visits, in the packet loop (four lanes
        // walking, then three); lane 2 after three, once the last two lanes have been
        // handed over to the scalar loop; lane 3 takes its whole walk.
        let grid = SphericalGrid::builder(Convention::Seed)
            .radial(Edges::uniform(0.0, 10.0, 8))
            .polar(Edges::uniform(0.0, TAU, 8))
            .azimuthal(Edges::uniform(0.0, TAU, 8))
            .build()
            .unwrap();
        let rays: Vec<Ray> = (0..4)
            .map(|i| {
                let origin = DVec3::new(-20.0, 0.3 + 0.4 * i as f64, 0.2 - 0.3 * i as f64);
                Ray::new(origin, DVec3::new(1.0, 0.01, 0.02))
            })
            .collect();
        let mut status = [Ok(()), Ok(()), Ok(()), Ok(())];
        let mut whole = LaneVisits::default();
        walk_packet::<f64x4, _>(&grid, &rays, &mut status, &mut whole);
        assert_eq!(status, [Ok(()), Ok(()), Ok(()), Ok(())]);
        let limit = [2, 1, 3, usize::MAX];
        let mut first = FirstVisits {
            visits: LaneVisits::default(),
            limit: [usize::MAX; MAX_LANES],
            late: 0,
        };
        first.limit[..4].copy_from_slice(&limit);
        walk_packet::<f64x4, _>(&grid, &rays, &mut status, &mut first);
        assert_eq!(status, [Ok(()), Ok(()), Ok(()), Ok(())]);
        assert_eq!(first.late, 0);
        for (i, &n) in limit.iter().enumerate() {
            let all = whole.lane(i);
            assert!(all.len() > 3, "lane {i} has {} visits", all.len());
            assert_eq!(first.visits.lane(i), &all[..n.min(all.len())], "lane {i}");
        }
    }
}
