//! Radial shells: spheres `|p - c| = r_k`.
//!
//! Along a ray the radius decreases until the closest approach and increases after it, so
//! the shell index walks inward to the innermost shell the ray reaches, then outward. With
//! impact distance `h`, shell `r > h` is crossed at `s_closest -/+ sqrt((r - h)(r + h)) / |d|`
//! (the factored form keeps full relative accuracy for nearly tangent rays). A shell with
//! `r <= h` is never crossed: a tangent touch is not a crossing.

use super::{Family, LaneFamily};
use crate::frame::LocalRay;
use crate::frame::lanes::Frames;
use crate::grid::edges::{search, search_from, search_from_lanes};
use crate::grid::shell_axis::{ShellAxis, UniformRadii};
use crate::simd::exact::max;
use crate::simd::{Lanes, MAX_LANES, Table, lanes_of};

impl ShellAxis {
    /// Shell of radius `r`: `-1` in the hollow core, `N` at or outside the outer sphere.
    pub fn bin(&self, r: f64) -> i32 {
        match self.uniform {
            // The bin the uniform spacing predicts, settled against the radii.
            Some(u) => search_from(&self.radii, r, (r * u.bins_per_unit - u.bins_below) as i32),
            None => search(&self.radii, r),
        }
    }
}

/// The shell family's state along one ray.
#[derive(Clone, Debug)]
pub(crate) struct Shells<'g> {
    pub(crate) radii: &'g [f64],
    pub(crate) h: f64,
    pub(crate) inv_len: f64,
    pub(crate) s_closest: f64,
    pub(crate) n: i32,
    /// Innermost shell the ray reaches (the bin of `h`; `-1` for the core).
    pub(crate) innermost: i32,
    pub(crate) idx: i32,
    pub(crate) outbound: bool,
    pub(crate) next: f64,
}

impl<'g> Shells<'g> {
    /// State at local time `s0` (a point inside or on the outer sphere). The state may lag
    /// by one crossing within rounding of `s0`; the walker advances it.
    pub fn new(axis: &'g ShellAxis, ray: &LocalRay, s0: f64) -> Self {
        let innermost = axis.bin(ray.h);
        let mut idx = axis.bin(ray.at(s0).length()).max(innermost);
        let outbound = s0 >= ray.s_closest || idx == innermost;
        if outbound && idx == axis.bins() {
            // Rounding put a point before the exit outside; lag by one crossing instead.
            idx -= 1;
            idx = idx.max(innermost);
        }
        let mut sh = Shells {
            radii: &axis.radii,
            h: ray.h,
            inv_len: ray.inv_len,
            s_closest: ray.s_closest,
            n: axis.bins(),
            innermost,
            idx,
            outbound,
            next: f64::INFINITY,
        };
        sh.next = sh.crossing_after();
        sh
    }

    /// Half-chord to shell `k`: `sqrt(r_k^2 - h^2) / |d|`, for `r_k > h` (0 if a state
    /// taken over from single-precision lanes has `h` rounded past `r_k`).
    #[inline(always)]
    fn half_chord(&self, k: i32) -> f64 {
        let r = self.radii[k as usize];
        max(0.0, (r - self.h) * (r + self.h)).sqrt() * self.inv_len
    }

    #[inline(always)]
    fn crossing_after(&self) -> f64 {
        if self.outbound {
            if self.idx < self.n {
                self.s_closest + self.half_chord(self.idx + 1)
            } else {
                f64::INFINITY
            }
        } else {
            self.s_closest - self.half_chord(self.idx)
        }
    }
}

impl Family for Shells<'_> {
    #[inline(always)]
    fn next(&self) -> f64 {
        self.next
    }

    #[inline(always)]
    fn advance(&mut self) {
        if self.outbound {
            self.idx += 1;
        } else {
            self.idx -= 1;
            if self.idx == self.innermost {
                self.outbound = true;
            }
        }
        self.next = self.crossing_after();
    }

    fn refresh(&mut self) {
        self.next = self.crossing_after();
    }

    #[inline(always)]
    fn bin(&self) -> i32 {
        self.idx
    }

    #[inline(always)]
    fn bins(&self) -> i32 {
        self.n
    }
}

/// Per-lane scalar shell states, collected lane by lane (field by field, so that no
/// whole state is copied) and then loaded into [`ShellLanes`]. Unset lanes are unused:
/// never advanced.
pub(crate) struct ShellLanesBuilder<'g> {
    axis: &'g ShellAxis,
    v: [[f64; MAX_LANES]; 6],
    outbound: u32,
}

impl<'g> ShellLanesBuilder<'g> {
    /// No lane set yet.
    pub fn new(axis: &'g ShellAxis) -> Self {
        let mut v = [[0.0; MAX_LANES]; 6];
        v[1] = [1.0; MAX_LANES];
        v[3] = [f64::INFINITY; MAX_LANES];
        v[5] = [axis.bins() as f64; MAX_LANES];
        ShellLanesBuilder {
            axis,
            v,
            outbound: 0,
        }
    }
}

impl ShellAxis {
    /// [`ShellAxis::bin`] in the lanes of `live` (other lanes unspecified).
    #[inline(always)]
    fn bin_lanes<G: Lanes>(&self, r: G, live: u32) -> G {
        match self.uniform {
            Some(u) => {
                let guess = (r * G::splat(u.bins_per_unit) - G::splat(u.bins_below)).floor();
                search_from_lanes(&self.radii, r, guess, live)
            }
            None => {
                let (mut x, mut bins) = ([0.0; MAX_LANES], [0.0; MAX_LANES]);
                r.store(&mut x);
                for j in lanes_of(live) {
                    bins[j] = self.bin(x[j]) as f64;
                }
                G::load(&bins)
            }
        }
    }
}

impl ShellLanesBuilder<'_> {
    /// Every lane of `fr.live` takes the state [`Shells::new`] gives at the lane's start,
    /// brought to the start as the scalar walker's `start` does: computed in lanes of `G`
    /// with the same operations (so the same state).
    pub fn start_lanes<G: Lanes>(&mut self, fr: &Frames) {
        let axis = self.axis;
        let (zero, one) = (G::splat(0.0), G::splat(1.0));
        let n = G::splat(axis.bins() as f64);
        for o in (0..fr.count).step_by(G::WIDTH) {
            let live = (fr.live >> o) & ((1u32 << G::WIDTH) - 1);
            if live == 0 {
                continue;
            }
            let at = |x: &[f64; MAX_LANES]| G::load(&x[o..]);
            let (h, inv_len, s_closest, s0) = (
                at(&fr.h),
                at(&fr.inv_len),
                at(&fr.s_closest),
                at(&fr.s_start),
            );
            let p: [G; 3] = std::array::from_fn(|k| at(&fr.foot[k]) + at(&fr.dir[k]) * s0);
            let r0 = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
            let innermost = axis.bin_lanes(h, live);
            let idx = axis.bin_lanes(r0, live).max(innermost);
            let outbound = s_closest.le(s0) | idx.eq(innermost);
            // Rounding put a point before the exit outside; lag by one crossing instead.
            let idx = G::select(outbound & idx.eq(n), (idx - one).max(innermost), idx);
            // `crossing_after`.
            let k = G::select(outbound, idx + one, idx);
            let r = G::gather(&axis.radii, k);
            let d = (r - h) * (r + h);
            let half = G::select(zero.lt(d), d, zero).sqrt() * inv_len;
            let next = G::select(
                outbound,
                G::select(idx.lt(n), s_closest + half, G::splat(f64::INFINITY)),
                s_closest - half,
            );
            // The scalar walker's `start`: crossings within the tolerance of the start.
            let fields = [h, inv_len, s_closest, next, innermost, idx];
            let mut lanes = ShellLanes::<G>::from_fields(axis, fields, outbound);
            lanes.settle(s0 + at(&fr.tol), G::mask(live));
            let fields = [
                lanes.h,
                lanes.inv_len,
                lanes.s_closest,
                lanes.next,
                lanes.innermost,
                lanes.idx,
            ];
            let m = G::mask(live);
            for (field, x) in self.v.iter_mut().zip(fields) {
                x.store_where(m, &mut field[o..]);
            }
            self.outbound |= (G::bits(lanes.outbound) & live) << o;
        }
    }
}

/// The shell family for the lanes of a packet, with the scalar family's arithmetic (so
/// double-precision lanes reproduce it bit for bit). Indices are kept as whole numbers in
/// lanes; uniform radii are recomputed in lanes, explicit ones gathered from the table.
pub(crate) struct ShellLanes<'g, L> {
    table: &'g Table,
    uniform: Option<UniformRadii>,
    n: L,
    h: L,
    inv_len: L,
    s_closest: L,
    innermost: L,
    idx: L,
    /// Mask of the lanes past their closest approach.
    outbound: L,
    next: L,
    /// The crossing after `next`, computed a step ahead so that the division and square
    /// root are off the step loop's critical path.
    after: L,
}

impl<'g, L: Lanes> ShellLanes<'g, L> {
    /// Lanes from the per-lane scalar states collected in `b`.
    pub fn new(b: &ShellLanesBuilder<'g>) -> Self {
        let v = &b.v;
        Self::from_fields(
            b.axis,
            std::array::from_fn(|k| L::load(&v[k])),
            L::mask(b.outbound),
        )
    }

    /// Lanes from the fields of [`ShellLanesBuilder`] (`h, inv_len, s_closest, next,
    /// innermost, idx`) and the outbound mask.
    #[inline(always)]
    fn from_fields(axis: &'g ShellAxis, v: [L; 6], outbound: L) -> Self {
        let [h, inv_len, s_closest, next, innermost, idx] = v;
        let mut lanes = ShellLanes {
            table: &axis.radii,
            uniform: axis.uniform,
            n: L::splat(axis.bins() as f64),
            h,
            inv_len,
            s_closest,
            next,
            after: L::splat(f64::INFINITY),
            innermost,
            idx,
            outbound,
        };
        let (idx, outbound) = lanes.stepped(lanes.idx, lanes.outbound);
        lanes.after = lanes.crossing(idx, outbound);
        lanes
    }

    /// The state after crossing the next shell from `(idx, outbound)`, in every lane.
    #[inline(always)]
    fn stepped(&self, idx: L, outbound: L) -> (L, L) {
        let one = L::splat(1.0);
        let idx = idx + L::select(outbound, one, -one);
        (idx, outbound | idx.eq(self.innermost))
    }

    /// The next crossing from the state `(idx, outbound)`, in every lane: the scalar
    /// family's `crossing_after`.
    #[inline(always)]
    fn crossing(&self, idx: L, outbound: L) -> L {
        let gone = outbound & !idx.lt(self.n);
        let k = L::select(outbound, idx + L::splat(1.0), idx);
        let r = self.radius(k);
        // Never negative for f64 lanes (r > h); f32 rounding may put h past r, where the
        // shell is taken as touched at the closest approach.
        let half = ((r - self.h) * (r + self.h)).max(L::splat(0.0)).sqrt() * self.inv_len;
        let crossing = L::select(outbound, self.s_closest + half, self.s_closest - half);
        L::select(gone, L::splat(f64::INFINITY), crossing)
    }

    /// `radii[k]` per lane.
    #[inline(always)]
    fn radius(&self, k: L) -> L {
        match self.uniform {
            // f64 lanes repeat the table's expression, bit for bit; f32 lanes, which round
            // every radius anyway, take the shorter chain of one multiply-add (no
            // division on the way to the crossing's square root).
            Some(u) if L::DOUBLE => {
                let wk = L::splat(u.width) * k;
                let q = match u.inv_n {
                    Some(inv_n) => wk * L::splat(inv_n),
                    None => wk / L::splat(u.n),
                };
                let r = (L::splat(u.lo) + q) * L::splat(u.scale);
                L::select(k.eq(self.n), L::splat(u.outer), r)
            }
            Some(u) => {
                let r = k * L::splat(u.step) + L::splat(u.lo_scaled);
                L::select(k.eq(self.n), L::splat(u.outer), r)
            }
            None => self.table.at(k),
        }
    }
}

impl<'g, L: Lanes> LaneFamily<L> for ShellLanes<'g, L> {
    type Scalar = Shells<'g>;

    fn lane(&self, i: usize) -> Shells<'g> {
        Shells {
            radii: self.table,
            h: self.h.lane(i),
            inv_len: self.inv_len.lane(i),
            s_closest: self.s_closest.lane(i),
            n: self.n.lane(i) as i32,
            innermost: self.innermost.lane(i) as i32,
            idx: self.idx.lane(i) as i32,
            outbound: self.outbound.lane_set(i),
            next: self.next.lane(i),
        }
    }

    #[inline(always)]
    fn next(&self) -> L {
        self.next
    }

    #[inline(always)]
    fn advance(&mut self, mask: L, _bits: u32) {
        let (idx, outbound) = self.stepped(self.idx, self.outbound);
        self.idx = L::select(mask, idx, self.idx);
        self.outbound = L::select(mask, outbound, self.outbound);
        self.next = L::select(mask, self.after, self.next);
        let (idx, outbound) = self.stepped(self.idx, self.outbound);
        self.after = L::select(mask, self.crossing(idx, outbound), self.after);
    }

    #[inline(always)]
    fn bins(&self) -> L {
        self.idx
    }

    #[inline(always)]
    fn count(&self) -> f64 {
        self.table.len() as f64 - 1.0
    }
}
