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

use super::{Family, LaneFamily};
use crate::frame::LocalRay;
use crate::grid::cone_axis::ConeAxis;
use crate::simd::exact::diff_of_products;
use crate::simd::{Lanes, MAX_LANES};
use glam::{DVec2, DVec3};

impl ConeAxis {
    /// Whether edge `k` is a pole (theta 0 or pi), a line that no line crosses.
    fn pole(&self, k: usize) -> bool {
        self.sin[k] == 0.0
    }

    /// Whether the point `(rho, z)` (`rho >= 0`) has theta at or above edge `k`.
    #[inline]
    fn at_or_above(&self, k: usize, rho: f64, z: f64) -> bool {
        if self.pole(k) {
            // theta >= 0 always; theta >= pi only on the negative z axis.
            self.cos[k] > 0.0 || (rho == 0.0 && z < 0.0)
        } else {
            self.cos[k] * rho >= self.sin[k] * z
        }
    }

    /// Bin of the point `p`: `-1` above the first cone (theta below the range), `n` below
    /// the last (theta above it). Half-open bins; the last edge closes the last bin. The
    /// zero vector has theta 0.
    pub fn bin_of(&self, p: DVec3) -> i32 {
        let p = if p == DVec3::ZERO { DVec3::Z } else { p };
        let rho = p.x.hypot(p.y);
        // True for a prefix of k.
        let (mut lo, mut hi) = (0, self.cos.len());
        while lo < hi {
            let mid = (lo + hi) / 2;
            if self.at_or_above(mid, rho, p.z) {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        let count = lo as i32;
        if count == 0 {
            -1
        } else if count - 1 == self.n {
            let n = self.n as usize;
            let strictly_above = !self.pole(n) && self.cos[n] * rho > self.sin[n] * p.z;
            if strictly_above { self.n } else { self.n - 1 }
        } else {
            count - 1
        }
    }
}

/// The cone family's state along one ray.
#[derive(Clone, Debug)]
pub(crate) struct Cone<'g> {
    axis: &'g ConeAxis,
    z0: f64,
    dz: f64,
    /// Per-ray products for the quadratic: `z0^2`, `z0 dz`, `dz^2`, and with `f`, `d` the
    /// x-y parts of the foot and direction: `|f|^2`, `f.d`, `|d|^2`,
    /// `|dz f - z0 d|^2` and `(f x d)^2`.
    z0z0: f64,
    z0dz: f64,
    dzdz: f64,
    ff: f64,
    fd: f64,
    dd: f64,
    ww: f64,
    xx: f64,
    /// Whether the line passes through the centre.
    through_center: bool,
    /// Local time of the extremum of theta (`+inf` if theta is monotone).
    s_ext: f64,
    /// Whether the walk is in the second phase (after `s_ext`).
    second: bool,
    /// Direction of theta in the current phase: +1 increasing, -1 decreasing, 0 none.
    dir: i32,
    idx: i32,
    next: f64,
    /// For a line through the centre: the bin after the jump.
    jump_idx: i32,
}

impl<'g> Cone<'g> {
    /// State at local time `s0`; it may lag by one crossing within rounding of `s0`.
    pub fn new(axis: &'g ConeAxis, ray: &LocalRay<f64>, s0: f64) -> Self {
        let foot = DVec3::from_array(ray.foot);
        let d = DVec3::from_array(ray.dir);
        let (z0, dz) = (foot.z, d.z);
        let f = DVec2::new(foot.x, foot.y);
        let dxy = DVec2::new(d.x, d.y);
        let w = DVec2::new(
            diff_of_products(dz, f.x, z0, dxy.x),
            diff_of_products(dz, f.y, z0, dxy.y),
        );
        let x = diff_of_products(f.x, dxy.y, f.y, dxy.x);
        let h2 = foot.length_squared();
        let mut cone = Cone {
            axis,
            z0,
            dz,
            z0z0: z0 * z0,
            z0dz: z0 * dz,
            dzdz: dz * dz,
            ff: f.length_squared(),
            fd: f.dot(dxy),
            dd: dxy.length_squared(),
            ww: w.length_squared(),
            xx: x * x,
            through_center: h2 == 0.0,
            s_ext: f64::INFINITY,
            second: false,
            dir: 0,
            idx: 0,
            next: f64::INFINITY,
            jump_idx: 0,
        };
        if cone.through_center {
            // Through the centre: theta of -d before, of d after.
            let s_c = ray.s_closest;
            let after = axis.bin_of(d);
            if s0 < s_c {
                cone.idx = axis.bin_of(-d);
                cone.jump_idx = after;
                if cone.idx != after {
                    cone.next = s_c;
                }
            } else {
                cone.idx = after;
            }
            return cone;
        }
        // d(cos theta)/ds has the sign of (dz h2 - z0 b) - s (a z0 - b dz).
        let slope = diff_of_products(dz, h2, z0, ray.b);
        let k = diff_of_products(ray.a, z0, ray.b, dz);
        cone.idx = axis.bin_of(DVec3::from_array(ray.at(s0)));
        if k == 0.0 {
            if slope == 0.0 {
                return cone; // constant theta
            }
            cone.dir = if slope > 0.0 { -1 } else { 1 };
        } else {
            cone.s_ext = slope / k;
            // Before the extremum cos theta moves with sign(k); theta the other way.
            let first_dir = if k > 0.0 { -1 } else { 1 };
            if s0 < cone.s_ext {
                cone.dir = first_dir;
            } else {
                cone.dir = -first_dir;
                cone.second = true;
            }
        }
        cone.find_next();
        cone
    }

    /// The crossing of edge `k` in the current phase, if any.
    #[inline]
    fn root(&self, k: usize) -> Option<f64> {
        let ax = self.axis;
        let in_phase = |s: f64| {
            if self.second {
                s > self.s_ext
            } else {
                s < self.s_ext
            }
        };
        let c = ax.cos[k];
        if c == 0.0 {
            if self.dz == 0.0 {
                return None;
            }
            let s = -self.z0 / self.dz;
            return in_phase(s).then_some(s);
        }
        let (c2, s2) = (ax.cos2[k], ax.sin2[k]);
        // (A s^2 + 2 B s + C) = sin^2 z(s)^2 - cos^2 rho(s)^2.
        let qa = s2 * self.dzdz - c2 * self.dd;
        let qb = s2 * self.z0dz - c2 * self.fd;
        let qc = s2 * self.z0z0 - c2 * self.ff;
        let inner = s2 * self.ww - c2 * self.xx;
        if inner < 0.0 {
            return None;
        }
        let q = -(qb + (c.abs() * inner.sqrt()).copysign(qb));
        let mut best: Option<f64> = None;
        for s in [q / qa, qc / q] {
            if s.is_finite() && (self.z0 + s * self.dz) * c > 0.0 && in_phase(s) {
                best = Some(best.map_or(s, |b: f64| b.min(s)));
            }
        }
        best
    }

    /// Sets `next` to the next crossing, moving to the second phase when the first has
    /// no crossing left.
    fn find_next(&mut self) {
        loop {
            let k = if self.dir > 0 { self.idx + 1 } else { self.idx };
            let crossable =
                self.dir != 0 && (0..=self.axis.n).contains(&k) && !self.axis.pole(k as usize);
            if let Some(s) = crossable.then(|| self.root(k as usize)).flatten() {
                self.next = s;
                return;
            }
            if !self.second && self.s_ext.is_finite() {
                self.second = true;
                self.dir = -self.dir;
                continue;
            }
            self.next = f64::INFINITY;
            return;
        }
    }
}

impl Family for Cone<'_> {
    #[inline]
    fn next(&self) -> f64 {
        self.next
    }

    #[inline]
    fn advance(&mut self) {
        if self.through_center {
            self.idx = self.jump_idx;
            self.next = f64::INFINITY;
            return;
        }
        self.idx += self.dir;
        self.find_next();
    }

    fn refresh(&mut self) {
        // A jump through the centre keeps its time; a constant theta has none.
        if !self.through_center && self.dir != 0 {
            self.find_next();
        }
    }

    #[inline]
    fn bin(&self) -> i32 {
        self.idx
    }

    #[inline]
    fn bins(&self) -> i32 {
        self.axis.n
    }
}

/// Per-lane scalar cone states, collected lane by lane (field by field, so that no whole
/// state is copied) and then loaded into [`ConeLanes`]. Unset lanes are unused: never
/// advanced.
pub(crate) struct ConeLanesBuilder<'g> {
    axis: &'g ConeAxis,
    v: [[f64; MAX_LANES]; 15],
    through: u32,
    second: u32,
}

impl<'g> ConeLanesBuilder<'g> {
    /// No lane set yet.
    pub fn new(axis: &'g ConeAxis) -> Self {
        let mut v = [[0.0; MAX_LANES]; 15];
        v[11] = [f64::INFINITY; MAX_LANES];
        v[13] = [f64::INFINITY; MAX_LANES];
        v[12] = [-1.0; MAX_LANES];
        ConeLanesBuilder {
            axis,
            v,
            through: 0,
            second: 0,
        }
    }

    /// Lane `i` takes the state `c`.
    #[inline(always)]
    pub fn set(&mut self, i: usize, c: &Cone<'g>) {
        for (k, x) in [
            c.z0,
            c.dz,
            c.z0z0,
            c.z0dz,
            c.dzdz,
            c.ff,
            c.fd,
            c.dd,
            c.ww,
            c.xx,
            c.dir as f64,
            c.s_ext,
            c.idx as f64,
            c.next,
            c.jump_idx as f64,
        ]
        .into_iter()
        .enumerate()
        {
            self.v[k][i] = x;
        }
        self.through |= (c.through_center as u32) << i;
        self.second |= (c.second as u32) << i;
    }
}

/// The cone family for the lanes of a packet, with the scalar family's arithmetic (so
/// double-precision lanes reproduce it bit for bit): the per-ray products, phase and
/// direction are lanes, edge terms are gathered, and the quadratic's two roots and the
/// phase change are masked selects.
pub(crate) struct ConeLanes<'g, L> {
    axis: &'g ConeAxis,
    count: f64,
    n: L,
    z0: L,
    dz: L,
    z0z0: L,
    z0dz: L,
    dzdz: L,
    ff: L,
    fd: L,
    dd: L,
    ww: L,
    xx: L,
    /// Mask of the lanes whose line passes through the centre.
    through_center: L,
    s_ext: L,
    jump_idx: L,
    /// Each lane's phase, direction, cone and next crossing.
    now: Phase<L>,
    /// The same after the next crossing, computed a step ahead so that the square root
    /// and the divisions are off the step loop's critical path.
    ahead: Phase<L>,
}

/// The part of a cone family's lane state that changes from step to step.
#[derive(Clone, Copy)]
struct Phase<L> {
    /// Mask of the lanes in their second phase.
    second: L,
    /// +1, -1 or 0 per lane.
    dir: L,
    idx: L,
    next: L,
}

impl<L: Lanes> Phase<L> {
    /// `a` in the lanes of `mask`, `b` elsewhere.
    #[inline(always)]
    fn select(mask: L, a: Self, b: Self) -> Self {
        Phase {
            second: L::select(mask, a.second, b.second),
            dir: L::select(mask, a.dir, b.dir),
            idx: L::select(mask, a.idx, b.idx),
            next: L::select(mask, a.next, b.next),
        }
    }
}

impl<'g, L: Lanes> ConeLanes<'g, L> {
    /// Lanes from the per-lane scalar states collected in `b`.
    pub fn new(b: &ConeLanesBuilder<'g>) -> Self {
        let (axis, v, through, second) = (b.axis, &b.v, b.through, b.second);
        let now = Phase {
            dir: L::load(&v[10]),
            idx: L::load(&v[12]),
            next: L::load(&v[13]),
            second: L::mask(second),
        };
        let mut lanes = ConeLanes {
            axis,
            count: axis.n as f64,
            n: L::splat(axis.n as f64),
            z0: L::load(&v[0]),
            dz: L::load(&v[1]),
            z0z0: L::load(&v[2]),
            z0dz: L::load(&v[3]),
            dzdz: L::load(&v[4]),
            ff: L::load(&v[5]),
            fd: L::load(&v[6]),
            dd: L::load(&v[7]),
            ww: L::load(&v[8]),
            xx: L::load(&v[9]),
            s_ext: L::load(&v[11]),
            jump_idx: L::load(&v[14]),
            through_center: L::mask(through),
            now,
            ahead: now,
        };
        // Lanes with no crossing left get a meaningless state ahead, never taken.
        let mut ahead = now;
        lanes.step(&mut ahead, L::all_lanes());
        lanes.ahead = ahead;
        lanes
    }

    /// [`Cone::root`] of edge `k` in every lane: the crossing time, and the mask of the
    /// lanes that have one in their current phase.
    #[inline(always)]
    fn root(&self, second: L, k: L) -> (L, L) {
        let ax = self.axis;
        let zero = L::splat(0.0);
        let inf = L::splat(f64::INFINITY);
        let in_phase = |s: L| L::select(second, self.s_ext.lt(s), s.lt(self.s_ext));
        let c = ax.cos.at_lanes(k);
        // The equator: the plane z = 0.
        let s_plane = -self.z0 / self.dz;
        let plane = !self.dz.eq(zero) & in_phase(s_plane);
        let (c2, s2) = (ax.cos2.at_lanes(k), ax.sin2.at_lanes(k));
        let qa = s2 * self.dzdz - c2 * self.dd;
        let qb = s2 * self.z0dz - c2 * self.fd;
        let qc = s2 * self.z0z0 - c2 * self.ff;
        let inner = s2 * self.ww - c2 * self.xx;
        let real = !inner.lt(zero);
        let q = -(qb + (c.abs() * inner.sqrt()).copysign(qb));
        let valid =
            |s: L| real & s.is_finite() & zero.lt((self.z0 + s * self.dz) * c) & in_phase(s);
        let (r1, r2) = (q / qa, qc / q);
        let (ok1, ok2) = (valid(r1), valid(r2));
        let best = L::select(ok1, r1, inf).min(L::select(ok2, r2, inf));
        let on_plane = c.eq(zero);
        (
            L::select(on_plane, s_plane, best),
            L::select(on_plane, plane, ok1 | ok2),
        )
    }

    /// [`Cone::find_next`] of the state `st` in the lanes of `todo`.
    #[inline(always)]
    fn find_next(&self, st: &mut Phase<L>, mut todo: L) {
        let zero = L::splat(0.0);
        let one = L::splat(1.0);
        let inf = L::splat(f64::INFINITY);
        loop {
            let k = L::select(zero.lt(st.dir), st.idx + one, st.idx);
            let crossable = !st.dir.eq(zero)
                & !k.lt(zero)
                & !self.n.lt(k)
                & !self.axis.sin.at_lanes(k).eq(zero);
            let (s, ok) = self.root(st.second, k);
            let found = crossable & ok;
            st.next = L::select(todo & found, s, st.next);
            let switch = todo & !found & !st.second & self.s_ext.is_finite();
            st.next = L::select(todo & !found & !switch, inf, st.next);
            if L::bits(switch) == 0 {
                return;
            }
            st.second = st.second | switch;
            st.dir = L::select(switch, -st.dir, st.dir);
            todo = switch;
        }
    }

    /// The scalar family's `advance` of the state `st` in the lanes of `mask`.
    #[inline(always)]
    fn step(&self, st: &mut Phase<L>, mask: L) {
        let jump = mask & self.through_center;
        st.idx = L::select(jump, self.jump_idx, st.idx);
        st.next = L::select(jump, L::splat(f64::INFINITY), st.next);
        let sweep = mask & !self.through_center;
        st.idx = L::select(sweep, st.idx + st.dir, st.idx);
        self.find_next(st, sweep);
    }
}

impl<'g, L: Lanes> LaneFamily<L> for ConeLanes<'g, L> {
    type Scalar = Cone<'g>;

    fn lane(&self, i: usize) -> Cone<'g> {
        Cone {
            axis: self.axis,
            z0: self.z0.lane(i),
            dz: self.dz.lane(i),
            z0z0: self.z0z0.lane(i),
            z0dz: self.z0dz.lane(i),
            dzdz: self.dzdz.lane(i),
            ff: self.ff.lane(i),
            fd: self.fd.lane(i),
            dd: self.dd.lane(i),
            ww: self.ww.lane(i),
            xx: self.xx.lane(i),
            through_center: self.through_center.lane_set(i),
            s_ext: self.s_ext.lane(i),
            second: self.now.second.lane_set(i),
            dir: self.now.dir.lane(i) as i32,
            idx: self.now.idx.lane(i) as i32,
            next: self.now.next.lane(i),
            jump_idx: self.jump_idx.lane(i) as i32,
        }
    }

    #[inline(always)]
    fn next(&self) -> L {
        self.now.next
    }

    #[inline(always)]
    fn advance(&mut self, mask: L, _bits: u32) {
        self.now = Phase::select(mask, self.ahead, self.now);
        let mut ahead = self.now;
        self.step(&mut ahead, mask);
        self.ahead = Phase::select(mask, ahead, self.ahead);
    }

    #[inline(always)]
    fn bins(&self) -> L {
        self.now.idx
    }

    #[inline(always)]
    fn count(&self) -> f64 {
        self.count
    }
}
