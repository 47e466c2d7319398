//! Random grids and rays for the fuzzer: deterministic from a seed, biased towards the
//! cases where walkers go wrong (scales from subnormal to near overflow, narrow and wide
//! sectors, edges on the coordinate planes, rays tangent to shells, lying in fan planes,
//! along cone generators or through the centre, degenerate time ranges) and sometimes
//! invalid on purpose.

use glam::DVec3;
use spherical_traversal::{Convention, Edges, Ray, SphericalGrid};
use std::f64::consts::{FRAC_PI_2, PI, TAU};
pub use test_support::{GridSpec, Rng};

/// A grid radius: mostly ordinary, often extreme.
fn scale(rng: &mut Rng) -> f64 {
    match rng.below(12) {
        0 => 1e-300,
        1 => 1e300,
        2 => 1e-9,
        3 => 1e9,
        4 => 2f64.powi(rng.below(2000) as i32 - 1000),
        5 => 10f64.powf(rng.range(-300.0, 300.0)),
        6 => 5e-324 * (1u64 << 40) as f64,
        7 => f64::MAX / 4.0,
        _ => rng.pick(&[1.0, 4.0, 10.0, 0.3, 100000.0]),
    }
}

/// `n + 1` sorted edges from `lo` to `hi`, random in between (duplicates possible).
fn sorted_random(rng: &mut Rng, lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let mut v: Vec<f64> = (0..n.saturating_sub(1))
        .map(|_| rng.range(lo, hi))
        .collect();
    v.push(lo);
    v.push(hi);
    v.sort_by(f64::total_cmp);
    v
}

/// A bin count: mostly small, sometimes 1, 2 or in the hundreds.
fn small_n(rng: &mut Rng) -> usize {
    match rng.below(10) {
        0 => 1,
        1 => 2,
        2 => rng.pick(&[64, 100, 128]),
        3 => rng.pick(&[500, 1024]),
        _ => 1 + rng.below(12),
    }
}

/// Angular range of a fan axis: (lo, hi).
fn fan_range(rng: &mut Rng) -> (f64, f64) {
    match rng.below(12) {
        0..=2 => (0.0, TAU),
        3 => {
            let lo = rng.range(-TAU, TAU);
            (lo, lo + TAU)
        }
        4 => {
            // narrow
            let lo = rng.range(-TAU, TAU);
            (lo, lo + rng.pick(&[1e-6, 1e-3, 1e-9, 1e-12]))
        }
        5 => {
            // wider than pi
            let lo = rng.range(-PI, PI);
            (lo, lo + rng.range(PI, TAU - 1e-6))
        }
        6 => {
            // straddling zero
            let w = rng.range(0.01, TAU - 0.01);
            let lo = -rng.range(0.0, w);
            (lo, lo + w)
        }
        7 => {
            // boundary planes at multiples of pi/2
            let k0 = rng.below(8) as f64 - 4.0;
            let k1 = k0 + 1.0 + rng.below(4) as f64;
            (k0 * FRAC_PI_2, k1 * FRAC_PI_2)
        }
        8 => (0.0, TAU - 1e-14 * rng.unit()),
        9 => (0.0, TAU + 1e-15 * rng.unit()),
        _ => {
            let lo = rng.range(-TAU, TAU);
            (lo, lo + rng.range(1e-3, TAU))
        }
    }
}

/// Edges of a fan axis (uniform or irregular).
fn fan_edges(rng: &mut Rng) -> Edges {
    let (lo, hi) = fan_range(rng);
    let n = small_n(rng);
    match rng.below(3) {
        0 | 1 => Edges::uniform(lo, hi, n),
        _ => Edges::explicit(sorted_random(rng, lo, hi, n)),
    }
}

/// Theta edges of the physics convention (sometimes with pi/2 exactly).
fn theta_edges(rng: &mut Rng) -> Edges {
    let (lo, hi) = match rng.below(8) {
        0..=2 => (0.0, PI),
        3 => (0.0, FRAC_PI_2),
        4 => (FRAC_PI_2, PI),
        5 => {
            let lo = rng.range(0.0, PI);
            (lo, rng.range(lo, PI).max(lo.next_up()))
        }
        6 => (rng.pick(&[0.0, 1e-9, PI - 1e-6]), PI),
        _ => {
            let lo = rng.range(0.0, 3.0);
            (lo, (lo + rng.pick(&[1e-6, 1e-3, 0.1])).min(PI))
        }
    };
    let n = small_n(rng);
    match rng.below(4) {
        0 => {
            // include pi/2 exactly
            let mut v = sorted_random(rng, lo, hi, n);
            if lo < FRAC_PI_2 && FRAC_PI_2 < hi {
                v.push(FRAC_PI_2);
                v.sort_by(f64::total_cmp);
                v.dedup();
            }
            Edges::explicit(v)
        }
        1 => Edges::explicit(sorted_random(rng, lo, hi, n)),
        _ => Edges::uniform(lo, hi, n),
    }
}

/// A random grid, about one in five made invalid on purpose (`bad` says how).
pub fn grid(rng: &mut Rng) -> GridSpec {
    let conv = if rng.chance(0.5) {
        Convention::Seed
    } else {
        Convention::Physics
    };
    let s = scale(rng);
    let center = match rng.below(8) {
        0..=2 => DVec3::ZERO,
        3 => rng.direction() * s * rng.range(0.0, 3.0),
        4 => DVec3::new(1e7, -3.0, 2.5) * s,
        5 => DVec3::splat(rng.pick(&[1e300, -1e-300, 1e-300, 1.0, 1e30])),
        6 => DVec3::new(s, 0.0, 0.0),
        _ => DVec3::new(
            rng.range(-10.0, 10.0),
            rng.range(-10.0, 10.0),
            rng.range(-10.0, 10.0),
        ),
    };
    let n = small_n(rng);
    let hollow = rng.chance(0.3);
    let r0 = if hollow {
        s * rng.pick(&[0.5, 0.1, 1e-6, 0.999, 1e-300])
    } else {
        0.0
    };
    let radial = match rng.below(5) {
        0 | 1 => Edges::uniform(r0, s, n),
        2 => Edges::explicit(sorted_random(rng, r0, s, n)),
        _ => Edges::log_spaced(if r0 > 0.0 { r0 } else { s * 1e-3 }, s, n),
    };
    let polar = if rng.chance(0.15) {
        None
    } else if conv == Convention::Seed {
        Some(fan_edges(rng))
    } else {
        Some(theta_edges(rng))
    };
    let azimuthal = if rng.chance(0.15) {
        None
    } else {
        Some(fan_edges(rng))
    };
    let mut g = GridSpec {
        convention: conv,
        center,
        radial,
        polar,
        azimuthal,
        bad: None,
    };
    // Sometimes corrupt it.
    if rng.chance(0.1) {
        let axis = rng.below(3);
        let bad_val = rng.pick(&[f64::NAN, f64::INFINITY, f64::NEG_INFINITY]);
        let kind = rng.below(5);
        let corrupt = |e: &mut Option<Edges>, rng: &mut Rng| -> &'static str {
            let mut v: Vec<f64> = match e.take() {
                Some(Edges::Uniform { lo, hi, n }) => (0..=n)
                    .map(|j| lo + (hi - lo) * j as f64 / n as f64)
                    .collect(),
                Some(Edges::Explicit(v)) => v,
                _ => vec![0.0, 1.0],
            };
            let why = match kind {
                0 => {
                    let i = rng.below(v.len());
                    v[i] = bad_val;
                    "non-finite edge"
                }
                1 => {
                    let i = rng.below(v.len());
                    let x = v[i];
                    v.insert(i, x);
                    "duplicate edge"
                }
                2 => {
                    v.reverse();
                    if v.len() < 2 {
                        v.push(v[0]);
                    }
                    "decreasing edges"
                }
                3 => {
                    v.truncate(1);
                    "one edge"
                }
                _ => {
                    *e = Some(Edges::uniform(0.0, 1.0, 0));
                    return "n = 0";
                }
            };
            *e = Some(Edges::explicit(v));
            why
        };
        g.bad = Some(match axis {
            0 => {
                let mut r = Some(g.radial.clone());
                let w = corrupt(&mut r, rng);
                g.radial = r.unwrap();
                w
            }
            1 => corrupt(&mut g.polar, rng),
            _ => corrupt(&mut g.azimuthal, rng),
        });
    } else if rng.chance(0.03) {
        g.center.x = rng.pick(&[f64::NAN, f64::INFINITY]);
        g.bad = Some("non-finite centre");
    } else if rng.chance(0.03) {
        g.radial = Edges::explicit(vec![-s * 0.1, s]);
        g.bad = Some("negative radius");
    } else if rng.chance(0.03) {
        g.azimuthal = Some(Edges::uniform(0.0, TAU + 0.1, 3));
        g.bad = Some("range > 2 pi");
    } else if rng.chance(0.03) && conv == Convention::Physics {
        g.polar = Some(Edges::uniform(-0.1, 1.0, 3));
        g.bad = Some("theta < 0");
    }
    g
}

/// A random ray for `g` (with direction `shared_dir` if given, as in an orthographic
/// packet), sometimes invalid.
pub fn ray(rng: &mut Rng, g: &SphericalGrid, shared_dir: Option<DVec3>) -> Ray {
    let c = g.center();
    let r = g.r_max();
    let radii = g.radial_edges();
    let u = rng.direction();
    // origin
    let dist_factor = match rng.below(14) {
        0 => 0.0,
        1 => 0.5,
        2 => 1.0,
        3 => 1.0000001,
        4 => 2.0,
        5 => 10.0,
        6 => 1e6,
        7 => 1e12,
        8 => 1e17,
        9 => 2f64.powi(30),
        10 => rng.unit(),
        11 => radii[rng.below(radii.len())] / r,
        12 => rng.range(1.0, 3.0),
        _ => 3.0,
    };
    let mut o = c + u * (r * dist_factor);
    let mut d = match shared_dir {
        Some(d) => d,
        None => match rng.below(12) {
            0 => -u, // through centre
            1 => rng.pick(&[
                DVec3::X,
                DVec3::Y,
                DVec3::Z,
                -DVec3::X,
                -DVec3::Y,
                -DVec3::Z,
            ]),
            2 => {
                // tangent to a shell
                let k = rng.below(radii.len());
                let rk = radii[k];
                let w = u.any_orthonormal_vector();
                o = c + u * rk - w * (r * rng.range(1.0, 3.0));
                w
            }
            3 => {
                // in a fan boundary plane
                let edges = if rng.chance(0.5) {
                    g.polar_edges()
                } else {
                    g.azimuthal_edges()
                };
                let a = edges[rng.below(edges.len())];
                let (ca, sa) = (a.cos(), a.sin());
                let seedaz = g.convention() == Convention::Seed && rng.chance(0.5);
                let p = |rho: f64, t: f64| {
                    if seedaz {
                        DVec3::new(rho * ca, t, rho * sa)
                    } else {
                        DVec3::new(rho * ca, rho * sa, t)
                    }
                };
                o = c + p(r * rng.range(0.0, 2.0), r * rng.range(-2.0, 2.0));
                let q = c + p(r * rng.range(-1.0, 1.0), r * rng.range(-1.0, 1.0));
                q - o
            }
            4 => {
                // along an axis line through the centre, origin on the axis
                let ax = rng.pick(&[DVec3::X, DVec3::Y, DVec3::Z]);
                o = c + ax * (r * rng.range(-2.0, 2.0));
                if rng.chance(0.5) {
                    o += rng.direction() * (r * rng.pick(&[1e-17, 1e-9, 0.1]));
                }
                ax * rng.pick(&[1.0, -1.0])
            }
            5 => {
                // along a theta cone generator
                let edges = g.polar_edges();
                let th = edges[rng.below(edges.len())];
                let ph = rng.range(0.0, TAU);
                let gn = DVec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos());
                o = c + gn * (r * rng.range(-2.0, 2.0));
                gn
            }
            6 => {
                // nearly through the centre
                let e = rng.pick(&[1e-300, 1e-100, 1e-16, 1e-12, 1e-8]);
                (c + rng.direction() * (r * e)) - o
            }
            7 => {
                // at a random point of the ball
                (c + rng.direction() * (r * rng.unit())) - o
            }
            _ => rng.direction(),
        },
    };
    if shared_dir.is_none() {
        let m = match rng.below(12) {
            0 => 1e-300,
            1 => 1e300,
            2 => 1e-30,
            3 => 1e30,
            4 => 5e-324,
            5 => r,
            6 => 1.0 / r,
            7 => 2f64.powi(rng.below(2000) as i32 - 1000),
            _ => 1.0,
        };
        d *= m;
        if rng.chance(0.02) {
            d = DVec3::ZERO;
        }
        if rng.chance(0.01) {
            d.y = f64::NAN;
        }
        if rng.chance(0.01) {
            d.z = f64::INFINITY;
        }
        if rng.chance(0.01) {
            o.x = f64::NAN;
        }
        if rng.chance(0.005) {
            o.y = f64::NEG_INFINITY;
        }
        if rng.chance(0.005) {
            d = DVec3::splat(f64::MAX);
        }
    }
    // times
    let dl = d.length();
    let t_scale = if dl > 0.0 && dl.is_finite() {
        r / dl
    } else {
        1.0
    };
    let tc = if dl > 0.0 && dl.is_finite() {
        -(o - c).dot(d) / (dl * dl)
    } else {
        0.0
    };
    let (tb, te) = match rng.below(14) {
        0..=3 => (0.0, f64::INFINITY),
        4 => {
            let a = tc + t_scale * rng.range(-2.0, 2.0);
            let b = tc + t_scale * rng.range(-2.0, 2.0);
            (a.min(b), a.max(b))
        }
        5 => {
            let a = tc + t_scale * rng.range(-2.0, 2.0);
            let b = tc + t_scale * rng.range(-2.0, 2.0);
            (a.max(b), a.min(b)) // reversed (maybe equal)
        }
        6 => {
            let a = tc + t_scale * rng.range(-1.0, 1.0);
            (a, a)
        }
        7 => (tc, f64::INFINITY),
        8 => (
            rng.pick(&[f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -1e300, 1e300]),
            f64::INFINITY,
        ),
        9 => (
            0.0,
            rng.pick(&[f64::NAN, f64::NEG_INFINITY, 1e300, f64::MAX, -0.0, 5e-324]),
        ),
        10 => (-f64::MAX, f64::MAX),
        11 => (tc - t_scale, tc + t_scale),
        12 => (-1e300, f64::INFINITY),
        _ => (0.0, tc + t_scale * rng.range(-1.5, 1.5)),
    };
    Ray::with_range(o, d, tb, te)
}
