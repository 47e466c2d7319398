//! The scalar walker: the reference every other kernel is tested against.
//!
//! # Semantics (SPEC section 2)
//! The walk reports, in order of `t`, the maximal intervals of positive length of
//! `[t_begin, t_end]` on which the ray lies inside one voxel. Each boundary family
//! (shells, fans, cones) keeps the local time of its next crossing; the walker takes the
//! earliest, then lets *every* family whose next crossing lies within the event tolerance
//! of it cross too. So simultaneous crossings (through the centre, where a shell meets a
//! plane, ...) are one transition and no sliver shorter than the tolerance is reported.
//! Crossings within the tolerance after `t_begin` count as at `t_begin` (a ray starting on
//! a boundary belongs to the voxel it moves into), and within the tolerance before `t_end`
//! as at `t_end`.
//!
//! # Numerics
//! * Everything is relative to the centre and scaled by powers of two (exact), so any
//!   direction magnitude and grid size works; times are rescaled exactly on output.
//! * The ray is re-based at its closest approach, computed with cross products evaluated
//!   by fused multiply-adds (no cancellation), so rays from far away (1e12 radii) keep the
//!   digits that matter; their reported times are rounded to the ulp of `t` as any f64 is.
//! * Interval ends are shared values: `t_exit` of one visit is bit for bit the `t_enter`
//!   of the next when they touch.

use crate::families::Family;
use crate::families::cones::Cone;
use crate::families::fans::{Fan, FanLine};
use crate::families::shells::{ShellLine, Shells};
use crate::families::whole::Whole;
use crate::frame::{self, Prepared, prepare};
use crate::grid::cone_axis::ConeAxis;
use crate::grid::fan_axis::FanAxis;
use crate::grid::{PolarAxis, SphericalGrid};
use crate::ray::{Ray, WalkError};
use crate::simd::exact::{max, min};
use crate::voxel::{Visit, VoxelIndex};

impl SphericalGrid {
    /// Walks `ray` through the grid, calling `visit` for every voxel interval in order.
    /// Allocates nothing.
    ///
    /// ```
    /// use spherical_traversal::{Convention, Edges, Ray, SphericalGrid};
    /// use glam::DVec3;
    /// use std::f64::consts::TAU;
    ///
    /// let grid = SphericalGrid::builder(Convention::Seed)
    ///     .radial(Edges::uniform(0.0, 10.0, 4))
    ///     .polar(Edges::uniform(0.0, TAU, 4))
    ///     .azimuthal(Edges::uniform(0.0, TAU, 4))
    ///     .build()?;
    /// let ray = Ray::with_range(DVec3::splat(-13.0), DVec3::ONE, 0.0, 30.0);
    /// let mut length = 0.0;
    /// grid.walk(&ray, |v| length += v.t_exit - v.t_enter)?;
    /// assert!((length - 20.0 / 3f64.sqrt()).abs() < 1e-12);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn walk<F: FnMut(Visit)>(&self, ray: &Ray, mut visit: F) -> Result<(), WalkError> {
        let Some(p) = prepare(&self.frame, ray)? else {
            return Ok(());
        };
        self.walk_prepared(&p, &mut visit)
    }

    /// [`SphericalGrid::walk`], stopping after the first visit for which `visit` returns
    /// `false` (an integrator whose line's state is final).
    pub(crate) fn walk_while<F: FnMut(Visit) -> bool>(
        &self,
        ray: &Ray,
        mut visit: F,
    ) -> Result<(), WalkError> {
        let Some(p) = prepare(&self.frame, ray)? else {
            return Ok(());
        };
        self.walk_prepared(&p, &mut visit)
    }

    /// Walks `ray` and returns its visits.
    pub fn walk_vec(&self, ray: &Ray) -> Result<Vec<Visit>, WalkError> {
        let mut out = Vec::new();
        self.walk(ray, |v| out.push(v))?;
        Ok(out)
    }

    /// Walks `ray` and appends its visits to `out` (left as it was on error).
    pub fn walk_into(&self, ray: &Ray, out: &mut Vec<Visit>) -> Result<(), WalkError> {
        let len = out.len();
        let result = self.walk(ray, |v| out.push(v));
        if result.is_err() {
            out.truncate(len);
        }
        result
    }

    /// The event tolerance for `ray`, in its own time units: crossings closer than this are
    /// one transition.
    ///
    /// All crossing times are computed in grid-local time, where the outer radius is
    /// about 1. Two crossings are simultaneous when they differ by at most
    /// `EVENT_TOLERANCE * r_max / |d| + TIME_RESOLUTION * |t_closest|` in the ray's own
    /// time units, with `t_closest` the time of closest approach to the centre: 32 ulps of
    /// the time the ray takes to cross the grid's radius, plus two ulps of `t` itself (so
    /// that distinct crossings stay distinct once rounded to f64 times). Far along a ray
    /// (`|t|` large against `r_max / |d|`) the second term dominates: visits shorter than
    /// it cannot be represented in f64 times and are merged.
    pub fn time_tolerance(&self, ray: &Ray) -> Result<f64, WalkError> {
        frame::time_tolerance(&self.frame, ray)
    }

    /// The walk of `p`, with the families the grid needs: an angular axis of one bin over
    /// its whole range has no boundary, and its family is left out ([`Whole`]).
    #[inline(always)]
    pub(crate) fn walk_prepared<C: Flow, F: FnMut(Visit) -> C>(
        &self,
        p: &Prepared<f64>,
        visit: &mut F,
    ) -> Result<(), WalkError> {
        if self.azimuthal.whole {
            return self.walk_without_azimuth(p, visit);
        }
        match &self.polar {
            PolarAxis::Fan(axis) => self.walk_fans::<true, C, F>(axis, p, visit),
            PolarAxis::Cone(axis) => self.walk_cones::<true, C, F>(axis, p, visit),
        }
    }

    /// The walk of `p` through a grid whose azimuthal axis is whole, a function of its
    /// own: inlined into the general walk, it cost that walk's set-up a few per cent more
    /// instructions (docs/performance-notes.md).
    #[inline(never)]
    fn walk_without_azimuth<C: Flow, F: FnMut(Visit) -> C>(
        &self,
        p: &Prepared<f64>,
        visit: &mut F,
    ) -> Result<(), WalkError> {
        if self.polar.is_whole() {
            return self.walk_shells(p, visit);
        }
        match &self.polar {
            PolarAxis::Fan(axis) => self.walk_fans::<false, C, F>(axis, p, visit),
            PolarAxis::Cone(axis) => self.walk_cones::<false, C, F>(axis, p, visit),
        }
    }

    /// The walk of `p` with polar fans (and azimuthal fans if `AZIMUTHAL`).
    #[inline(always)]
    fn walk_fans<const AZIMUTHAL: bool, C: Flow, F: FnMut(Visit) -> C>(
        &self,
        axis: &FanAxis,
        p: &Prepared<f64>,
        visit: &mut F,
    ) -> Result<(), WalkError> {
        let line = FanLine::of(axis, &p.local);
        self.walk_with::<AZIMUTHAL, _, _, _>(p, visit, |s0| {
            Fan::new(axis, in_memory(&line), s0, true)
        })
    }

    /// The walk of `p` with cones (and azimuthal fans if `AZIMUTHAL`), a function of its
    /// own: inlined beside the fans' walk, the register allocator spilled more of that
    /// walk's loop state.
    #[inline(never)]
    fn walk_cones<const AZIMUTHAL: bool, C: Flow, F: FnMut(Visit) -> C>(
        &self,
        axis: &ConeAxis,
        p: &Prepared<f64>,
        visit: &mut F,
    ) -> Result<(), WalkError> {
        self.walk_with::<AZIMUTHAL, _, _, _>(p, visit, |s0| Cone::new(axis, &p.local, s0, true))
    }

    /// The walk of `p` through shells alone (both angular axes whole), a function of its
    /// own for the same reason as [`SphericalGrid::walk_cones`].
    #[inline(never)]
    fn walk_shells<C: Flow, F: FnMut(Visit) -> C>(
        &self,
        p: &Prepared<f64>,
        visit: &mut F,
    ) -> Result<(), WalkError> {
        self.walk_with::<false, _, _, _>(p, visit, |_| Whole)
    }

    /// The walk of `p` with the polar family `polar` makes, and the azimuthal fans if
    /// `AZIMUTHAL` (else [`Whole`]).
    #[inline(always)]
    fn walk_with<const AZIMUTHAL: bool, P: Family, C: Flow, F: FnMut(Visit) -> C>(
        &self,
        p: &Prepared<f64>,
        visit: &mut F,
        polar: impl FnOnce(f64) -> P,
    ) -> Result<(), WalkError> {
        let shell_line = ShellLine::of(&self.shells, &p.local, true);
        let shells = Shells::new(
            &self.shells,
            &p.local,
            in_memory(&shell_line),
            p.s_start,
            true,
        );
        if !AZIMUTHAL {
            let polar = polar(p.s_start);
            return run(p, shells, polar, Whole, self.step_limit(), visit);
        }
        let fan_line = FanLine::of(&self.azimuthal, &p.local);
        let azimuthal = Fan::new(&self.azimuthal, in_memory(&fan_line), p.s_start, true);
        let polar = polar(p.s_start);
        run(p, shells, polar, azimuthal, self.step_limit(), visit)
    }

    /// Bound on boundary crossings of one walk (SPEC section 3): each family crosses each
    /// of its edges at most twice.
    pub(crate) fn step_limit(&self) -> usize {
        let [nr, np, na] = self.shape();
        2 * (nr + np + na) + 16
    }
}

/// `x`, behind a reference the optimiser cannot see through: a family's per-ray part (its
/// line), read only in the steps where that family crosses, stays in memory instead of
/// taking registers that the loop's per-step values then lose to the stack. Without it the
/// register allocator kept the lines in registers and the walk ran 10-15% slower
/// (docs/performance-notes.md).
#[inline(always)]
fn in_memory<T>(x: &T) -> &T {
    std::hint::black_box(x)
}

/// Brings freshly made families to the start of the walk: crossings within the tolerance
/// of the start count as at the start. Returns the first interval's `t_enter`, its voxel
/// and whether that voxel is inside the grid.
#[inline(always)]
fn start<S: Family, P: Family, A: Family>(
    p: &Prepared<f64>,
    sh: &mut S,
    po: &mut P,
    az: &mut A,
    steps: &mut usize,
) -> (f64, (i32, i32, i32), bool) {
    let lim = p.s_start + p.tol;
    sh.settle(lim, steps);
    po.settle(lim, steps);
    az.settle(lim, steps);
    let t_enter = p.t_start();
    let cur = (sh.bin(), po.bin(), az.bin());
    (t_enter, cur, sh.inside() & po.inside() & az.inside())
}

/// The walk loop, generic over the polar and azimuthal families.
#[inline(always)]
fn run<P: Family, A: Family, C: Flow, F: FnMut(Visit) -> C>(
    p: &Prepared<f64>,
    mut sh: impl Family,
    mut po: P,
    mut az: A,
    limit: usize,
    visit: &mut F,
) -> Result<(), WalkError> {
    let mut steps = 0usize;
    let (t_enter, cur, inside) = start(p, &mut sh, &mut po, &mut az, &mut steps);
    let state = WalkState {
        s_cur: p.s_start,
        t_enter,
        cur,
        inside,
        steps,
    };
    resume(p, sh, po, az, state, limit, visit)
}

/// Where a walk stands between two steps: what [`resume`] needs besides the families.
#[derive(Clone, Copy, Debug)]
pub(crate) struct WalkState {
    /// Local time of the last transition (or of the start).
    pub s_cur: f64,
    /// Ray time at which the current voxel was entered.
    pub t_enter: f64,
    /// The current voxel's bins.
    pub cur: (i32, i32, i32),
    /// Whether the current voxel is inside the grid.
    pub inside: bool,
    /// Boundary crossings so far.
    pub steps: usize,
}

/// Walks on from `state` to the end: the scalar walker's loop, also used by packets to
/// finish their last lanes.
#[inline(always)]
pub(crate) fn resume<S: Family, P: Family, A: Family, C: Flow, F: FnMut(Visit) -> C>(
    p: &Prepared<f64>,
    mut sh: S,
    mut po: P,
    mut az: A,
    state: WalkState,
    limit: usize,
    visit: &mut F,
) -> Result<(), WalkError> {
    let tol = p.tol;
    let WalkState {
        mut s_cur,
        mut t_enter,
        mut cur,
        mut inside,
        mut steps,
    } = state;
    let s_stop = p.s_end - tol;
    loop {
        if !inside && (sh.gone() || po.gone() || az.gone()) {
            return Ok(());
        }
        let s_next = min(min(sh.next(), po.next()), az.next());
        if s_next >= s_stop {
            if inside {
                if !p.t_end.is_finite() {
                    return Err(WalkError::StepLimit);
                }
                if p.t_end > t_enter {
                    visit(make_visit(cur, t_enter, p.t_end));
                }
            }
            return Ok(());
        }
        let s_e = max(s_next, s_cur);
        let lim = s_e + tol;
        let before = steps;
        sh.settle(lim, &mut steps);
        po.settle(lim, &mut steps);
        az.settle(lim, &mut steps);
        // Some family always crosses at s_next; none can only mean a NaN time, which no
        // state of the scalar families produces (a guard for states taken over from
        // single-precision lanes).
        if steps > limit || steps == before {
            return Err(WalkError::StepLimit);
        }
        s_cur = s_e;
        let new = (sh.bin(), po.bin(), az.bin());
        if new != cur {
            let t_e = p.time(s_e);
            if inside && t_e > t_enter && !visit(make_visit(cur, t_enter, t_e)).walks_on() {
                return Ok(());
            }
            t_enter = t_e;
            cur = new;
            inside = sh.inside() & po.inside() & az.inside();
        }
    }
}

/// What a walk's visit callback returns: `()` (walk on to the end) or `bool` (walk on
/// while `true`).
pub(crate) trait Flow {
    /// Whether the walk goes on after the visit.
    fn walks_on(self) -> bool;
}

impl Flow for () {
    #[inline(always)]
    fn walks_on(self) -> bool {
        true
    }
}

impl Flow for bool {
    #[inline(always)]
    fn walks_on(self) -> bool {
        self
    }
}

#[inline(always)]
pub(crate) fn make_visit(b: (i32, i32, i32), t_enter: f64, t_exit: f64) -> Visit {
    Visit {
        index: VoxelIndex::new(b.0 as u32, b.1 as u32, b.2 as u32),
        t_enter,
        t_exit,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::fixtures::{four_shells, past_the_centre};

    /// The line past the centre, whole, prepared for `grid`.
    fn whole_line(grid: &SphericalGrid) -> Prepared<f64> {
        prepare(&grid.frame, &past_the_centre(f64::INFINITY))
            .unwrap()
            .unwrap()
    }

    /// The line past the centre to its closest approach, prepared for `grid`.
    fn to_the_centre(grid: &SphericalGrid) -> Prepared<f64> {
        prepare(&grid.frame, &past_the_centre(2.0))
            .unwrap()
            .unwrap()
    }

    /// The result and visits of `p`'s walk resumed in voxel `(0, 0, 0)` (inside), entered
    /// at local time `s_cur` (ray time `t_enter`), with `family` as its shells.
    fn resume_in(
        grid: &SphericalGrid,
        p: &Prepared<f64>,
        family: impl Family,
        (s_cur, t_enter): (f64, f64),
    ) -> (Result<(), WalkError>, Vec<Visit>) {
        let state = WalkState {
            s_cur,
            t_enter,
            cur: (0, 0, 0),
            inside: true,
            steps: 0,
        };
        let mut visits = Vec::new();
        let result = resume(
            p,
            family,
            Whole,
            Whole,
            state,
            grid.step_limit(),
            &mut |v: Visit| visits.push(v),
        );
        (result, visits)
    }

    /// The scalar walk of `p` through `grid`'s shells with the step limit `limit`.
    fn walk_with_limit(
        grid: &SphericalGrid,
        p: &Prepared<f64>,
        limit: usize,
    ) -> (Result<(), WalkError>, usize) {
        let line = ShellLine::of(&grid.shells, &p.local, true);
        let shells = Shells::new(&grid.shells, &p.local, &line, p.s_start, true);
        let mut visits = 0;
        let result = run(p, shells, Whole, Whole, limit, &mut |_: Visit| visits += 1);
        (result, visits)
    }

    #[test]
    fn a_walk_ends_with_the_step_limit_error_once_it_crosses_more_edges_than_its_limit() {
        // The line meets each of the four shell radii twice: eight crossings, which a limit
        // of eight allows and one of seven does not.
        let grid = four_shells();
        let p = whole_line(&grid);
        let (result, visits) = walk_with_limit(&grid, &p, grid.step_limit());
        assert_eq!(result, Ok(()));
        assert_eq!(visits, 7, "4 shells in, 3 out (the innermost is one visit)");
        for limit in 0..12 {
            let (result, _) = walk_with_limit(&grid, &p, limit);
            let expected = if limit < 8 {
                Err(WalkError::StepLimit)
            } else {
                Ok(())
            };
            assert_eq!(result, expected, "limit {limit}");
        }
    }

    /// A family whose next crossing is NaN: no scalar family makes one, but a state taken
    /// over from single-precision lanes is checked against it.
    struct NanCrossing;

    impl Family for NanCrossing {
        fn next(&self) -> f64 {
            f64::NAN
        }
        fn advance(&mut self) {}
        fn bin(&self) -> i32 {
            0
        }
        fn bins(&self) -> i32 {
            1
        }
        fn refresh(&mut self) {}
    }

    #[test]
    fn a_walk_whose_next_crossing_is_nan_ends_with_the_step_limit_error_instead_of_looping() {
        let grid = four_shells();
        let p = whole_line(&grid);
        let (result, visits) = resume_in(&grid, &p, NanCrossing, (p.s_start, p.t_start()));
        assert_eq!((result, visits), (Err(WalkError::StepLimit), vec![]));
    }

    /// A family that crosses at the given local times, one bin further each time.
    struct Listed {
        times: Vec<f64>,
        crossed: usize,
    }

    impl Family for Listed {
        fn next(&self) -> f64 {
            self.times
                .get(self.crossed)
                .copied()
                .unwrap_or(f64::INFINITY)
        }
        fn advance(&mut self) {
            self.crossed += 1;
        }
        fn bin(&self) -> i32 {
            self.crossed as i32
        }
        fn bins(&self) -> i32 {
            self.times.len() as i32 + 1
        }
        fn refresh(&mut self) {}
    }

    #[test]
    fn a_crossing_that_a_taken_over_state_has_passed_gives_no_zero_length_visit() {
        // A state taken over from single-precision lanes can have a pending crossing at or
        // before its last transition (the crossing recomputed in f64): it is crossed at that
        // transition, and the voxel it leaves had no length.
        let grid = four_shells();
        let p = to_the_centre(&grid);
        let at = |f: f64| p.s_start + f * (p.s_end - p.s_start);
        let family = Listed {
            times: vec![at(0.4), at(0.7)],
            crossed: 0,
        };
        let (result, visits) = resume_in(&grid, &p, family, (at(0.5), p.time(at(0.5))));
        assert_eq!(result, Ok(()));
        let expected = [
            make_visit((1, 0, 0), p.time(at(0.5)), p.time(at(0.7))),
            make_visit((2, 0, 0), p.time(at(0.7)), p.t_end),
        ];
        assert_eq!(visits, expected);
    }

    #[test]
    fn a_taken_over_state_that_entered_its_voxel_at_the_end_reports_nothing_more() {
        // Single-precision lanes hold their times to the ray's range, so a lane can hand
        // over a voxel entered at `t_end` itself: it has no length.
        let grid = four_shells();
        let p = to_the_centre(&grid);
        let no_crossing = Listed {
            times: vec![],
            crossed: 0,
        };
        let (result, visits) = resume_in(&grid, &p, no_crossing, (p.s_end, p.t_end));
        assert_eq!((result, visits), (Ok(()), vec![]));
    }
}
