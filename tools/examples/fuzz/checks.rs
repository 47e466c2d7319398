//! What the fuzzer checks of a walk, and how it files what it finds.

use glam::DVec3;
use spherical_traversal::{Convention, GridError, Ray, SphericalGrid, Visit, WalkError};
use std::collections::BTreeMap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use test_support as common;

/// Findings by kind: how many, and the first one as code that reproduces it.
#[derive(Default)]
pub struct Findings {
    /// Kind: (count, first example).
    pub map: BTreeMap<String, (usize, String)>,
}

impl Findings {
    /// Files one finding of kind `kind`; `example` is only called for the first.
    pub fn add(&mut self, kind: String, example: impl FnOnce() -> String) {
        let e = self.map.entry(kind).or_insert((0, String::new()));
        if e.0 == 0 {
            e.1 = example();
        }
        e.0 += 1;
    }
}

/// SPEC section 2's invariants of one walk's visits that need no geometry
/// ([`common::visit_violations`]), each broken one filed under `kernel`.
pub fn check_visits(
    g: &SphericalGrid,
    ray: &Ray,
    v: &[Visit],
    kernel: &str,
    fnd: &mut Findings,
    ex: &dyn Fn(&str) -> String,
) {
    for broken in common::visit_violations(g, ray, v) {
        fnd.add(format!("{kernel}: {}", broken.kind), || ex(&broken.detail));
    }
}

/// The scalar walk against the geometry, for rays of moderate scale: every visit's
/// interior in its voxel and every gap outside the grid (by the tests' classifier, at
/// points well away from every boundary), and the voxel sequence and times against the
/// tests' brute-force reference walk.
#[allow(clippy::neg_cmp_op_on_partial_ord)] // a NaN must fail each comparison
pub fn check_geometry(
    g: &SphericalGrid,
    cl: &common::Classifier,
    ray: &Ray,
    v: &[Visit],
    fnd: &mut Findings,
    ex: &dyn Fn(&str) -> String,
) {
    let c = g.center();
    let r = g.r_max();
    let dl = slen(ray.direction);
    if !(dl.is_finite() && dl > 0.0) {
        return;
    }
    // Only geometries of moderate scale, which the tests' line model (double-double) and
    // classifier handle: origin and centre within 1e5 radii, and no product of the
    // origin's offset and the direction in the subnormal range (where the line model's
    // error terms are lost).
    let q = slen(ray.origin - c);
    let t_scale = r / dl;
    if !(q < 1e5 * r) || c.abs().max_element() > 1e5 * r || !t_scale.is_finite() {
        return;
    }
    if t_scale == 0.0 || (q > 0.0 && q * dl < 1e-280) {
        return;
    }
    let moderate = |x: f64| x > 1e-100 && x < 1e100;
    if !(moderate(r) && moderate(dl) && moderate(r / dl)) {
        return;
    }
    if ray.t_begin.abs() > 1e100 * r / dl
        || (ray.t_end.is_finite() && ray.t_end.abs() > 1e100 * r / dl)
    {
        return;
    }
    let line = common::line_dd(ray, c);
    let speed = dl;
    let tscale = r / speed;
    // Visits: their interior classified.
    for (k, x) in v.iter().enumerate() {
        let len = x.t_exit - x.t_enter;
        if !(len > 1e-7 * tscale) {
            continue;
        }
        let mut wrong = 0;
        let mut got = None;
        for f in [0.5, 0.25, 0.75] {
            let t = x.t_enter + f * len;
            let p = line.at_rel(t);
            let vox = cl.voxel(p);
            if vox != Some(x.index) && robust(cl, p, r) {
                wrong += 1;
                got = Some(vox);
            }
        }
        if wrong == 3 {
            let tag = line_tag(g, ray);
            fnd.add(
                format!("scalar: visit interior classified differently{tag}"),
                || {
                    ex(&format!(
                        "visit {k}: {x:?}; classifier says {:?}",
                        got.unwrap()
                    ))
                },
            );
        }
    }
    // Gaps: between visits, before the first and after the last, inside the outer sphere.
    let Some((t_in, t_out)) = line.crossings(r) else {
        if v.iter().any(|x| x.t_exit - x.t_enter > 1e-6 * tscale) {
            fnd.add(
                "scalar: visits although the line misses the sphere".into(),
                || ex(&format!("{v:?}")),
            );
        }
        return;
    };
    let lo = t_in.max(ray.t_begin);
    let hi = t_out.min(ray.t_end);
    let mut bounds = vec![lo];
    for x in v {
        bounds.push(x.t_enter);
        bounds.push(x.t_exit);
    }
    bounds.push(hi);
    for k in 0..bounds.len() / 2 {
        let (a, b) = (bounds[2 * k], bounds[2 * k + 1]);
        let len = b - a;
        if !(len > 1e-6 * tscale) {
            continue;
        }
        let mut inside = 0;
        let mut what = None;
        for f in [0.5, 0.3, 0.7] {
            let p = line.at_rel(a + f * len);
            if let Some(vx) = cl.voxel(p).filter(|_| robust(cl, p, r)) {
                inside += 1;
                what = Some(vx);
            }
        }
        if inside == 3 {
            let tag = line_tag(g, ray);
            fnd.add(
                format!(
                    "scalar: missed part of the grid ({}){tag}",
                    if v.is_empty() {
                        "ray reported as a miss"
                    } else {
                        "gap in visits"
                    }
                ),
                || {
                    ex(&format!(
                        "gap [{a:?}, {b:?}] contains voxel {what:?}; visits {v:?}"
                    ))
                },
            );
        }
    }
    // Reference walk.
    let rr = catch_unwind(AssertUnwindSafe(|| common::reference_walk_checked(g, ray)));
    // (Skipped where the reference walk itself cannot tell the order of crossings.)
    if let Ok((rw, false)) = rr {
        let a: Vec<_> = v.iter().map(|x| x.index).collect();
        let b: Vec<_> = rw.iter().map(|x| x.index).collect();
        if a != b {
            // Crossings closer than the reference's own error may come in either order,
            // and a line within rounding of tangent to a shell may dip into it or not
            // (for a chord of up to about `4 sqrt(eps) r`): only a difference that remains
            // without visits shorter than 1e-6 `r / |d|` is a finding.
            let min_len = 1e-6 * tscale;
            let (la, lb) = (long_visits(v, min_len), long_visits(&rw, min_len));
            let kind = if la == lb {
                "(low priority) scalar: voxel sequence differs from reference walk in short visits"
                    .to_string()
            } else {
                let tags = (line_tag(g, ray), tangent_tag(g, ray));
                format!(
                    "scalar: voxel sequence differs from reference walk{}{}",
                    tags.0, tags.1
                )
            };
            fnd.add(kind, || {
                let j = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
                let near = |w: &[Visit]| w[j.saturating_sub(2)..(j + 3).min(w.len())].to_vec();
                ex(&format!(
                    "{} and {} visits, first difference at visit {j}:\n\
                    walker ... {:?}\n\
                    reference ... {:?}",
                    v.len(),
                    rw.len(),
                    near(v),
                    near(&rw)
                ))
            });
        } else {
            let mut worst: f64 = 0.0;
            for (x, y) in v.iter().zip(&rw) {
                worst = worst
                    .max((x.t_enter - y.t_enter).abs())
                    .max((x.t_exit - y.t_exit).abs());
            }
            let tc = line.tc.f().abs();
            let tolt = 1e-9 * tscale + 1e-12 * tc;
            let near_tangent = g
                .radial_edges()
                .iter()
                .any(|&e| (e - line.h()).abs() < 1e-6 * r);
            if worst > tolt && !near_tangent {
                let tag = line_tag(g, ray);
                fnd.add(
                    format!("scalar: times differ from reference walk by > 1e-9 r/|d|{tag}"),
                    || {
                        ex(&format!(
                            "worst {worst:e} (tscale {tscale:e})\nwalker {v:?}\nreference {rw:?}"
                        ))
                    },
                );
            }
        }
    }
}

/// The voxels of the visits of `w` longer than `min_len`, with neighbours in one voxel
/// (once the short visits between them are dropped) merged.
fn long_visits(w: &[Visit], min_len: f64) -> Vec<spherical_traversal::VoxelIndex> {
    let mut out: Vec<_> = w
        .iter()
        .filter(|x| x.t_exit - x.t_enter > min_len)
        .map(|x| x.index)
        .collect();
    out.dedup();
    out
}

/// `|v|` without overflow or underflow.
pub fn slen(v: DVec3) -> f64 {
    let m = v.abs().max_element();
    if m.is_nan() || m == 0.0 || m.is_infinite() {
        return if m.is_nan() { f64::NAN } else { m };
    }
    let e = m.log2().floor() as i32;
    let k = 2f64.powi(-e.clamp(-1000, 1000));
    let k2 = 2f64.powi(-(e - e.clamp(-1000, 1000)));
    (v * k * k2).length() / k / k2
}

/// Point `p` (relative to the centre) is more than `margin` (of the radius `r`, and in
/// radians) from every boundary.
pub fn clear_of_boundaries(cl: &common::Classifier, p: DVec3, r: f64, margin: f64) -> bool {
    let rr = slen(p);
    let rm = cl
        .radial
        .iter()
        .map(|e| (e - rr).abs())
        .fold(f64::INFINITY, f64::min);
    rm > margin * r && cl.angular_margin(p) > margin
}

/// Point `p` (relative to the centre) is well away from every boundary (1e-9).
pub fn robust(cl: &common::Classifier, p: DVec3, r: f64) -> bool {
    clear_of_boundaries(cl, p, r, 1e-9)
}

/// Distance of the ray's line from the nearest fan axis line (the seed convention's z and
/// y axes through the centre, the physics convention's z axis).
pub fn axis_distance(g: &SphericalGrid, ray: &Ray) -> f64 {
    let q = ray.origin - g.center();
    let d = ray.direction / slen(ray.direction);
    // Distance from the axis of the fan whose plane has coordinates (u, v).
    let fan = |u: (f64, f64), v: (f64, f64)| {
        let dd = (v.0 * v.0 + v.1 * v.1).sqrt();
        if dd == 0.0 {
            return f64::INFINITY;
        }
        (u.0 * v.1 - u.1 * v.0).abs() / dd
    };
    let xy = fan((q.x, q.y), (d.x, d.y));
    match g.convention() {
        Convention::Seed => xy.min(fan((q.x, q.z), (d.x, d.z))),
        Convention::Physics => xy,
    }
}

/// Whether the ray runs within 1e-6 rad of parallel to the plane of some fan edge: its
/// crossing of that plane is ill-conditioned (an angle error `a` moves it by about
/// `a / sin(angle)` of the distance from the axis).
pub fn grazes_a_fan_plane(g: &SphericalGrid, ray: &Ray) -> bool {
    let d = ray.direction / slen(ray.direction);
    let grazes = |edges: &[f64], (du, dv): (f64, f64)| {
        let len = (du * du + dv * dv).sqrt();
        len > 0.0
            && edges.iter().any(|&e| {
                let (s, c) = e.sin_cos();
                ((dv * c - du * s) / len).abs() < 1e-6
            })
    };
    match g.convention() {
        Convention::Seed => {
            grazes(g.polar_edges(), (d.x, d.y)) || grazes(g.azimuthal_edges(), (d.x, d.z))
        }
        Convention::Physics => grazes(g.azimuthal_edges(), (d.x, d.y)),
    }
}

/// Tags for the kind of a finding on a ray whose line passes within 1e-9 of the radius of
/// the centre or a fan axis, or grazes a fan plane: there the classifier's angles (and
/// the voxel on each side of an edge), or the reference walk's crossing times, are only as
/// good as their conditioning.
pub fn line_tag(g: &SphericalGrid, ray: &Ray) -> String {
    let r = g.r_max();
    let q = ray.origin - g.center();
    let d = ray.direction / slen(ray.direction);
    let mut tags = String::new();
    let h = slen(q.cross(d));
    if h < 1e-9 * r {
        tags += " (line through the centre)";
    } else if axis_distance(g, ray) < 1e-9 * r {
        tags += " (line through a fan axis)";
    }
    if grazes_a_fan_plane(g, ray) {
        tags += " (line nearly parallel to a fan plane)";
    }
    tags
}

/// " (line near tangent to a shell)" where the ray's line passes within 1e-6 of the radius
/// of tangent to a shell: a chord of about `sqrt(2 r delta)` for a miss distance `delta`,
/// so the reference walk's crossings there (roots of a nearly double quadratic) are known
/// to about the square root of its error.
pub fn tangent_tag(g: &SphericalGrid, ray: &Ray) -> &'static str {
    let r = g.r_max();
    let q = ray.origin - g.center();
    let h = slen(q.cross(ray.direction / slen(ray.direction)));
    if g.radial_edges().iter().any(|&e| (e - h).abs() < 1e-6 * r) {
        " (line near tangent to a shell)"
    } else {
        ""
    }
}

/// The name of the error's variant.
pub fn err_kind(e: &WalkError) -> String {
    let s = format!("{e:?}");
    s.split(['(', ' ', '{']).next().unwrap().to_string()
}

/// The name of the error's variant.
pub fn grid_err_kind(e: &GridError) -> String {
    let s = format!("{e:?}");
    s.split(['(', ' ', '{']).next().unwrap().to_string()
}
