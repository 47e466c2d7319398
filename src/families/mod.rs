//! Boundary families: each knows the geometry of one kind of boundary surface, the bin of a
//! point, and the next crossing along a ray. The walker knows none of this.
//!
//! All families work on a [`LocalRay`](crate::frame::LocalRay): the ray re-based to its
//! point of closest approach to the centre and scaled so that the outer radius lies in
//! `[0.5, 1)`. Positions along it are `foot + s * dir`, local time `s`. They read their
//! edges from the grid's precomputed axes (`crate::grid`).

pub(crate) mod cones;
pub(crate) mod fans;
pub(crate) mod shells;
pub(crate) mod whole;

use crate::frame::Prepared;
use crate::frame::lanes::{Column, Frames};
use crate::lanewise::Lanewise;
use crate::simd::{Int, Lanes, MAX_LANES};

/// One boundary family's state along one ray.
///
/// A family holds its current bin (`0..bins()` inside, anything else outside) and the local
/// time of its next crossing (`+inf` if none). Its crossing times are non-decreasing up to
/// rounding, and it never reports more crossings than its bin count allows.
pub(crate) trait Family {
    /// Local time of the next crossing, `+inf` if there is none.
    fn next(&self) -> f64;
    /// Cross the next boundary: update the bin and compute the following crossing.
    fn advance(&mut self);
    /// The current bin; inside the family's range iff `0 <= bin < bins`.
    fn bin(&self) -> i32;
    /// Number of bins.
    fn bins(&self) -> i32;
    /// Whether the current bin is inside the family's range.
    #[inline]
    fn inside(&self) -> bool {
        (self.bin() as u32) < self.bins() as u32
    }
    /// Recomputes the next crossing from the rest of the state (for a state taken over
    /// from single-precision lanes, whose pending crossing time was rounded to f32).
    fn refresh(&mut self);
    /// Outside the range with no crossing left: the ray never comes back.
    #[inline]
    fn gone(&self) -> bool {
        !self.inside() && self.next() == f64::INFINITY
    }
    /// Crosses every boundary up to local time `lim`, counting the crossings in `steps`
    /// (through the reference: returning a count compiled the scalar walker's loop
    /// worse).
    #[inline(always)]
    fn settle(&mut self, lim: f64, steps: &mut usize) {
        while self.next() <= lim {
            self.advance();
            *steps += 1;
        }
    }
}

/// One boundary family's state for the lanes of a packet: the
/// same crossings as [`Family`], for every lane at once.
pub(crate) trait LaneFamily<L: Lanes> {
    /// The scalar family with the same state.
    type Scalar: Family;
    /// Lane `i`'s state as the scalar family (to finish a lane with the scalar walker).
    fn lane(&self, i: usize) -> Self::Scalar;
    /// Local time of each lane's next crossing (`+inf` if none).
    fn next(&self) -> L;
    /// Crosses the next boundary in the lanes of `mask` (`bits`: the same lanes as bits).
    fn advance(&mut self, mask: L, bits: u32);
    /// Every lane's current bin (whole numbers; inside the range iff in `0..count`).
    fn bins(&self) -> L;
    /// Number of bins.
    fn count(&self) -> f64;
    /// Whether every bin the family can report is inside its range (a full circle of
    /// fans), so that the walker need not test it.
    fn always_inside(&self) -> bool {
        false
    }
    /// Crosses every boundary up to `lim` in the lanes of the mask `active`; returns the
    /// number of crossings.
    #[inline(always)]
    fn settle(&mut self, lim: L, active: L) -> usize {
        let mut steps = 0;
        loop {
            let m = self.next().le(lim) & active;
            let bits = L::bits(m);
            if bits == 0 {
                return steps;
            }
            self.advance(m, bits);
            steps += bits.count_ones() as usize;
        }
    }
}

/// A family's state in every live lane of `fr`, as lanes of `L`, each lane's the scalar
/// walker's own: `new` gives the state of a group of `G` lanes at its start (its walks, and
/// the mask of its live lanes), which is brought to the start (settled within the walk's
/// tolerance) as the scalar walker's `start` does and stored lane by lane. Lanes that are
/// not live keep `unset`'s numbers and indices, and false masks.
#[inline(always)]
pub(crate) fn start<S, C, G, L>(
    unset: &S,
    fr: &Frames,
    new: impl Fn(&Prepared<G, G>, G) -> C::To<G, G::Int, G>,
) -> C::To<L, L::Int, L>
where
    S: Lanewise<f64, i32, bool, To<Column, Column, u32> = C>,
    C: Lanewise<Column, Column, u32>,
    C::To<G, G::Int, G>: LaneFamily<G>,
    G: Lanes,
    L: Lanes,
{
    let mut columns: C = unset.map(|&x| [x; MAX_LANES], |&i| [i as f64; MAX_LANES], |_| 0u32);
    for o in (0..fr.count).step_by(G::WIDTH) {
        let live = fr.live_in::<G>(o);
        if live == 0 {
            continue;
        }
        let m = G::mask(live);
        let walk = fr.group::<G>(o);
        let mut state = new(&walk, m);
        state.settle(walk.s_start + walk.tol, m);
        columns.zip_with(
            &state,
            |c, &x| x.store_where(m, &mut c[o..]),
            |c, &i| i.to_real().store_where(m, &mut c[o..]),
            |bits, &b| *bits |= (G::bits(b) & live) << o,
        );
    }
    columns.map(
        |c| L::load(c),
        |c| L::load(c).to_int(),
        |&bits| L::mask(bits),
    )
}

/// Lane `i` of a packet's family state, as the scalar walker's state.
#[inline(always)]
pub(crate) fn lane_of<S, L>(state: &S, i: usize) -> S::To<f64, i32, bool>
where
    S: Lanewise<L, L::Int, L>,
    L: Lanes,
{
    let index = |k: &L::Int| k.to_real().lane(i) as i32;
    state.map(|x| x.lane(i), index, |m| m.lane_set(i))
}
