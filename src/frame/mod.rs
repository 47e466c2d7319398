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

use crate::ray::{Ray, WalkError};
use crate::simd::exact::{cross_accurate, exponent, max, min, pow2, scale_pow2};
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

    /// Local times at which `ray` enters and leaves the outer sphere, or `None` if it
    /// misses (or only touches) it.
    pub fn span(&self, ray: &LocalRay) -> Option<(f64, f64)> {
        let r = self.outer;
        if ray.h >= r {
            return None;
        }
        let half = ((r - ray.h) * (r + ray.h)).sqrt() * ray.inv_len;
        Some((ray.s_closest - half, ray.s_closest + half))
    }
}

/// A ray in grid-local coordinates (centre at the origin, outer radius in `[0.5, 1)`),
/// re-based at its closest approach to the centre. Positions along it are
/// `foot + s * dir`, local time `s`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LocalRay {
    /// Closest point to the centre, computed without cancellation (cross products).
    pub foot: DVec3,
    /// Direction, scaled by a power of two so its largest component lies in `[1, 2)`.
    pub dir: DVec3,
    /// `dir . dir`.
    pub a: f64,
    /// `1 / |dir|`.
    pub inv_len: f64,
    /// `foot . dir` (zero up to rounding).
    pub b: f64,
    /// Local time of closest approach, `-b / a` (zero up to rounding).
    pub s_closest: f64,
    /// Impact distance `|foot|`.
    pub h: f64,
}

impl LocalRay {
    /// Point at local time `s`.
    #[inline]
    pub fn at(&self, s: f64) -> DVec3 {
        self.foot + self.dir * s
    }
}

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

/// Validates `ray` and maps it into the local frame of `grid`. `Ok(None)`: it visits
/// nothing.
pub(crate) fn prepare(grid: &GridFrame, ray: &Ray) -> Result<Option<Prepared>, WalkError> {
    let mut out = None;
    prepare_into(
        grid,
        ray,
        &DirectionTerms::new(grid, ray.direction),
        &mut out,
    )?;
    Ok(out)
}

/// [`prepare`] with the direction's terms computed already (`terms` must be those of
/// `ray.direction`: rays of one direction share them), writing its result into `out`
/// (left `None` on an error), which a packet's set-up uses for the lanes it leaves to the
/// scalar code.
pub(crate) fn prepare_into(
    grid: &GridFrame,
    ray: &Ray,
    terms: &DirectionTerms,
    out: &mut Option<Prepared>,
) -> Result<(), WalkError> {
    *out = None;
    let (local, tau_closest, time_scale, tol) = local_frame_with(grid, ray, terms)?;
    let Some((s_in, s_out)) = grid.span(&local) else {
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
    pub fn new(grid: &GridFrame, d: DVec3) -> Self {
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

/// The event tolerance for `ray` in `grid`, in the ray's own time units (see the module
/// documentation).
pub(crate) fn time_tolerance(grid: &GridFrame, ray: &Ray) -> Result<f64, WalkError> {
    let terms = DirectionTerms::new(grid, ray.direction);
    let (_, _, time_scale, tol) = local_frame_with(grid, ray, &terms)?;
    Ok(tol * time_scale)
}

/// The local frame of `ray` in `grid`, with the direction's terms computed already:
/// local ray, `tau_closest`, time scale, tolerance.
#[inline]
fn local_frame_with(
    grid: &GridFrame,
    ray: &Ray,
    terms: &DirectionTerms,
) -> Result<(LocalRay, f64, f64, f64), WalkError> {
    ray.validate()?;
    let ks = grid.scale_exp;
    let rel = ray.origin - grid.center;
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
    let tol = EVENT_TOLERANCE * grid.outer * inv_len + TIME_RESOLUTION * tau_closest.abs();
    Ok((local, tau_closest, time_scale, tol))
}
