//! Radial shells: spheres `|p - c| = r_k`.
//!
//! Along a ray the radius decreases until the closest approach and increases after it, so
//! the shell index walks inward to the innermost shell the ray reaches, then outward. With
//! impact distance `h`, shell `r > h` is crossed at `s_closest -/+ sqrt((r - h)(r + h)) / |d|`
//! (the factored form keeps full relative accuracy for nearly tangent rays). A shell with
//! `r <= h` is never crossed: a tangent touch is not a crossing.
//!
//! One state, [`Shells`], serves the scalar walker (`f64`) and the packet kernels (lanes):
//! its arithmetic is written once, so `f64` lanes compute the scalar walker's crossings bit
//! for bit.

use super::{Family, LaneFamily};
use crate::frame::lanes::Frames;
use crate::frame::{LocalRay, dot};
use crate::grid::edges::search_from;
use crate::grid::shell_axis::ShellAxis;
use crate::lanewise::lanewise;
use crate::simd::{Int, Lanes, Real};
use std::borrow::Borrow;

/// The part of the shell family's state that the ray's line fixes: the same at every step.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ShellLine<T, I = i32> {
    /// Number of shells `N`.
    n: I,
    /// Impact distance.
    h: T,
    /// `1 / |d|`.
    inv_len: T,
    /// Local time of closest approach.
    s_closest: T,
    /// Innermost shell the ray reaches (the bin of `h`; `-1` for the core).
    innermost: I,
}

lanewise! {
    impl ShellLine<T, I> => ShellLine<U, J> {
        n: index, h: number, inv_len: number, s_closest: number, innermost: index,
    }
}

impl<R: Real> ShellLine<R, R::Int> {
    /// The line of `ray` against the shells of `axis`, in the lanes of `live`.
    #[inline(always)]
    pub fn of(axis: &ShellAxis, ray: &LocalRay<R>, live: R::Mask) -> Self {
        ShellLine {
            n: R::Int::splat(axis.bins()),
            h: ray.h,
            inv_len: ray.inv_len,
            s_closest: ray.s_closest,
            innermost: bin(axis, ray.h, live),
        }
    }
}

/// The shell family's state along a ray (numbers `T = f64`, indices `I = i32`, masks
/// `M = bool`), along the rays of a packet's lanes (all three the lane type), or as
/// per-lane columns while a packet is set up ([`Column`](crate::frame::lanes::Column)s, masks as `u32` bits).
///
/// The line part `Q` is held by value, or by reference where the scalar walker keeps it in
/// memory (`walk.rs`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Shells<'g, T, I = i32, M = bool, Q = ShellLine<T, I>> {
    axis: &'g ShellAxis,
    /// What the ray's line fixes.
    line: Q,
    /// The current shell (`N` outside the outer sphere).
    idx: I,
    /// Past the closest approach (or turned at the innermost shell): moving out.
    outbound: M,
    /// Local time of the next crossing, `+inf` if none.
    next: T,
    /// The crossing after `next`, computed a step ahead so that its square root is off
    /// the walk's chain of dependent operations.
    after: T,
}

lanewise! {
    impl Shells<'g, T, I, M> => Shells<'g, U, J, N> {
        axis: copy, line: nest, idx: index, outbound: mask, next: number, after: number,
    }
}

impl<'g, R: Real, Q: Borrow<ShellLine<R, R::Int>>> Shells<'g, R, R::Int, R::Mask, Q> {
    /// State at local time `s0` (a point inside or on the outer sphere), in the lanes of
    /// `live`. The state may lag by one crossing within rounding of `s0`; the walker
    /// advances it.
    #[inline(always)]
    pub fn new(axis: &'g ShellAxis, ray: &LocalRay<R>, line: Q, s0: R, live: R::Mask) -> Self {
        let ShellLine { n, innermost, .. } = *line.borrow();
        let p = ray.at(s0);
        let idx = bin(axis, dot(p, p).sqrt(), live).at_least(innermost);
        let outbound = ray.s_closest.le(s0) | idx.eq(innermost);
        // Rounding put a point before the exit outside; lag by one crossing instead.
        let lag = (idx - R::Int::splat(1)).at_least(innermost);
        let idx = R::Int::select(outbound & idx.eq(n), lag, idx);
        let mut shells = Shells {
            axis,
            line,
            idx,
            outbound,
            next: R::splat(f64::INFINITY),
            after: R::splat(f64::INFINITY),
        };
        shells.refresh_where();
        shells
    }

    /// The state after crossing the next shell from `(idx, outbound)`.
    #[inline(always)]
    fn stepped(&self, idx: R::Int, outbound: R::Mask) -> (R::Int, R::Mask) {
        let one = R::Int::splat(1);
        if R::all(outbound) {
            return (idx + one, outbound);
        }
        if R::all(!outbound) {
            let idx = idx - one;
            return (idx, idx.eq(self.line.borrow().innermost));
        }
        let idx = idx + R::Int::select(outbound, one, -one);
        (idx, outbound | idx.eq(self.line.borrow().innermost))
    }

    /// The next crossing from the state `(idx, outbound)`: outward, the shell above `idx`
    /// (none past the outer one); inward, shell `idx` itself. Where every lane moves the
    /// same way (in one ray, always) only that way is computed.
    #[inline(always)]
    fn crossing(&self, idx: R::Int, outbound: R::Mask) -> R {
        let one = R::Int::splat(1);
        let inf = R::splat(f64::INFINITY);
        if R::all(outbound) {
            let gone = !idx.lt(self.line.borrow().n);
            if R::all(gone) {
                return inf;
            }
            return R::select(
                gone,
                inf,
                self.line.borrow().s_closest + self.half_chord(idx + one),
            );
        }
        if R::all(!outbound) {
            return self.line.borrow().s_closest - self.half_chord(idx);
        }
        let gone = outbound & !idx.lt(self.line.borrow().n);
        let half = self.half_chord(R::Int::select(outbound, idx + one, idx));
        let crossing = R::select(
            outbound,
            self.line.borrow().s_closest + half,
            self.line.borrow().s_closest - half,
        );
        R::select(gone, inf, crossing)
    }

    /// Half the chord of shell `k`, in local time: `sqrt(r_k^2 - h^2) / |d|`. Never
    /// negative in f64 (`r_k > h`); f32 rounding may put `h` past `r_k`, where the shell
    /// is taken as touched at the closest approach.
    #[inline(always)]
    fn half_chord(&self, k: R::Int) -> R {
        let r = self.radius(k);
        ((r - self.line.borrow().h) * (r + self.line.borrow().h))
            .max(R::splat(0.0))
            .sqrt()
            * self.line.borrow().inv_len
    }

    /// `radii[k]`.
    #[inline(always)]
    fn radius(&self, k: R::Int) -> R {
        match self.axis.uniform {
            // Lanes recompute uniform radii, a gather costing more than the arithmetic:
            // f64 lanes repeat the table's expression, bit for bit; f32 lanes, which round
            // every radius anyway, take the shorter chain of one multiply-add.
            Some(u) if R::WIDTH > 1 && R::DOUBLE => {
                let wk = R::splat(u.width) * k.to_real();
                let q = match u.inv_n {
                    Some(inv_n) => wk * R::splat(inv_n),
                    None => wk / R::splat(u.n),
                };
                let r = (R::splat(u.lo) + q) * R::splat(u.scale);
                R::select(k.eq(self.line.borrow().n), R::splat(u.outer), r)
            }
            Some(u) if R::WIDTH > 1 => {
                let r = k.to_real() * R::splat(u.step) + R::splat(u.lo_scaled);
                R::select(k.eq(self.line.borrow().n), R::splat(u.outer), r)
            }
            _ => self.axis.radii.at(k),
        }
    }

    /// Crosses the next shell where `mask` holds.
    #[inline(always)]
    fn advance_where(&mut self, mask: R::Mask) {
        let (idx, outbound) = self.stepped(self.idx, self.outbound);
        self.idx = R::Int::select(mask, idx, self.idx);
        self.outbound = R::select_mask(mask, outbound, self.outbound);
        if R::WIDTH == 1 {
            // One ray has no lanes to keep busy while a crossing is computed.
            self.next = self.crossing(self.idx, self.outbound);
            return;
        }
        self.next = R::select(mask, self.after, self.next);
        let (idx, outbound) = self.stepped(self.idx, self.outbound);
        self.after = R::select(mask, self.crossing(idx, outbound), self.after);
    }

    /// Computes `next` and `after` from the rest of the state.
    #[inline(always)]
    fn refresh_where(&mut self) {
        self.next = self.crossing(self.idx, self.outbound);
        self.look_ahead();
    }

    /// Computes `after` from the rest of the state.
    #[inline(always)]
    fn look_ahead(&mut self) {
        let (idx, outbound) = self.stepped(self.idx, self.outbound);
        self.after = self.crossing(idx, outbound);
    }
}

/// Shell of radius `r` in the lanes of `live` (others unspecified): `-1` in the hollow
/// core, `N` at or outside the outer sphere.
#[inline(always)]
fn bin<R: Real>(axis: &ShellAxis, r: R, live: R::Mask) -> R::Int {
    match axis.uniform {
        // The bin the uniform spacing predicts, settled against the radii.
        Some(u) => {
            let guess = (r * R::splat(u.bins_per_unit) - R::splat(u.bins_below)).floor();
            search_from(&axis.radii, r, guess.to_int(), live)
        }
        None => R::search(&axis.radii, r, live),
    }
}

impl<'g, L: Lanes> Shells<'g, L, L::Int, L> {
    /// Every live lane of `fr` takes the state [`Shells::new`] gives at its start, brought
    /// to the start as the scalar walker's `start` does: computed in lanes of `G`, so that
    /// each lane's state is the scalar walker's own.
    pub fn start<G: Lanes>(axis: &'g ShellAxis, fr: &Frames) -> Self {
        let unset: Shells<f64> = Shells {
            axis,
            line: ShellLine {
                n: axis.bins(),
                h: 0.0,
                inv_len: 1.0,
                s_closest: 0.0,
                innermost: 0,
            },
            idx: axis.bins(),
            outbound: false,
            next: f64::INFINITY,
            after: f64::INFINITY,
        };
        super::start::<_, _, G, L>(&unset, fr, |walk, m| {
            let line = ShellLine::of(axis, &walk.local, m);
            Shells::new(axis, &walk.local, line, walk.s_start, m)
        })
    }
}

impl<Q: Borrow<ShellLine<f64>>> Family for Shells<'_, f64, i32, bool, Q> {
    #[inline(always)]
    fn next(&self) -> f64 {
        self.next
    }

    #[inline(always)]
    fn advance(&mut self) {
        self.advance_where(true);
    }

    fn refresh(&mut self) {
        self.refresh_where();
    }

    #[inline(always)]
    fn bin(&self) -> i32 {
        self.idx
    }

    #[inline(always)]
    fn bins(&self) -> i32 {
        self.line.borrow().n
    }
}

impl<'g, L: Lanes> LaneFamily<L> for Shells<'g, L, L::Int, L> {
    type Scalar = Shells<'g, f64>;

    fn lane(&self, i: usize) -> Shells<'g, f64> {
        let mut shells: Self::Scalar = super::lane_of(self, i);
        // The crossing after the pending one in f64 (f32 lanes rounded it).
        shells.look_ahead();
        shells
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
        self.idx.to_real()
    }

    #[inline(always)]
    fn count(&self) -> f64 {
        self.axis.bins() as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::prepare;
    use crate::grid::fixtures::{four_shells, past_the_centre};

    #[test]
    fn refresh_recomputes_the_pending_crossings_from_the_rest_of_the_state() {
        // As a state taken over from single-precision lanes needs: its pending crossing
        // time rounded, the shell and direction kept. (A single ray keeps no crossing
        // after the next one.)
        let grid = four_shells();
        let p = prepare(&grid.frame, &past_the_centre(f64::INFINITY))
            .unwrap()
            .unwrap();
        let line = ShellLine::of(&grid.shells, &p.local, true);
        let mut shells = Shells::new(&grid.shells, &p.local, &line, p.s_start, true);
        // In through four shells and out through three.
        for step in 0..7 {
            let next = shells.next;
            assert!(next.is_finite(), "step {step}");
            shells.next = next as f32 as f64 + 1e-3;
            shells.refresh();
            assert_eq!(shells.next.to_bits(), next.to_bits(), "step {step}");
            shells.advance();
        }
    }
}
