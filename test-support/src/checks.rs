//! Assertions on walks: the SPEC section 2 invariants ([`check_invariants`]), the chord
//! ([`assert_chord`]), closeness of times and of whole walks.

use crate::*;
use spherical_traversal::{Ray, SphericalGrid, Visit, VoxelIndex};

/// Asserts `|got - want| <= tol` with context.
#[track_caller]
pub fn assert_close(got: f64, want: f64, tol: f64, ctx: &str) {
    assert!(
        (got - want).abs() <= tol,
        "{ctx}: got {got:?}, want {want:?} (diff {:e}, tol {tol:e})",
        got - want
    );
}

/// The voxel `visits` is in at time `t` (the visit with `t_enter <= t < t_exit`), `None`
/// outside every visit.
pub fn voxel_at(visits: &[Visit], t: f64) -> Option<VoxelIndex> {
    visits
        .iter()
        .find(|v| v.t_enter <= t && t < v.t_exit)
        .map(|v| v.index)
}

/// Asserts that two walks have the same voxels and times within `tol`.
#[track_caller]
pub fn assert_same_walk(got: &[Visit], want: &[Visit], tol: f64, ctx: &str) {
    let gi: Vec<[u32; 3]> = got.iter().map(|v| v.index.to_array()).collect();
    let wi: Vec<[u32; 3]> = want.iter().map(|v| v.index.to_array()).collect();
    assert_eq!(
        gi, wi,
        "{ctx}: voxel sequences differ\n got {got:?}\nwant {want:?}"
    );
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        assert_close(
            g.t_enter,
            w.t_enter,
            tol,
            &format!("{ctx}: visit {k} t_enter"),
        );
        assert_close(g.t_exit, w.t_exit, tol, &format!("{ctx}: visit {k} t_exit"));
    }
}

/// The span `[t_lo, t_hi]` of `[t_begin, t_end]` inside the outer sphere, if any.
pub fn sphere_span(grid: &SphericalGrid, ray: &Ray, line: &LineDD) -> Option<(f64, f64)> {
    let (t_in, t_out) = line.crossings(grid.r_max())?;
    let lo = t_in.max(ray.t_begin);
    let hi = t_out.min(ray.t_end);
    (hi > lo).then_some((lo, hi))
}

/// SPEC section 2 invariants of a walk's visits:
/// positive lengths within `[t_begin, t_end]`, indices in range, ordered, touching visits
/// bit for bit equal at the join and different in voxel, each visit's midpoint in its
/// voxel (by [`Classifier::voxel_on`], its radius in double-double) and every gap's
/// midpoint outside the grid.
#[track_caller]
pub fn check_invariants(grid: &SphericalGrid, ray: &Ray, visits: &[Visit], ctx: &str) {
    let [_, np, na] = grid.shape();
    let cl = Classifier::new(grid);
    let line = line_dd(ray, grid.center());
    let tol = grid.time_tolerance(ray).expect("valid ray");
    // Ends of visits and gaps are shell crossings, known to their conditioning in h.
    let slack = shell_slack(grid, &line);
    if let Some(v) = visit_violations(grid, ray, visits).first() {
        panic!("{ctx}: {}: {}", v.kind, v.detail);
    }
    for (k, v) in visits.iter().enumerate() {
        if v.t_exit - v.t_enter > 16.0 * tol + 2.0 * slack {
            let mid = 0.5 * (v.t_enter + v.t_exit);
            let p = line.at_rel(mid);
            // A ray lying (to rounding) on an angular boundary that f64 cannot represent
            // exactly, such as a cone's generator or a fan's edge, may be classified on
            // either side of it.
            // (Bins 0 and n - 1 of a fan count as neighbours: on a full circle they are.)
            let off = |a: u32, b: u32, n: usize| {
                let d = a.abs_diff(b);
                d.min(n as u32 - d)
            };
            let adjacent = |c: VoxelIndex| {
                c.radial == v.index.radial
                    && off(c.polar, v.index.polar, np) + off(c.azimuthal, v.index.azimuthal, na)
                        == 1
            };
            // Outside a sector's edge counts as a side of it too.
            let at = cl.voxel_on(&line, mid);
            if cl.angular_margin(p) < 1e-12 && at.is_none_or(adjacent) {
                continue;
            }
            assert_eq!(
                at,
                Some(v.index),
                "{ctx}: midpoint {p:?} of visit {k} {v:?} is not in its voxel"
            );
        }
    }
    // Gaps (before, between, after the visits) must be outside the grid.
    let Some((t_lo, t_hi)) = sphere_span(grid, ray, &line) else {
        assert!(
            visits.is_empty(),
            "{ctx}: visits but the ray misses the sphere"
        );
        return;
    };
    let mut bounds = vec![t_lo];
    for v in visits {
        bounds.push(v.t_enter);
        bounds.push(v.t_exit);
    }
    bounds.push(t_hi);
    for g in bounds.chunks(2) {
        let (a, b) = (g[0], g[1]);
        if b - a > 1024.0 * tol + 4.0 * slack {
            let p = line.at_rel(0.5 * (a + b));
            // A gap along an edge with the outside beyond it (to rounding: a ray lying in
            // a sector's bounding plane or cone) may be on either side of it. Edges inside
            // the grid have voxels on both sides, so a gap there is an error.
            if cl.outer_angular_margin(p) < 1e-12 {
                continue;
            }
            assert_eq!(
                cl.voxel_on(&line, 0.5 * (a + b)),
                None,
                "{ctx}: gap [{a:?}, {b:?}] has midpoint {p:?} inside the grid; visits {visits:?}"
            );
        }
    }
}

/// One broken invariant of a walk: its kind (a fixed phrase, to file findings by) and what
/// broke it.
#[derive(Clone, Debug)]
pub struct Violation {
    pub kind: &'static str,
    pub detail: String,
}

/// SPEC section 2's invariants of one walk's visits that need no geometry, each broken one
/// as a [`Violation`]: no more visits than a line has crossings, positive finite lengths
/// within `[t_begin, t_end]`, indices in range, order, and maximal visits (touching visits
/// in different voxels). The tests' [`check_invariants`] and the fuzzer check these.
#[allow(clippy::neg_cmp_op_on_partial_ord)] // a NaN must fail each comparison
pub fn visit_violations(grid: &SphericalGrid, ray: &Ray, visits: &[Visit]) -> Vec<Violation> {
    let mut found = Vec::new();
    let mut add = |kind, detail| found.push(Violation { kind, detail });
    let [nr, np, na] = grid.shape();
    // A line crosses each shell, plane and cone at most twice.
    let bound = 1 + 2 * (nr + 1) + 2 * (np + 1) + 2 * (na + 1) + 2;
    if visits.len() > bound {
        add(
            "more visits than crossings",
            format!("{} visits, bound {bound}", visits.len()),
        );
    }
    for (k, v) in visits.iter().enumerate() {
        let at = || format!("visit {k}: {v:?}");
        if !(v.t_exit > v.t_enter) {
            add("t_exit <= t_enter (or NaN)", at());
        }
        if !(v.t_enter >= ray.t_begin) {
            add("visit t_enter < t_begin", at());
        }
        if !(v.t_exit <= ray.t_end) {
            add("visit t_exit > t_end", at());
        }
        if !v.t_enter.is_finite() || !v.t_exit.is_finite() {
            add("non-finite visit time", at());
        }
        let i = v.index;
        if !((i.radial as usize) < nr && (i.polar as usize) < np && (i.azimuthal as usize) < na) {
            add("index out of shape", at());
        }
    }
    for (k, w) in visits.windows(2).enumerate() {
        let at = || format!("visits {k}, {}: {:?} {:?}", k + 1, w[0], w[1]);
        if w[1].t_enter < w[0].t_exit {
            add("visits overlap / out of order", at());
        }
        if w[1].t_enter == w[0].t_exit && w[1].index == w[0].index {
            add("touching visits with the same voxel (not maximal)", at());
        }
    }
    found
}

/// The largest [`LineDD::crossing_bound`] of the shells the line crosses: how far any
/// walker-reported shell crossing may be from the analytic one.
pub fn shell_slack(grid: &SphericalGrid, line: &LineDD) -> f64 {
    grid.radial_edges()
        .iter()
        .map(|&r| {
            let t = line.crossings(r).map_or(0.0, |c| c.0.abs().max(c.1.abs()));
            line.crossing_bound(t, r, false)
        })
        .fold(0.0, f64::max)
}

/// Asserts that consecutive visits all touch (the ray never leaves the grid in between).
#[track_caller]
pub fn assert_contiguous(visits: &[Visit], ctx: &str) {
    for (k, w) in visits.windows(2).enumerate() {
        assert_eq!(
            w[0].t_exit.to_bits(),
            w[1].t_enter.to_bits(),
            "{ctx}: visits {k} and {} do not touch: {:?} {:?}",
            k + 1,
            w[0],
            w[1]
        );
    }
}

/// For a grid with full angular ranges: asserts the visit lengths (summed in
/// double-double) add up to the analytic length of `[t_begin, t_end]` inside the outer
/// sphere and outside the hollow core. Returns the error in ulps of the largest of the
/// chord and the end times (`eps * max`).
///
/// Tolerance: each sphere crossing time the walker reports is `(tau_c + s) * scale`; the
/// closest-approach time `tau_c` is common to both ends of a run and cancels in the
/// length, leaving the two final roundings (half an ulp of each `|t|`), the half-chords
/// (a couple of ulps) and their conditioning in the impact distance. So the bound is
/// `4 eps (|t_a| + |t_b| + length)` per run plus the conditioning terms of
/// [`LineDD::crossing_bound`]; exact `t_begin` / `t_end` ends add nothing.
#[track_caller]
pub fn assert_chord(grid: &SphericalGrid, ray: &Ray, visits: &[Visit], ctx: &str) -> f64 {
    let line = line_dd(ray, grid.center());
    let got = dd_length(visits);
    let r_max = grid.r_max();
    let r0 = grid.radial_edges()[0];
    let speed = line.speed();
    let cond = |r: f64| -> f64 {
        line.half(r)
            .map_or(0.0, |h| 8.0 * EPS * line.h2.f() / (h.f() * speed * speed))
    };
    let Some(half) = line.half(r_max) else {
        assert!(
            visits.is_empty(),
            "{ctx}: visits but the ray misses the sphere"
        );
        return 0.0;
    };
    let t_in = line.tc - half;
    let t_out = line.tc + half;
    let begin = DD::new(ray.t_begin);
    let end = if ray.t_end.is_finite() {
        DD::new(ray.t_end)
    } else {
        t_out
    };
    let lo = if begin > t_in { begin } else { t_in };
    let hi = if end < t_out { end } else { t_out };
    if hi <= lo {
        assert!(visits.is_empty(), "{ctx}: visits outside the range");
        return 0.0;
    }
    // Runs: [lo, hi] minus the core interval.
    let mut runs: Vec<(DD, DD, bool, bool)> = Vec::new(); // (a, b, a on a sphere, b on a sphere)
    let lo_sph = begin <= t_in;
    let hi_sph = end >= t_out;
    match line.half(r0).filter(|_| r0 > 0.0) {
        Some(hc) => {
            let (ca, cb) = (line.tc - hc, line.tc + hc);
            if ca > lo {
                let b = if ca < hi { ca } else { hi };
                runs.push((lo, b, lo_sph, ca < hi));
            }
            if cb < hi {
                let a = if cb > lo { cb } else { lo };
                runs.push((a, hi, cb > lo, hi_sph));
            }
        }
        None => runs.push((lo, hi, lo_sph, hi_sph)),
    }
    let mut want = DD::ZERO;
    let mut tol = 0.0;
    for &(a, b, a_sph, b_sph) in &runs {
        let len = (b - a).f();
        want = want + (b - a);
        let ta = if a_sph { a.f().abs() } else { 0.0 };
        let tb = if b_sph { b.f().abs() } else { 0.0 };
        tol += 4.0 * EPS * (ta + tb + len);
    }
    tol += cond(r_max) + if r0 > 0.0 { cond(r0) } else { 0.0 };
    let err = (got - want).f();
    assert!(
        err.abs() <= tol,
        "{ctx}: visit lengths sum to {:?}, chord is {:?} (diff {err:e}, tol {tol:e}); visits {visits:?}",
        got.f(),
        want.f()
    );
    let scale = runs
        .iter()
        .map(|r| r.0.f().abs().max(r.1.f().abs()))
        .fold(want.f(), f64::max);
    err.abs() / (EPS * scale)
}
