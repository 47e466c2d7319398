//! Ray frames: a ray moved into its grid's local frame, where the families compute.
//!
//! The local frame has the grid's centre at the origin and lengths scaled by a power of
//! two (exact) so that the outer radius lies in `[0.5, 1)`; the ray is re-based at its
//! point of closest approach to the centre, computed with cross products evaluated by
//! fused multiply-adds (no cancellation), and its direction scaled by a power of two into
//! `[1, 2)` in its largest component. Local time `s` maps to ray time
//! `(tau_closest + s) * time_scale`.
//!
//! * [`prepare`]: one ray's frame, clipped to the outer sphere and to `[t_begin, t_end]`,
//!   with its event tolerance (the scalar walker's set-up).
//! * `lanes.rs`: the same for the rays of a packet, computed in `f64` lanes with the same
//!   operations, so that each lane gets exactly the scalar result.
//!
//! # Tolerance
//! Two crossings are simultaneous when they differ by at most
//! `EVENT_TOLERANCE * r_max / |d| + TIME_RESOLUTION * |t_closest|` in the ray's own time
//! units, with `t_closest` the time of closest approach to the centre: 32 ulps of the time
//! the ray takes to cross the grid's radius, plus two ulps of `t` itself (so that distinct
//! crossings stay distinct once rounded to f64 times).

pub(crate) mod lanes;

use crate::lanewise::lanewise;
use crate::ray::{Ray, WalkError};
use crate::simd::Real;
use crate::simd::exact::{PLAIN_POW2, cross_accurate, exponent, pow2, scale_pow2};
use glam::DVec3;

/// Relative event tolerance: crossings closer than
/// `EVENT_TOLERANCE * r_max / |d| + TIME_RESOLUTION * |t_closest|` are one transition.
pub const EVENT_TOLERANCE: f64 = 32.0 * f64::EPSILON;

/// Relative resolution of ray times: `TIME_RESOLUTION * |t|` is about two ulps of `t`, so
/// crossings farther apart than that stay distinct once rounded to f64 times. A ray whose
/// whole chord through the grid is below `TIME_RESOLUTION * |t_closest|` cannot be resolved
/// and is an error ([`WalkError::OutOfRange`]), not a miss.
pub const TIME_RESOLUTION: f64 = 4.0 * f64::EPSILON;

/// What a ray's local frame needs of its grid.
#[derive(Clone, Copy, Debug)]
pub(crate) struct GridFrame {
    /// The grid's centre.
    pub center: DVec3,
    /// Lengths times `2^scale_exp` are grid units.
    pub scale_exp: i32,
    /// The outer radius in grid units, in `[0.5, 1)`.
    pub outer: f64,
}

impl GridFrame {
    /// The frame of a grid of centre `center` and outer radius `r_max > 0`.
    pub fn new(center: DVec3, r_max: f64) -> Self {
        let scale_exp = -(exponent(r_max) + 1);
        GridFrame {
            center,
            scale_exp,
            outer: scale_pow2(r_max, scale_exp),
        }
    }
}

/// A ray in grid-local coordinates (centre at the origin, outer radius in `[0.5, 1)`),
/// re-based at its closest approach to the centre. Positions along it are
/// `foot + s * dir`, local time `s`. `T` is `f64` for one ray, a lane type for a packet's
/// group of rays, or a column of per-lane values while a packet is set up.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LocalRay<T> {
    /// Closest point to the centre, computed without cancellation (cross products).
    pub foot: [T; 3],
    /// Direction, scaled by a power of two so its largest component lies in `[1, 2)`.
    pub dir: [T; 3],
    /// `dir . dir`.
    pub a: T,
    /// `1 / |dir|`.
    pub inv_len: T,
    /// `foot . dir` (zero up to rounding).
    pub b: T,
    /// Local time of closest approach, `-b / a` (zero up to rounding).
    pub s_closest: T,
    /// Impact distance `|foot|`.
    pub h: T,
}

lanewise! {
    impl LocalRay<T> => LocalRay<U> {
        foot: numbers, dir: numbers, a: number, inv_len: number, b: number,
        s_closest: number, h: number,
    }
}

impl<R: Real> LocalRay<R> {
    /// The local ray of a ray whose origin lies at `q` (grid units, relative to the
    /// centre) with the direction terms `dir`, `a`, `inv_len` ([`DirectionTerms`]), and
    /// its local time of closest approach to the centre, `tau_closest`, counted from the
    /// origin.
    #[inline(always)]
    pub fn new(q: [R; 3], dir: [R; 3], a: R, inv_len: R) -> (Self, R) {
        let w = cross_accurate(dir, cross_accurate(q, dir));
        let foot = [w[0] / a, w[1] / a, w[2] / a];
        let tau_closest = -dot(q, dir) / a;
        let b = dot(foot, dir);
        let ray = LocalRay {
            foot,
            dir,
            a,
            inv_len,
            b,
            s_closest: -b / a,
            h: dot(foot, foot).sqrt(),
        };
        (ray, tau_closest)
    }

    /// Point at local time `s`.
    #[inline(always)]
    pub fn at(&self, s: R) -> [R; 3] {
        std::array::from_fn(|k| self.foot[k] + self.dir[k] * s)
    }
}

/// `u . v`, summed in the order x, y, z (as `glam`'s).
#[inline(always)]
pub(crate) fn dot<R: Real>(u: [R; 3], v: [R; 3]) -> R {
    u[0] * v[0] + u[1] * v[1] + u[2] * v[2]
}

/// A ray prepared for the families: local frame, time conversion, clipped range. `T` and
/// `M` as for [`LocalRay`]: numbers and masks (`f64` and `bool` for one ray).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Prepared<T, M = bool> {
    pub local: LocalRay<T>,
    /// Local time `s` maps to ray time `(tau_closest + s) * time_scale`.
    pub tau_closest: T,
    pub time_scale: T,
    /// Local start of the walk: `t_begin`, or the entry into the outer sphere if later.
    pub s_start: T,
    /// Whether the walk starts at `t_begin` itself (rather than at the entry).
    pub starts_at_begin: M,
    /// Local end of the walk (`+inf` for `t_end = inf`).
    pub s_end: T,
    /// Event tolerance in local time.
    pub tol: T,
    pub t_begin: T,
    pub t_end: T,
}

lanewise! {
    impl Prepared<T, M> => Prepared<U, N> {
        local: nest, tau_closest: number, time_scale: number, s_start: number,
        starts_at_begin: mask, s_end: number, tol: number, t_begin: number, t_end: number,
    }
}

impl Prepared<f64> {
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

/// The event tolerance in local time of a ray with the given `inv_len` and
/// `tau_closest` (see the module documentation).
#[inline(always)]
pub(crate) fn tolerance<R: Real>(grid: &GridFrame, inv_len: R, tau_closest: R) -> R {
    R::splat(EVENT_TOLERANCE * grid.outer) * inv_len + R::splat(TIME_RESOLUTION) * tau_closest.abs()
}

/// A ray's walk clipped to the outer sphere and to its time range, in local time, with
/// the reasons it may have none.
pub(crate) struct Clip<R: Real> {
    /// Where the walk starts: `t_begin`, or the entry into the outer sphere if later.
    pub s_start: R,
    /// Where the walk ends (`+inf` for `t_end = inf`; the exit may come first).
    pub s_end: R,
    /// Whether the walk starts at `t_begin` itself: an entry within the tolerance after
    /// `t_begin` counts as at `t_begin`.
    pub starts_at_begin: R::Mask,
    /// The ray misses the outer sphere (or only touches it).
    pub miss: R::Mask,
    /// The grid's chord is below the resolution of f64 times this far along the ray (an
    /// error where the ray does not miss).
    pub unresolved: R::Mask,
    /// The walked range holds no time inside the sphere.
    pub empty: R::Mask,
    /// The walk's first or last ray time overflows (an error where there is a walk).
    pub overflow: R::Mask,
}

impl<R: Real> Clip<R> {
    /// Clips the walk of `ray` (closest approach at `tau_closest`, tolerance `tol`) over
    /// the local times `tau_begin..tau_end` counted from its origin to `grid`'s outer
    /// sphere; `time_scale` converts local to ray times.
    #[inline(always)]
    pub fn new(
        grid: &GridFrame,
        ray: &LocalRay<R>,
        [tau_closest, tol, time_scale]: [R; 3],
        [tau_begin, tau_end]: [R; 2],
    ) -> Self {
        let r = R::splat(grid.outer);
        let h = ray.h;
        let half = ((r - h) * (r + h)).sqrt() * ray.inv_len;
        let (s_in, s_out) = (ray.s_closest - half, ray.s_closest + half);
        let s_begin = tau_begin - tau_closest;
        let s_end = tau_end - tau_closest;
        let s_start = R::select(s_begin.lt(s_in), s_in, s_begin);
        // The walk's times lie between its start and its end or the exit.
        let time = |s: R| (tau_closest + s) * time_scale;
        Clip {
            s_start,
            s_end,
            starts_at_begin: s_in.le(s_begin + tol),
            miss: r.le(h),
            unresolved: (s_out - s_in).le(R::splat(TIME_RESOLUTION) * tau_closest.abs()),
            empty: s_out.le(s_start + tol) | (s_end - tol).le(s_start),
            overflow: !time(s_start).is_finite() | !time(s_out.min(s_end)).is_finite(),
        }
    }
}

/// Validates `ray` and maps it into the local frame of `grid`. `Ok(None)`: it visits
/// nothing.
pub(crate) fn prepare(grid: &GridFrame, ray: &Ray) -> Result<Option<Prepared<f64>>, WalkError> {
    prepare_with(grid, ray, &DirectionTerms::new(grid, ray.direction))
}

/// [`prepare`] with the direction's terms computed already (`terms` must be those of
/// `ray.direction`: rays of one direction share them).
pub(crate) fn prepare_with(
    grid: &GridFrame,
    ray: &Ray,
    terms: &DirectionTerms,
) -> Result<Option<Prepared<f64>>, WalkError> {
    let (local, tau_closest, tol) = local_frame(grid, ray, terms)?;
    let (time_scale, to_local) = (terms.time_scale, terms.to_local);
    let times = [ray.t_begin * to_local, ray.t_end * to_local];
    let clip = Clip::new(grid, &local, [tau_closest, tol, time_scale], times);
    if clip.miss {
        return Ok(None);
    }
    if clip.unresolved {
        return Err(WalkError::OutOfRange);
    }
    if clip.empty {
        return Ok(None);
    }
    // Ray times beyond the double range (a tiny direction far from the grid, say) cannot
    // be reported: an error, not a miss.
    if clip.overflow {
        return Err(WalkError::OutOfRange);
    }
    Ok(Some(Prepared {
        local,
        tau_closest,
        time_scale,
        s_start: clip.s_start,
        starts_at_begin: clip.starts_at_begin,
        s_end: clip.s_end,
        tol,
        t_begin: ray.t_begin,
        t_end: ray.t_end,
    }))
}

/// The terms of a ray's local frame that depend on its direction alone, computed once
/// for all the rays of an orthographic packet.
#[derive(Clone, Copy, Debug)]
pub(crate) struct DirectionTerms {
    /// The direction scaled by a power of two into `[1, 2)` in its largest component.
    pub dir: DVec3,
    /// Exponent of the time scale: local time = ray time * 2^(-k_t).
    pub k_t: i32,
    /// `2^k_t` and `2^-k_t`, where `k_t` lies within `+-1000` (else 1).
    pub time_scale: f64,
    pub to_local: f64,
    /// `dir . dir`.
    pub a: f64,
    /// `1 / |dir|`.
    pub inv_len: f64,
}

impl DirectionTerms {
    /// The terms of `direction` in `grid` (meaningful for a finite, non-zero direction;
    /// any other gives placeholder terms, for a ray that validation rejects).
    pub fn new(grid: &GridFrame, d: DVec3) -> Self {
        let largest = d.abs().max_element();
        if !(largest.is_finite() && largest > 0.0) {
            return DirectionTerms {
                dir: DVec3::X,
                k_t: 0,
                time_scale: 1.0,
                to_local: 1.0,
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
        let k_t = -(e_d + grid.scale_exp);
        let in_range = PLAIN_POW2.contains(&k_t);
        DirectionTerms {
            dir,
            k_t,
            time_scale: if in_range { pow2(k_t) } else { 1.0 },
            to_local: if in_range { pow2(-k_t) } else { 1.0 },
            a,
            inv_len: 1.0 / a.sqrt(),
        }
    }

    /// Whether local and ray times convert by `2^+-k_t` within the exponent range.
    pub fn in_range(&self) -> bool {
        PLAIN_POW2.contains(&self.k_t)
    }
}

/// The event tolerance for `ray` in `grid`, in the ray's own time units (see the module
/// documentation).
pub(crate) fn time_tolerance(grid: &GridFrame, ray: &Ray) -> Result<f64, WalkError> {
    let terms = DirectionTerms::new(grid, ray.direction);
    let (_, _, tol) = local_frame(grid, ray, &terms)?;
    Ok(tol * terms.time_scale)
}

/// The local frame of `ray` in `grid`, with the direction's terms computed already:
/// local ray, `tau_closest` and tolerance.
#[inline]
fn local_frame(
    grid: &GridFrame,
    ray: &Ray,
    terms: &DirectionTerms,
) -> Result<(LocalRay<f64>, f64, f64), WalkError> {
    ray.validate()?;
    // Scalar only: grids beyond 2^1000 in scale need the exact scaling's loop, which
    // packets leave to this code.
    let ks = grid.scale_exp;
    let rel = ray.origin - grid.center;
    let q = [
        scale_pow2(rel.x, ks),
        scale_pow2(rel.y, ks),
        scale_pow2(rel.z, ks),
    ];
    if !terms.in_range() || !q.iter().all(|x| x.is_finite()) {
        return Err(WalkError::OutOfRange);
    }
    let (local, tau_closest) = LocalRay::new(q, terms.dir.to_array(), terms.a, terms.inv_len);
    if !local.foot.iter().all(|x| x.is_finite()) || !tau_closest.is_finite() {
        return Err(WalkError::OutOfRange);
    }
    Ok((
        local,
        tau_closest,
        tolerance(grid, terms.inv_len, tau_closest),
    ))
}
