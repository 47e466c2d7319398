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
//! # Tolerance
//! All crossing times are computed in grid-local time `s` (see `src/families`) where
//! the outer radius is about 1. Two crossings are simultaneous when they differ by at most
//! `EVENT_TOLERANCE * r_max / |d| + TIME_RESOLUTION * |t_closest|` in the ray's own time
//! units, with `t_closest` the time of closest approach to the centre: 32 ulps of the time
//! the ray takes to cross the grid's radius, plus two ulps of `t` itself (so that distinct
//! crossings stay distinct once rounded to f64 times). [`SphericalGrid::time_tolerance`]
//! returns it. Far along a ray (`|t|` large against `r_max / |d|`) the second term
//! dominates: visits shorter than it cannot be represented in f64 times and are merged.
//!
//! # Numerics
//! * Everything is relative to the centre and scaled by powers of two (exact), so any
//!   direction magnitude and grid size works; times are rescaled exactly on output.
//! * The ray is re-based at its closest approach, computed with cross products evaluated
//!   by fused multiply-adds (no cancellation), so rays from far away (1e12 radii) keep the
//!   digits that matter; their reported times are rounded to the ulp of `t` as any f64 is.
//! * Interval ends are shared values: `t_exit` of one visit is bit for bit the `t_enter`
//!   of the next when they touch.

use crate::families::cones::Cone;
use crate::families::fans::Fan;
use crate::families::shells::Shells;
use crate::families::{Family, LocalRay};
use crate::grid::{PolarAxis, SphericalGrid};
use crate::numeric::{cross_accurate, exponent, max, min, pow2, scale_pow2};
use crate::ray::{Ray, WalkError};
use crate::voxel::{Visit, VoxelIndex};
use glam::DVec3;

/// Relative event tolerance: crossings closer than
/// `EVENT_TOLERANCE * r_max / |d| + TIME_RESOLUTION * |t_closest|` are one transition.
pub const EVENT_TOLERANCE: f64 = 32.0 * f64::EPSILON;

/// Relative resolution of ray times: `TIME_RESOLUTION * |t|` is about two ulps of `t`, so
/// crossings farther apart than that stay distinct once rounded to f64 times. A ray whose
/// whole chord through the grid is below `TIME_RESOLUTION * |t_closest|` cannot be resolved
/// and is an error ([`WalkError::OutOfRange`]), not a miss.
pub const TIME_RESOLUTION: f64 = 4.0 * f64::EPSILON;

/// A ray prepared for the families: local frame, time conversion, clipped range.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Prepared {
    pub local: LocalRay,
    /// Local time `s` maps to ray time `(tau_closest + s) * time_scale`.
    pub tau_closest: f64,
    pub time_scale: f64,
    /// Local start of the walk: `t_begin`, or the entry into the outer sphere if later.
    pub s_start: f64,
    /// Whether the walk starts at `t_begin` itself (rather than at the entry).
    pub starts_at_begin: bool,
    /// Local end of the walk (`+inf` for `t_end = inf`).
    pub s_end: f64,
    /// Event tolerance in local time.
    pub tol: f64,
    pub t_begin: f64,
    pub t_end: f64,
}

impl Prepared {
    /// Ray time of local time `s`.
    #[inline(always)]
    pub fn time(&self, s: f64) -> f64 {
        (self.tau_closest + s) * self.time_scale
    }

    /// Ray time at which the walk begins: `t_begin` itself, or the entry time.
    #[inline(always)]
    pub fn t_start(&self) -> f64 {
        if self.starts_at_begin {
            self.t_begin
        } else {
            self.time(self.s_start)
        }
    }
}

/// Validates `ray` and maps it into `grid`'s local frame. `Ok(None)`: it visits nothing.
pub(crate) fn prepare(grid: &SphericalGrid, ray: &Ray) -> Result<Option<Prepared>, WalkError> {
    prepare_with(grid, ray, &DirectionTerms::new(grid, ray.direction))
}

/// [`prepare`] with the direction's terms computed already (`terms` must be those of
/// `ray.direction`): rays of one direction share them.
pub(crate) fn prepare_with(
    grid: &SphericalGrid,
    ray: &Ray,
    terms: &DirectionTerms,
) -> Result<Option<Prepared>, WalkError> {
    let mut out = None;
    prepare_into(grid, ray, terms, &mut out)?;
    Ok(out)
}

/// [`prepare_with`] writing its result into `out` (left `None` on an error), which a
/// packet's set-up uses for the lanes it leaves to the scalar code.
pub(crate) fn prepare_into(
    grid: &SphericalGrid,
    ray: &Ray,
    terms: &DirectionTerms,
    out: &mut Option<Prepared>,
) -> Result<(), WalkError> {
    *out = None;
    let (local, tau_closest, time_scale, tol) = local_frame_with(grid, ray, terms)?;
    let Some((s_in, s_out)) = grid.shells.span(&local) else {
        return Ok(());
    };
    let tau_begin = scale_pow2(ray.t_begin, -exponent(time_scale));
    let tau_end = scale_pow2(ray.t_end, -exponent(time_scale));
    if s_out - s_in <= TIME_RESOLUTION * tau_closest.abs() {
        // The grid's chord is below the resolution of f64 times this far along the ray.
        return Err(WalkError::OutOfRange);
    }
    let s_begin = tau_begin - tau_closest;
    let s_end = tau_end - tau_closest;
    // An entry within the tolerance after t_begin counts as at t_begin.
    let starts_at_begin = s_begin + tol >= s_in;
    let s_start = max(s_begin, s_in);
    if s_start + tol >= s_out || s_end - tol <= s_start {
        return Ok(());
    }
    // Ray times beyond the double range (a tiny direction far from the grid, say) cannot
    // be reported: an error, not a miss. The walk's times lie between these two.
    let s_last = min(s_end, s_out);
    if !((tau_closest + s_start) * time_scale).is_finite()
        || !((tau_closest + s_last) * time_scale).is_finite()
    {
        return Err(WalkError::OutOfRange);
    }
    *out = Some(Prepared {
        local,
        tau_closest,
        time_scale,
        s_start,
        starts_at_begin,
        s_end,
        tol,
        t_begin: ray.t_begin,
        t_end: ray.t_end,
    });
    Ok(())
}

/// The terms of a ray's local frame that depend on its direction alone, computed once
/// for all the rays of an orthographic packet.
#[derive(Clone, Copy, Debug)]
pub(crate) struct DirectionTerms {
    /// The direction scaled by a power of two into `[1, 2)` in its largest component.
    pub dir: DVec3,
    /// Exponent of the time scale: local time = ray time * 2^(-k_t).
    pub k_t: i32,
    /// `dir . dir`.
    pub a: f64,
    /// `1 / |dir|`.
    pub inv_len: f64,
}

impl DirectionTerms {
    /// The terms of `direction` in `grid` (meaningful for a finite, non-zero direction;
    /// any other gives placeholder terms, for a ray that validation rejects).
    pub fn new(grid: &SphericalGrid, d: DVec3) -> Self {
        let largest = d.abs().max_element();
        if !(largest.is_finite() && largest > 0.0) {
            return DirectionTerms {
                dir: DVec3::X,
                k_t: 0,
                a: 1.0,
                inv_len: 1.0,
            };
        }
        let e_d = exponent(largest);
        let dir = DVec3::new(
            scale_pow2(d.x, -e_d),
            scale_pow2(d.y, -e_d),
            scale_pow2(d.z, -e_d),
        );
        // Grid-unit position at ray time t is q + t * dir * 2^(e_d + ks); local tau = t * 2^(e_d + ks).
        let a = dir.length_squared();
        DirectionTerms {
            dir,
            k_t: -(e_d + grid.scale_exp),
            a,
            inv_len: 1.0 / a.sqrt(),
        }
    }
}

/// The local frame of `ray` in `grid`: local ray, `tau_closest`, time scale, tolerance.
fn local_frame(grid: &SphericalGrid, ray: &Ray) -> Result<(LocalRay, f64, f64, f64), WalkError> {
    local_frame_with(grid, ray, &DirectionTerms::new(grid, ray.direction))
}

/// [`local_frame`] with the direction's terms computed already.
#[inline]
fn local_frame_with(
    grid: &SphericalGrid,
    ray: &Ray,
    terms: &DirectionTerms,
) -> Result<(LocalRay, f64, f64, f64), WalkError> {
    ray.validate()?;
    let ks = grid.scale_exp;
    let rel = ray.origin - grid.center();
    let q = DVec3::new(
        scale_pow2(rel.x, ks),
        scale_pow2(rel.y, ks),
        scale_pow2(rel.z, ks),
    );
    let &DirectionTerms {
        dir,
        k_t,
        a,
        inv_len,
    } = terms;
    if !(-1000..=1000).contains(&k_t) || !q.is_finite() {
        return Err(WalkError::OutOfRange);
    }
    let time_scale = pow2(k_t);
    let foot = cross_accurate(dir, cross_accurate(q, dir)) / a;
    let tau_closest = -q.dot(dir) / a;
    if !foot.is_finite() || !tau_closest.is_finite() {
        return Err(WalkError::OutOfRange);
    }
    let b = foot.dot(dir);
    let local = LocalRay {
        foot,
        dir,
        a,
        inv_len,
        b,
        s_closest: -b / a,
        h: foot.length(),
    };
    let tol = EVENT_TOLERANCE * grid.shells.outer() * inv_len + TIME_RESOLUTION * tau_closest.abs();
    Ok((local, tau_closest, time_scale, tol))
}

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
        let Some(p) = prepare(self, ray)? else {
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
    /// one transition (see the module documentation of the walker).
    pub fn time_tolerance(&self, ray: &Ray) -> Result<f64, WalkError> {
        let (_, _, time_scale, tol) = local_frame(self, ray)?;
        Ok(tol * time_scale)
    }

    pub(crate) fn walk_prepared<F: FnMut(Visit)>(
        &self,
        p: &Prepared,
        visit: &mut F,
    ) -> Result<(), WalkError> {
        let shells = Shells::new(&self.shells, &p.local, p.s_start);
        let azimuthal = Fan::new(&self.azimuthal, &p.local, p.s_start);
        let limit = self.step_limit();
        match &self.polar {
            PolarAxis::Fan(axis) => {
                let polar = Fan::new(axis, &p.local, p.s_start);
                run(p, shells, polar, azimuthal, limit, visit)
            }
            PolarAxis::Cone(axis) => {
                let polar = Cone::new(axis, &p.local, p.s_start);
                run(p, shells, polar, azimuthal, limit, visit)
            }
        }
    }

    /// Bound on boundary crossings of one walk (SPEC section 3): each family crosses each
    /// of its edges at most twice.
    pub(crate) fn step_limit(&self) -> usize {
        let [nr, np, na] = self.shape();
        2 * (nr + np + na) + 16
    }
}

/// Crosses every boundary of `f` up to local time `lim`.
#[inline(always)]
pub(crate) fn settle<T: Family>(f: &mut T, lim: f64, steps: &mut usize) {
    while f.next() <= lim {
        f.advance();
        *steps += 1;
    }
}

/// Brings freshly made families to the start of the walk: crossings within the tolerance
/// of the start count as at the start. Returns the first interval's `t_enter`, its voxel
/// and whether that voxel is inside the grid. Shared by the scalar and packet walkers.
#[inline(always)]
pub(crate) fn start<S: Family, P: Family, A: Family>(
    p: &Prepared,
    sh: &mut S,
    po: &mut P,
    az: &mut A,
    steps: &mut usize,
) -> (f64, (i32, i32, i32), bool) {
    let lim = p.s_start + p.tol;
    settle(sh, lim, steps);
    settle(po, lim, steps);
    settle(az, lim, steps);
    let t_enter = p.t_start();
    let cur = (sh.bin(), po.bin(), az.bin());
    (t_enter, cur, sh.inside() & po.inside() & az.inside())
}

/// The walk loop, generic over the polar and azimuthal families.
#[inline(always)]
fn run<P: Family, A: Family, F: FnMut(Visit)>(
    p: &Prepared,
    mut sh: Shells<'_>,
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
pub(crate) fn resume<S: Family, P: Family, A: Family, F: FnMut(Visit)>(
    p: &Prepared,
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
        settle(&mut sh, lim, &mut steps);
        settle(&mut po, lim, &mut steps);
        settle(&mut az, lim, &mut steps);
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
            if inside && t_e > t_enter {
                visit(make_visit(cur, t_enter, t_e));
            }
            t_enter = t_e;
            cur = new;
            inside = sh.inside() & po.inside() & az.inside();
        }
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
