//! Cones around the z axis (physics theta); `theta = pi/2` is the plane `z = 0`.
//!
//! Along a line, `cos theta = z / r` has at most one interior extremum: the line and the
//! centre span a plane, the direction `p / |p|` moves monotonically along half a great
//! circle, and `z` on a great circle is a sinusoid. So theta is monotone on each side of
//! `s_ext` (the extremum) and the walk is two monotone *phases*, like the shells' inward and
//! outward legs. Crossing edge `theta_k` solves `sin^2 z^2 - cos^2 (x^2 + y^2) = 0` along the
//! line, keeping the root on the right nappe (`sign z = sign cos theta_k`) in the current
//! phase. The poles (`theta = 0` or `pi` as range limits) are lines, never crossed.
//! A line through the centre has constant theta on each side and jumps there.
//!
//! Precision: every quantity keeps `sin theta_k` and `cos theta_k` apart (never `1 - cos^2`),
//! so cones near the poles and near the equator are as accurate as any other. The
//! discriminant is expanded analytically,
//! `B^2 - AC = cos^2 (sin^2 |dz f - z0 d|^2 - cos^2 (f x d)^2)` (2-D parts in x-y), so
//! nearly flat cones do not lose it to cancellation; a point's side of a cone is the sign of
//! `cos theta_k rho - sin theta_k z` (`rho = hypot(x, y)`), exact to an ulp at any theta.
//!
//! One state, [`Cone`], serves the scalar walker (`f64`) and the packet kernels (lanes),
//! its arithmetic written once, so `f64` lanes compute the scalar walker's crossings bit
//! for bit.

use super::{Family, LaneFamily};
use crate::frame::LocalRay;
use crate::frame::lanes::Frames;
use crate::grid::cone_axis::ConeAxis;
use crate::grid::{BoundaryTie, LYING_TOLERANCE};
use crate::lanewise::lanewise;
use crate::simd::exact::diff_of_products;
use crate::simd::{Int, Lanes, Real};

impl ConeAxis {
    /// Whether the point `(rho, z)` (`rho >= 0`) has theta at or above edge `k`.
    #[inline(always)]
    fn at_or_above<R: Real>(&self, k: R::Int, rho: R, z: R) -> R::Mask {
        let zero = R::splat(0.0);
        let (c, s) = (self.cos.at(k), self.sin.at(k));
        // A pole: theta >= 0 always; theta >= pi only on the negative z axis.
        let pole = zero.lt(c) | (rho.eq(zero) & z.lt(zero));
        let cone = (s * z).le(c * rho);
        R::select_mask(s.eq(zero), pole, cone)
    }

    /// Bin of the point `p` in the lanes of `live` (others unspecified): `-1` above the
    /// first cone (theta below the range), `n` below the last (theta above it). Half-open
    /// bins; the last edge closes the last bin. The zero vector has theta 0.
    #[inline(always)]
    pub fn bin_of<R: Real>(&self, p: [R; 3], live: R::Mask) -> R::Int {
        let zero = R::splat(0.0);
        let origin = p[0].eq(zero) & p[1].eq(zero) & p[2].eq(zero);
        let z = R::select(origin, R::splat(1.0), p[2]);
        let rho = p[0].per_lane2(p[1], f64::hypot);
        // `at_or_above` holds for a prefix of the edges: its length by bisection.
        let (mut lo, mut hi) = (R::Int::splat(0), R::Int::splat(self.n + 1));
        loop {
            let open = live & lo.lt(hi);
            if !R::any(open) {
                break;
            }
            let mid = lo.midpoint(hi);
            let above = self.at_or_above(mid, rho, z);
            lo = R::Int::select(open & above, mid + R::Int::splat(1), lo);
            hi = R::Int::select(open & !above, mid, hi);
        }
        let (one, n) = (R::Int::splat(1), R::Int::splat(self.n));
        let (c, s) = (self.cos.at(n), self.sin.at(n));
        let strictly_above = !s.eq(zero) & (s * z).lt(c * rho);
        let last = R::Int::select(strictly_above, n, n - one);
        let bin = R::Int::select((lo - one).eq(n), last, lo - one);
        R::Int::select(lo.eq(R::Int::splat(0)), -one, bin)
    }
}

impl ConeAxis {
    /// [`ConeAxis::bin_of`] of a point along which the line lies in a cone (a line
    /// through the centre, in the direction of `p`), or of a point of a line lying in the
    /// equatorial plane: where `p` lies in an edge's cone (exactly in the equatorial
    /// plane, within [`LYING_TOLERANCE`] of the others), the grid's [`BoundaryTie`] picks
    /// the bin on one side of it. The range's lowest edge opens the first bin, and its top
    /// edge closes the last, under either rule.
    #[inline(always)]
    pub fn bin_of_lying<R: Real>(&self, p: [R; 3], live: R::Mask) -> R::Int {
        let bin = self.bin_of(p, live);
        self.tie(p, bin)
    }

    /// The bin of a point along which a line lies in a cone, from its bin `bin` by
    /// [`ConeAxis::bin_of`]: [`ConeAxis::bin_of_lying`]'s rule. Out of line: lying lines are
    /// rare, and the walkers' set-up stays small.
    #[inline(never)]
    fn tie<R: Real>(&self, p: [R; 3], bin: R::Int) -> R::Int {
        let (lower, upper) = self.lying_on(p, bin);
        let (one, n) = (R::Int::splat(1), R::Int::splat(self.n));
        let (up, down) = match self.tie {
            // Up across an upper edge it lies in, unless that is the top (which closes the
            // last bin); down to the last bin from within the tolerance past the top.
            BoundaryTie::Above => (upper & (bin + one).lt(n), lower & bin.eq(n)),
            // Down across a lower edge it lies in, unless that is the lowest; up to the
            // first bin from within the tolerance before the lowest edge.
            BoundaryTie::Below => (upper & bin.eq(-one), lower & R::Int::splat(0).lt(bin)),
        };
        R::Int::select(up, bin + one, R::Int::select(down, bin - one, bin))
    }

    /// Whether the point `p`, in bin `bin` of [`ConeAxis::bin_of`], lies in the bin's
    /// lower edge (exactly, or within its slack) and, if not, whether it lies within the
    /// slack of its upper edge.
    #[inline(always)]
    fn lying_on<R: Real>(&self, p: [R; 3], bin: R::Int) -> (R::Mask, R::Mask) {
        let zero = R::splat(0.0);
        let rho = p[0].per_lane2(p[1], f64::hypot);
        let z = p[2];
        let size = rho.max(z.abs());
        let n = R::Int::splat(self.n);
        let on = |k: R::Int| {
            let k_in = !k.lt(R::Int::splat(0)) & !n.lt(k);
            let k = k.at_least(R::Int::splat(0)).at_most(n);
            let (c, s, slack) = (self.cos.at(k), self.sin.at(k), self.slack.at(k));
            // On the cone's own nappe (a pole edge is the half-axis of its sign).
            let nappe = !s.eq(zero) | zero.lt(c * z);
            k_in & nappe & (s * z - c * rho).abs().le(slack * size)
        };
        let lower = on(bin);
        (lower, !lower & on(bin + R::Int::splat(1)))
    }

    /// Whether the direction `p` lies within the slack of a cone that is not the
    /// equatorial plane: a line along it passing within [`LYING_TOLERANCE`] of the centre
    /// lies in that cone.
    #[inline(never)]
    fn lies_near_cone<R: Real>(&self, p: [R; 3], live: R::Mask) -> R::Mask {
        let bin = self.bin_of(p, live);
        let (lower, upper) = self.lying_on(p, bin);
        let k = bin
            .at_least(R::Int::splat(0))
            .at_most(R::Int::splat(self.n));
        let inexact = R::splat(0.0).lt(self.slack.at(k));
        (lower & inexact) | upper
    }
}

/// The part of a cone family's state that changes from step to step.
#[derive(Clone, Copy, Debug)]
struct Phase<T, I, M> {
    /// In the second phase (after `s_ext`).
    second: M,
    /// Direction of theta: +1 increasing, -1 decreasing, 0 none.
    dir: I,
    /// The current bin.
    idx: I,
    /// Local time of the next crossing, `+inf` if none.
    next: T,
}

lanewise! {
    impl Phase<T, I, M> => Phase<U, J, N> {
        second: mask, dir: index, idx: index, next: number,
    }
}

impl<R: Real> Phase<R, R::Int, R::Mask> {
    /// `a` where `mask` holds, `b` elsewhere (field by field: written through `zip_with`,
    /// the packet walker's loop on physics grids took 0.2% more instructions).
    #[inline(always)]
    fn select(mask: R::Mask, a: Self, b: Self) -> Self {
        Phase {
            second: R::select_mask(mask, a.second, b.second),
            dir: R::Int::select(mask, a.dir, b.dir),
            idx: R::Int::select(mask, a.idx, b.idx),
            next: R::select(mask, a.next, b.next),
        }
    }
}

/// The cone family's state along a ray (numbers `T = f64`, indices `I = i32`, masks
/// `M = bool`), along the rays of a packet's lanes (all three the lane type), or as
/// per-lane columns while a packet is set up ([`Column`](crate::frame::lanes::Column)s, masks as `u32` bits).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Cone<'g, T, I = i32, M = bool> {
    axis: &'g ConeAxis,
    z0: T,
    dz: T,
    /// Per-ray products for the quadratic: `z0^2`, `z0 dz`, `dz^2`, and with `f`, `d` the
    /// x-y parts of the foot and direction: `|f|^2`, `f.d`, `|d|^2`,
    /// `|dz f - z0 d|^2` and `(f x d)^2`.
    z0z0: T,
    z0dz: T,
    dzdz: T,
    ff: T,
    fd: T,
    dd: T,
    ww: T,
    xx: T,
    /// The line passes through the centre.
    through_center: M,
    /// Local time of the extremum of theta (`+inf` if theta is monotone).
    s_ext: T,
    /// For a line through the centre: the bin after the jump.
    jump_idx: I,
    /// Phase, direction, bin and next crossing.
    now: Phase<T, I, M>,
    /// Lanes only: the same after the next crossing, computed a step ahead so that the
    /// square root and the divisions are off the step loop's chain of dependent
    /// operations (one ray computes its next crossing on demand).
    ahead: Phase<T, I, M>,
}

lanewise! {
    impl Cone<'g, T, I, M> => Cone<'g, U, J, N> {
        axis: copy, z0: number, dz: number, z0z0: number, z0dz: number, dzdz: number,
        ff: number, fd: number, dd: number, ww: number, xx: number, through_center: mask,
        s_ext: number, jump_idx: index, now: nest, ahead: nest,
    }
}

impl<'g, R: Real> Cone<'g, R, R::Int, R::Mask> {
    /// State at local time `s0` in the lanes of `live`; it may lag by one crossing within
    /// rounding of `s0`.
    #[inline(always)]
    pub fn new(axis: &'g ConeAxis, ray: &LocalRay<R>, s0: R, live: R::Mask) -> Self {
        let (zero, inf) = (R::splat(0.0), R::splat(f64::INFINITY));
        let ([fx, fy, z0], [dx, dy, dz]) = (ray.foot, ray.dir);
        let w = (
            diff_of_products(dz, fx, z0, dx),
            diff_of_products(dz, fy, z0, dy),
        );
        let x = diff_of_products(fx, dy, fy, dx);
        let h2 = fx * fx + fy * fy + z0 * z0;
        let mut through = h2.eq(zero);
        // A line within the tolerance of the centre along a cone that is not the equatorial
        // plane lies in that cone: it goes through the centre.
        let near = live & !through & h2.le(R::splat(LYING_TOLERANCE * LYING_TOLERANCE));
        if R::any(near) {
            let dir = ray.dir;
            let back = dir.map(|x| -x);
            let along = axis.lies_near_cone(dir, near) | axis.lies_near_cone(back, near);
            through = through | (near & along);
        }
        // d(cos theta)/ds has the sign of (dz h2 - z0 b) - s (a z0 - b dz): theta is
        // monotone where the second term vanishes, constant where both do. Before the
        // extremum cos theta moves with sign(k); theta the other way.
        let slope = diff_of_products(dz, h2, z0, ray.b);
        let k = diff_of_products(ray.a, z0, ray.b, dz);
        let (one, none) = (R::Int::splat(1), R::Int::splat(0));
        let monotone = k.eq(zero);
        let constant = through | (monotone & slope.eq(zero));
        let s_ext = R::select(monotone | through, inf, slope / k);
        let falling = R::select_mask(monotone, zero.lt(slope), zero.lt(k));
        let first_dir = R::Int::select(falling, -one, one);
        let second = !monotone & !through & !s0.lt(s_ext);
        let dir = R::Int::select(second, -first_dir, first_dir);
        let mut cone = Cone {
            axis,
            z0,
            dz,
            z0z0: z0 * z0,
            z0dz: z0 * dz,
            dzdz: dz * dz,
            ff: fx * fx + fy * fy,
            fd: fx * dx + fy * dy,
            dd: dx * dx + dy * dy,
            ww: w.0 * w.0 + w.1 * w.1,
            xx: x * x,
            through_center: through,
            s_ext,
            jump_idx: none,
            now: Phase {
                second,
                dir: R::Int::select(constant, none, dir),
                idx: axis.bin_of(ray.at(s0), live & !through),
                next: inf,
            },
            ahead: Phase {
                second,
                dir: none,
                idx: none,
                next: inf,
            },
        };
        // A line in the equatorial plane: its bin by the tie rule.
        let flat = live & constant & !through;
        if R::any(flat) {
            let lying = axis.tie(ray.at(s0), cone.now.idx);
            cone.now.idx = R::Int::select(flat, lying, cone.now.idx);
        }
        if R::any(live & through) {
            cone.start_through_center(ray, s0, live & through);
        }
        let mut now = cone.now;
        cone.find_next(&mut now, live & !constant);
        cone.now = now;
        if R::WIDTH > 1 {
            cone.look_ahead(R::all_lanes());
        }
        cone
    }

    /// The start of the lanes of `through`, whose lines pass through the centre: theta of
    /// -d before, of d after.
    #[inline(always)]
    fn start_through_center(&mut self, ray: &LocalRay<R>, s0: R, through: R::Mask) {
        let after = self.axis.bin_of_lying(ray.dir, through);
        let before = self.axis.bin_of_lying(ray.dir.map(|x| -x), through);
        let first = through & s0.lt(ray.s_closest);
        let now = &mut self.now;
        now.idx = R::Int::select(through, R::Int::select(first, before, after), now.idx);
        self.jump_idx = R::Int::select(first, after, self.jump_idx);
        let jumps = first & !before.eq(after);
        now.next = R::select(jumps, ray.s_closest, now.next);
    }

    /// The crossing of edge `k` in the phase `second`, in each lane, and the mask of the
    /// lanes that have one.
    #[inline(always)]
    fn root(&self, second: R::Mask, k: R::Int) -> (R, R::Mask) {
        let ax = self.axis;
        let (zero, inf) = (R::splat(0.0), R::splat(f64::INFINITY));
        let in_phase = |s: R| R::select_mask(second, self.s_ext.lt(s), s.lt(self.s_ext));
        let c = ax.cos.at(k);
        // The equator: the plane z = 0.
        let on_plane = c.eq(zero);
        let s_plane = -self.z0 / self.dz;
        let plane = !self.dz.eq(zero) & in_phase(s_plane);
        if R::all(on_plane) {
            return (s_plane, plane);
        }
        // (A s^2 + 2 B s + C) = sin^2 z(s)^2 - cos^2 rho(s)^2.
        let (c2, s2) = (ax.cos2.at(k), ax.sin2.at(k));
        let qa = s2 * self.dzdz - c2 * self.dd;
        let qb = s2 * self.z0dz - c2 * self.fd;
        let qc = s2 * self.z0z0 - c2 * self.ff;
        let inner = s2 * self.ww - c2 * self.xx;
        let real = !inner.lt(zero);
        let q = -(qb + (c.abs() * inner.sqrt()).copysign(qb));
        let valid =
            |s: R| real & s.is_finite() & zero.lt((self.z0 + s * self.dz) * c) & in_phase(s);
        let (r1, r2) = (q / qa, qc / q);
        let (ok1, ok2) = (valid(r1), valid(r2));
        let best = R::select(ok1, r1, inf).min(R::select(ok2, r2, inf));
        (
            R::select(on_plane, s_plane, best),
            R::select_mask(on_plane, plane, ok1 | ok2),
        )
    }

    /// Sets the next crossing of the phase `st` in the lanes of `todo`, moving to the
    /// second phase where the first has no crossing left.
    #[inline(always)]
    fn find_next(&self, st: &mut Phase<R, R::Int, R::Mask>, mut todo: R::Mask) {
        let (one, none) = (R::Int::splat(1), R::Int::splat(0));
        let inf = R::splat(f64::INFINITY);
        loop {
            if !R::any(todo) {
                return;
            }
            let k = R::Int::select(none.lt(st.dir), st.idx + one, st.idx);
            let in_range = !st.dir.eq(none) & !k.lt(none) & !R::Int::splat(self.axis.n).lt(k);
            let crossable = todo & in_range & !self.axis.sin.at(k).eq(R::splat(0.0));
            let found = if R::any(crossable) {
                let (s, ok) = self.root(st.second, k);
                st.next = R::select(crossable & ok, s, st.next);
                crossable & ok
            } else {
                crossable
            };
            let switch = todo & !found & !st.second & self.s_ext.is_finite();
            st.next = R::select(todo & !found & !switch, inf, st.next);
            st.second = st.second | switch;
            st.dir = R::Int::select(switch, -st.dir, st.dir);
            todo = switch;
        }
    }

    /// The phase `st` after its next crossing, in the lanes of `mask`.
    #[inline(always)]
    fn step(&self, st: &mut Phase<R, R::Int, R::Mask>, mask: R::Mask) {
        let jump = mask & self.through_center;
        if R::any(jump) {
            st.idx = R::Int::select(jump, self.jump_idx, st.idx);
            st.next = R::select(jump, R::splat(f64::INFINITY), st.next);
        }
        let sweep = mask & !self.through_center;
        st.idx = R::Int::select(sweep, st.idx + st.dir, st.idx);
        self.find_next(st, sweep);
    }

    /// Computes `ahead` from `now` in the lanes of `mask`.
    #[inline(always)]
    fn look_ahead(&mut self, mask: R::Mask) {
        let mut ahead = self.now;
        self.step(&mut ahead, mask);
        self.ahead = Phase::select(mask, ahead, self.ahead);
    }

    /// Crosses the next boundary where `mask` holds.
    #[inline(always)]
    fn advance_where(&mut self, mask: R::Mask) {
        if R::WIDTH == 1 {
            // One ray has no lanes to keep busy while a crossing is computed.
            let mut now = self.now;
            self.step(&mut now, mask);
            self.now = now;
            return;
        }
        self.now = Phase::select(mask, self.ahead, self.now);
        self.look_ahead(mask);
    }
}

impl<'g, L: Lanes> Cone<'g, L, L::Int, L> {
    /// Every live lane of `fr` takes the state [`Cone::new`] gives at its start, brought
    /// to the start as the scalar walker's `start` does: computed in lanes of `G`, so that
    /// each lane's state is the scalar walker's own.
    pub fn start<G: Lanes>(axis: &'g ConeAxis, fr: &Frames) -> Self {
        let inf = f64::INFINITY;
        let unset_phase = Phase {
            second: false,
            dir: 0,
            idx: -1,
            next: inf,
        };
        let unset: Cone<f64> = Cone {
            axis,
            z0: 0.0,
            dz: 0.0,
            z0z0: 0.0,
            z0dz: 0.0,
            dzdz: 0.0,
            ff: 0.0,
            fd: 0.0,
            dd: 0.0,
            ww: 0.0,
            xx: 0.0,
            through_center: false,
            s_ext: inf,
            jump_idx: 0,
            now: unset_phase,
            ahead: unset_phase,
        };
        let mut cone: Self = super::start::<_, _, G, L>(&unset, fr, |walk, m| {
            Cone::new(axis, &walk.local, walk.s_start, m)
        });
        // The phase ahead in the lanes' own precision (lanes with no crossing left get a
        // meaningless one, never taken).
        cone.look_ahead(L::all_lanes());
        cone
    }
}

impl Family for Cone<'_, f64> {
    #[inline(always)]
    fn next(&self) -> f64 {
        self.now.next
    }

    #[inline(always)]
    fn advance(&mut self) {
        self.advance_where(true);
    }

    fn refresh(&mut self) {
        // A jump through the centre keeps its time; a constant theta has none.
        if !self.through_center && self.now.dir != 0 {
            let mut now = self.now;
            self.find_next(&mut now, true);
            self.now = now;
        }
    }

    #[inline(always)]
    fn bin(&self) -> i32 {
        self.now.idx
    }

    #[inline(always)]
    fn bins(&self) -> i32 {
        self.axis.n
    }
}

impl<'g, L: Lanes> LaneFamily<L> for Cone<'g, L, L::Int, L> {
    type Scalar = Cone<'g, f64>;

    fn lane(&self, i: usize) -> Cone<'g, f64> {
        super::lane_of(self, i)
    }

    #[inline(always)]
    fn next(&self) -> L {
        self.now.next
    }

    #[inline(always)]
    fn advance(&mut self, mask: L, _bits: u32) {
        self.advance_where(mask);
    }

    #[inline(always)]
    fn bins(&self) -> L {
        self.now.idx.to_real()
    }

    #[inline(always)]
    fn count(&self) -> f64 {
        self.axis.n as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::lanes::frames;
    use crate::frame::prepare;
    use crate::grid::{Convention, Edges, PolarAxis, SphericalGrid};
    use crate::ray::Ray;
    use glam::DVec3;
    use std::f64::consts::PI;
    use wide::f64x4;

    /// A physics grid of four shells over `[0, 1]` and `polar_bins` uniform theta bins.
    fn four_shells_and_cones(polar_bins: usize) -> SphericalGrid {
        SphericalGrid::builder(Convention::Physics)
            .radial(Edges::uniform(0.0, 1.0, 4))
            .polar(Edges::uniform(0.0, PI, polar_bins))
            .build()
            .unwrap()
    }

    /// The theta cones of a physics grid.
    fn cones_of(grid: &SphericalGrid) -> &ConeAxis {
        match &grid.polar {
            PolarAxis::Cone(axis) => axis,
            _ => unreachable!("a physics grid has cones"),
        }
    }

    #[test]
    fn find_next_sets_the_next_crossing_of_the_lanes_asked_and_no_other() {
        // The packet loop asks for the next crossings of the lanes that crossed, the others
        // mid-walk: their pending crossings must stay as they are.
        let grid = four_shells_and_cones(4);
        let axis = cones_of(&grid);
        let rays: [Ray; 4] = std::array::from_fn(|i| {
            let o = DVec3::new(-2.0, 0.1 * i as f64, 0.6 + 0.05 * i as f64);
            Ray::new(o, DVec3::new(1.0, 0.05, -0.3))
        });
        let mut status = [Ok(()), Ok(()), Ok(()), Ok(())];
        let fr = frames::<f64x4>(&grid.frame, &rays, None, &mut status);
        assert_eq!(fr.live_in::<f64x4>(0), 0b1111);
        let cone = Cone::<f64x4, _, f64x4>::start::<f64x4>(axis, &fr);
        let pending = -7.0;
        for todo in 0..16u32 {
            let mut st = cone.now;
            st.next = f64x4::splat(pending);
            cone.find_next(&mut st, f64x4::mask(todo));
            for lane in 0..4 {
                let want = if todo & 1 << lane != 0 {
                    cone.now.next.lane(lane)
                } else {
                    pending
                };
                assert!(want.is_finite(), "lane {lane}");
                assert_eq!(st.next.lane(lane).to_bits(), want.to_bits(), "{todo:04b}");
            }
        }
    }

    #[test]
    fn refresh_recomputes_the_pending_crossing_from_the_rest_of_the_state() {
        // As a state taken over from single-precision lanes needs: its pending crossing
        // time rounded, the bin, direction and phase kept.
        let grid = four_shells_and_cones(6);
        let axis = cones_of(&grid);
        // Above the centre along x: theta falls through pi/3 and pi/6, then rises.
        let ray = Ray::new(DVec3::new(-2.0, 0.1, 0.5), DVec3::X);
        let p = prepare(&grid.frame, &ray).unwrap().unwrap();
        let mut cone = Cone::new(axis, &p.local, p.s_start, true);
        let mut steps = 0;
        while cone.now.next.is_finite() {
            let next = cone.now.next;
            cone.now.next = next as f32 as f64 + 1e-3;
            cone.refresh();
            assert_eq!(cone.now.next.to_bits(), next.to_bits(), "step {steps}");
            cone.advance();
            steps += 1;
        }
        assert_eq!(steps, 4);
        assert!(cone.now.second);
    }
}
