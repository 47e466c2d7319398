//! The exact reference walk ([`reference_walk`]): every boundary crossing of the line
//! solved on its own in double-double, sorted, merged within the documented tolerance, and
//! every piece classified at its midpoint with the [`Classifier`].

use crate::*;
use glam::DVec3;
use spherical_traversal::{Convention, Ray, SphericalGrid, Visit};
use std::f64::consts::{FRAC_PI_2, PI};

/// Crossing times (local time `s`, relative to the closest approach) of every boundary
/// of `grid` along `line`, plus split points where an angle jumps (closest approach to the
/// centre and to each fan's axis).
pub(crate) fn boundary_events(grid: &SphericalGrid, line: &LineDD) -> (Vec<f64>, Vec<f64>) {
    let f = line.foot;
    let d = line.d;
    let mut ev = Vec::new();
    let mut splits = vec![0.0];
    for &r in grid.radial_edges() {
        if let Some(h) = line.half(r) {
            ev.push(-h.f());
            ev.push(h.f());
        }
    }
    let mut fan = |edges: &[f64], u: fn(DVec3) -> (f64, f64)| {
        let (fu, fv) = u(f);
        let (du, dv) = u(d);
        let dd = du * du + dv * dv;
        if dd > 0.0 {
            splits.push(-(fu * du + fv * dv) / dd);
        }
        for &e in edges {
            let (ex, ey) = fan_unit(snap_fan(e));
            let den = ex * dv - ey * du;
            if den == 0.0 {
                continue;
            }
            let s = -(ex * fv - ey * fu) / den;
            if ex * (fu + s * du) + ey * (fv + s * dv) > 0.0 {
                ev.push(s);
            }
        }
    };
    let xy: fn(DVec3) -> (f64, f64) = |p| (p.x, p.y);
    let xz: fn(DVec3) -> (f64, f64) = |p| (p.x, p.z);
    match grid.convention() {
        Convention::Seed => {
            fan(grid.polar_edges(), xy);
            fan(grid.azimuthal_edges(), xz);
        }
        Convention::Physics => {
            fan(grid.azimuthal_edges(), xy);
            for &e in &ThetaBins::new(grid.polar_edges()).edges {
                if e == 0.0 || e == PI {
                    continue; // the poles are lines, never crossed
                }
                if e == FRAC_PI_2 {
                    if d.z != 0.0 {
                        ev.push(-f.z / d.z);
                    }
                    continue;
                }
                // The cone `z^2 sin^2 e = (x^2 + y^2) cos^2 e` (on the side of z that
                // `cos e` gives): unlike `z^2 = cos^2 e * r^2`, its terms do not cancel
                // for cones close to the axis (`cos^2 e` rounds to 1) or to the equator,
                // and the discriminant comes from Lagrange's identity, free of the
                // cancellation of `qb^2 - qa qc` (which lost the double-root crossings of
                // a cone within 1e-9 rad of the equator and made up one for a cone within
                // 1e-9 rad of the axis).
                // The roots in s stay the same when f and d are scaled together: scaled
                // to about 1, the fourth powers in the discriminant neither overflow nor
                // underflow (unscaled they overflowed for lines beyond about 1e77).
                let (f, d) = scaled_to_one(f, d);
                let (sn, c) = e.sin_cos();
                let (s2, c2) = (sn * sn, c * c);
                let qa = s2 * d.z * d.z - c2 * (d.x * d.x + d.y * d.y);
                let qb = s2 * f.z * d.z - c2 * (f.x * d.x + f.y * d.y);
                let qc = s2 * f.z * f.z - c2 * (f.x * f.x + f.y * f.y);
                let (ux, uy) = (d.z * f.x - f.z * d.x, d.z * f.y - f.z * d.y);
                let w = f.x * d.y - f.y * d.x;
                let mut roots = Vec::new();
                if qa == 0.0 {
                    if qb != 0.0 {
                        roots.push(-qc / (2.0 * qb));
                    }
                } else {
                    // qb^2 - qa qc
                    let disc = s2 * c2 * (ux * ux + uy * uy) - c2 * c2 * (w * w);
                    if disc >= 0.0 {
                        let q = -(qb + disc.sqrt().copysign(qb));
                        roots.push(q / qa);
                        if q != 0.0 {
                            roots.push(qc / q);
                        }
                    }
                }
                for s in roots {
                    if s.is_finite() && (f.z + s * d.z) * c > 0.0 {
                        ev.push(s);
                    }
                }
            }
        }
    }
    ev.retain(|s| s.is_finite());
    splits.retain(|s| s.is_finite());
    (ev, splits)
}

/// `v` and `w` scaled by the power of two that takes their largest component to `[1, 2)`
/// (exactly, in two steps where one factor would overflow).
pub(crate) fn scaled_to_one(v: DVec3, w: DVec3) -> (DVec3, DVec3) {
    let m = v.abs().max_element().max(w.abs().max_element());
    if !(m > 0.0 && m.is_finite()) {
        return (v, w);
    }
    let e = -(m.log2().floor() as i32);
    let (k0, k1) = (2f64.powi(e / 2), 2f64.powi(e - e / 2));
    (v * k0 * k1, w * k0 * k1)
}

/// The walk of SPEC section 2 computed by brute force (see the module documentation):
/// the expected visits, with crossing times to about the accuracy of the f64 root
/// formulas.
pub fn reference_walk(grid: &SphericalGrid, ray: &Ray) -> Vec<Visit> {
    reference_walk_checked(grid, ray).0
}

/// [`reference_walk`], and whether the merged sequence is ambiguous: some crossing lies
/// between a quarter and four times the event tolerance after the start of a merge window
/// (or after `t_begin` / before `t_end`), so that rounding decides whether it merges.
pub fn reference_walk_checked(grid: &SphericalGrid, ray: &Ray) -> (Vec<Visit>, bool) {
    let cl = Classifier::new(grid);
    let line = line_dd(ray, grid.center());
    let tol = grid.time_tolerance(ray).expect("valid ray");
    let Some(half) = line.half(grid.r_max()) else {
        return (Vec::new(), false);
    };
    let s_in = -half.f();
    let s_out = half.f();
    let s_begin = (DD::new(ray.t_begin) - line.tc).f();
    let s_end = if ray.t_end.is_finite() {
        (DD::new(ray.t_end) - line.tc).f()
    } else {
        f64::INFINITY
    };
    let (s_lo, lo_is_begin) = if s_begin > s_in {
        (s_begin, true)
    } else {
        (s_in, false)
    };
    let (s_hi, hi_is_end) = if s_end < s_out {
        (s_end, true)
    } else {
        (s_out, false)
    };
    if s_lo + tol >= s_hi {
        return (Vec::new(), (s_hi - s_lo - tol).abs() < 4.0 * tol);
    }
    let (mut raw, splits) = boundary_events(grid, &line);
    raw.sort_by(f64::total_cmp);
    let mut ev: Vec<f64> = raw.iter().copied().chain(splits).collect();
    ev.retain(|&s| s > s_lo + tol && s < s_hi - tol);
    ev.sort_by(f64::total_cmp);
    let mut pts = vec![s_lo];
    for s in ev {
        if s > pts[pts.len() - 1] + tol {
            pts.push(s);
        }
    }
    pts.push(s_hi);
    let near = |a: f64, b: f64| (b - a).abs() >= 0.25 * tol && (b - a).abs() <= 4.0 * tol;
    let ambiguous = raw
        .iter()
        .any(|&e| pts[..pts.len() - 1].iter().any(|&p| e > p && near(p, e)) || near(e, s_hi));
    let time = |i: usize| -> f64 {
        if i == 0 && lo_is_begin {
            ray.t_begin
        } else if i == pts.len() - 1 && hi_is_end {
            ray.t_end
        } else {
            (line.tc + DD::new(pts[i])).f()
        }
    };
    let mut out: Vec<Visit> = Vec::new();
    let mut prev_inside = false;
    for i in 0..pts.len() - 1 {
        let mid = 0.5 * (pts[i] + pts[i + 1]);
        let vox = cl.voxel(line.foot + line.d * mid);
        match vox {
            Some(index) => {
                let (t0, t1) = (time(i), time(i + 1));
                match out.last_mut() {
                    Some(last) if prev_inside && last.index == index => last.t_exit = t1,
                    _ => out.push(Visit {
                        index,
                        t_enter: t0,
                        t_exit: t1,
                    }),
                }
                prev_inside = true;
            }
            None => prev_inside = false,
        }
    }
    out.retain(|v| v.t_exit > v.t_enter);
    (out, ambiguous)
}
