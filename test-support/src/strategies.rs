//! Random grids and rays for the property suites (`tests/all/oracle.rs`, `tests/all/packets.rs`),
//! as proptest strategies over specs that print reproducibly.
use crate::{GridSpec, Rng, oracle};
use glam::DVec3;
use proptest::collection::vec;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use spherical_traversal::{Convention, Edges, Ray, SphericalGrid};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

// ---------------------------------------------------------------------------------------
// Random grids.

pub fn vec3(lo: f64, hi: f64) -> impl Strategy<Value = DVec3> {
    (lo..hi, lo..hi, lo..hi).prop_map(|(x, y, z)| DVec3::new(x, y, z))
}

/// Strictly increasing edges from `lo` to `hi` (both exact) with gaps in proportion to
/// `weights[..n]` (each in `[0.05, 1]`, so no gap is below `0.05 / n` of the range).
pub fn weighted_edges(lo: f64, hi: f64, weights: &[f64]) -> Vec<f64> {
    let total: f64 = weights.iter().sum();
    let mut edges = vec![lo];
    let mut acc = 0.0;
    for w in &weights[..weights.len() - 1] {
        acc += w;
        edges.push(lo + (hi - lo) * acc / total);
    }
    edges.push(hi);
    edges
}

/// Radial edges with outer radius `r_max`: solid or hollow, uniform, log-spaced or
/// irregular, 1 to 20 shells.
pub fn radial_edges(r_max: f64) -> impl Strategy<Value = Edges> {
    let n = 1usize..=20;
    prop_oneof![
        n.clone().prop_map(move |n| Edges::uniform(0.0, r_max, n)),
        (n.clone(), 0.01..0.8f64).prop_map(move |(n, f)| Edges::uniform(f * r_max, r_max, n)),
        (n.clone(), -3.0..-0.3f64).prop_map(move |(n, e)| Edges::log_spaced(
            10f64.powf(e) * r_max,
            r_max,
            n
        )),
        (
            n,
            prop_oneof![Just(0.0), 0.01..0.5f64],
            vec(0.05..1.0f64, 20)
        )
            .prop_map(move |(n, f, w)| Edges::explicit(weighted_edges(
                f * r_max,
                r_max,
                &w[..n]
            ))),
    ]
}

/// Uniform or irregular edges over `[lo, hi]`, at most 20 bins and none narrower than
/// 1e-3 rad.
pub fn angular_edges(range: impl Strategy<Value = (f64, f64)>) -> impl Strategy<Value = Edges> {
    (range, 1usize..=20, any::<bool>(), vec(0.05..1.0f64, 20)).prop_map(
        |((lo, hi), n, uniform, w)| {
            let n = n.min(((hi - lo) * 50.0).floor().max(1.0) as usize);
            if uniform {
                Edges::uniform(lo, hi, n)
            } else {
                Edges::explicit(weighted_edges(lo, hi, &w[..n]))
            }
        },
    )
}

/// A sector of width `w` placed at `u` in `[0, 1]` of the allowed span `[-4 pi, 4 pi]`.
pub fn place(w: f64, u: f64) -> (f64, f64) {
    let span = 4.0 * PI - 1e-9;
    let lo = -span + u * (2.0 * span - w);
    (lo, lo + w)
}

/// Ranges of a fan angle: full circles (at 0 or shifted), narrow sectors, sectors wider
/// than pi, arbitrary ones, and ones straddling angle 0.
pub fn fan_range() -> impl Strategy<Value = (f64, f64)> {
    prop_oneof![
        Just((0.0, TAU)),
        (-4.0 * PI + 1e-9..2.0 * PI - 1e-9).prop_map(|lo| (lo, lo + TAU)),
        (0.01..0.3f64, 0.0..1.0f64).prop_map(|(w, u)| place(w, u)),
        (PI + 0.01..TAU - 0.01, 0.0..1.0f64).prop_map(|(w, u)| place(w, u)),
        (0.01..TAU - 0.01, 0.0..1.0f64).prop_map(|(w, u)| place(w, u)),
        (0.01..TAU - 0.01, 0.02..0.98f64).prop_map(|(w, f)| (-f * w, -f * w + w)),
    ]
}

/// Ranges of physics theta: the whole sphere, hemispheres, caps and bands.
pub fn theta_range() -> impl Strategy<Value = (f64, f64)> {
    prop_oneof![
        Just((0.0, PI)),
        Just((0.0, FRAC_PI_2)),
        Just((FRAC_PI_2, PI)),
        (0.01..PI).prop_map(|hi| (0.0, hi)),
        (0.0..PI - 0.01).prop_map(|lo| (lo, PI)),
        (0.0..PI - 0.01, 0.0..1.0f64)
            .prop_map(|(lo, u)| (lo, (lo + 0.01 + u * (PI - lo - 0.01)).min(PI))),
    ]
}

/// Theta edges one of which is a hair (`1e-14.5` to `1e-4` rad, either side) off the
/// equator: a nearly flat cone, as the range's top or bottom edge or inside it.
pub fn nearly_flat_theta_edges() -> impl Strategy<Value = Edges> {
    let hair = (-14.5..-4.0f64, any::<bool>()).prop_map(|(e, up)| {
        let delta = 10f64.powf(e);
        if up { delta } else { -delta }
    });
    (hair, 0usize..3, 1usize..=10, 1usize..=10).prop_map(|(delta, kind, n1, n2)| {
        let flat = FRAC_PI_2 + delta;
        match kind {
            0 => Edges::uniform(0.0, flat, n1),
            1 => Edges::uniform(flat, PI, n2),
            _ => {
                let mut edges: Vec<f64> = (0..n1).map(|j| flat * j as f64 / n1 as f64).collect();
                edges.extend((0..=n2).map(|j| flat + (PI - flat) * j as f64 / n2 as f64));
                *edges.last_mut().unwrap() = PI;
                Edges::explicit(edges)
            }
        }
    })
}

/// Theta edges whose lowest edge lies `1e-7` to `1e-2` rad from the north pole or whose
/// highest edge lies that close to the south pole: a narrow cone (others >= 0.01 apart).
pub fn near_pole_theta_edges() -> impl Strategy<Value = Edges> {
    (
        -7.0..-2.0f64,
        any::<bool>(),
        0.05..PI - 0.1,
        1usize..=10,
        any::<bool>(),
    )
        .prop_map(|(e, north, far, n, uniform)| {
            let narrow = 10f64.powf(e);
            let (lo, hi) = if north {
                (narrow, narrow + far)
            } else {
                (PI - narrow - far, PI - narrow)
            };
            // Quadratic spacing: the narrowest bin, (hi - lo) / n^2, stays above 3e-3.
            let n = n.min((far * 10.0) as usize).max(1);
            if uniform {
                Edges::uniform(lo, hi, n)
            } else {
                let mut edges: Vec<f64> = (0..=n)
                    .map(|j| lo + (hi - lo) * (j as f64 / n as f64).powi(2))
                    .collect();
                edges[n] = hi;
                Edges::explicit(edges)
            }
        })
}

/// Random grids of `convention` (polar edges as in [`fan_range`] / [`theta_range`]).
pub fn grid_spec(convention: Convention) -> impl Strategy<Value = GridSpec> {
    let polar = match convention {
        Convention::Seed => angular_edges(fan_range()).boxed(),
        Convention::Physics => angular_edges(theta_range()).boxed(),
    };
    grid_spec_with(convention, polar)
}

/// Random grids of `convention` with polar edges from `polar`.
pub fn grid_spec_with(
    convention: Convention,
    polar: BoxedStrategy<Edges>,
) -> impl Strategy<Value = GridSpec> {
    (-3.0..3.0f64, vec3(-10.0, 10.0))
        .prop_flat_map(move |(e, c)| {
            let r_max = 10f64.powf(e);
            (
                Just(c * r_max),
                radial_edges(r_max),
                polar.clone(),
                angular_edges(fan_range()),
            )
        })
        .prop_map(move |(center, radial, polar, azimuthal)| GridSpec {
            convention,
            center,
            radial,
            polar: Some(polar),
            azimuthal: Some(azimuthal),
            bad: None,
        })
}

// ---------------------------------------------------------------------------------------
// Random rays.

/// A ray in units of the grid (positions in `r_max` around the centre, times in the
/// ray's crossing scale), turned into a concrete [`Ray`] by [`RaySpec::ray`].
#[derive(Clone, Debug)]
pub struct RaySpec {
    pub origin: Origin,
    pub aim: Aim,
    /// Direction magnitude: `10^log_speed` times the unit-scale direction.
    pub log_speed: f64,
    pub range: TimeRange,
}

#[derive(Clone, Debug)]
pub enum Origin {
    /// This point (in `r_max` around the centre).
    At(DVec3),
    /// A point of the grid: the first of a pseudo-random sequence (from this seed) of
    /// points of the cube `[-1, 1]^3` that lies in a voxel.
    InGrid(u64),
}

/// The first of the points of `[-1, 1]^3` drawn from `seed` that lies in a voxel of
/// `grid` (in `r_max` around the centre), or the last one drawn if none of 2000 does.
fn point_in_grid(grid: &SphericalGrid, seed: u64) -> DVec3 {
    point_in_grid_where(grid, seed, |_| true)
}

/// The first of the points of `[-1, 1]^3` drawn from `seed` that lies in a voxel of
/// `grid` and satisfies `want` (the first in a voxel if none of 2000 does; the last drawn
/// if none is in a voxel).
fn point_in_grid_where(grid: &SphericalGrid, seed: u64, want: impl Fn(DVec3) -> bool) -> DVec3 {
    let mut rng = Rng(seed);
    let (mut first, mut last) = (None, DVec3::ZERO);
    for _ in 0..2000 {
        last = rng.in_cube(1.0);
        if oracle::classify(grid, grid.center() + last * grid.r_max()).is_some() {
            if want(last) {
                return last;
            }
            first.get_or_insert(last);
        }
    }
    first.unwrap_or(last)
}

#[derive(Clone, Debug)]
pub enum Aim {
    /// Along this direction (mostly misses from outside).
    Along(DVec3),
    /// Through this point (in `r_max` around the centre; hits the ball if inside it, and
    /// a hollow core or a sector's opening if near the centre).
    Through(DVec3),
    /// Through a point of the grid: the first of a pseudo-random sequence (from this seed)
    /// of points of the cube `[-1, 1]^3` that lies in a voxel.
    IntoGrid(u64),
    /// Through the point at `|z| = height` (times `r_max`) on the side of the pole
    /// nearest to a theta edge, at `spread` times that cone's radius from the z axis.
    NearAxis { height: f64, spread: f64, phi: f64 },
    /// Along the line through two grid points on opposite sides of the centre (drawn as
    /// [`Origin::InGrid`] draws from `from`, and the first from `to` with a negative dot
    /// product with it), from as far before the first as the spec's origin is from the
    /// centre: through a hollow core or across a sector's opening it leaves the grid and
    /// comes back.
    Across { from: u64, to: u64 },
    /// Nearly tangent to shell edge `shell % (N + 1)`: the line whose closest approach to
    /// the centre is the point at that radius times `1 + offset` in the direction of the
    /// grid point [`Origin::InGrid`] would draw from `at`, and whose direction is the part
    /// of `side` orthogonal to that point. The origin is moved onto that line, as far
    /// before the closest approach as the spec's origin is from the centre.
    Grazing {
        shell: u64,
        offset: f64,
        at: u64,
        side: DVec3,
    },
}

#[derive(Clone, Debug)]
pub enum TimeRange {
    /// `[0, inf)`.
    FromZero,
    /// `[t_f + b T, inf)`, with `t_f` the time at which the ray passes the point it is
    /// aimed at (its closest approach to the centre if none) and `T` the time it takes to
    /// cross the outer radius.
    From(f64),
    /// `[t_f - before T, t_f + after T]` (`before + after > 0`).
    Between(f64, f64),
}

/// Random rays: from inside, near or far, aimed at the grid (most), grazing a shell, or
/// anywhere, any speed and range. `tests/all/oracle.rs` (`random_cases_are_a_useful_mix`)
/// bounds the mix.
pub fn ray_spec() -> impl Strategy<Value = RaySpec> {
    let aim = prop_oneof![
        1 => vec3(-1.0, 1.0).prop_map(Aim::Along),
        1 => vec3(-1.2, 1.2).prop_map(Aim::Through),
        1 => vec3(-0.3, 0.3).prop_map(Aim::Through),
        9 => any::<u64>().prop_map(Aim::IntoGrid),
        4 => (any::<u64>(), any::<u64>()).prop_map(|(from, to)| Aim::Across { from, to }),
        3 => (any::<u64>(), -6.0..-2.0f64, any::<bool>(), any::<u64>(), vec3(-1.0, 1.0))
            .prop_map(|(shell, log_offset, outside, at, side)| Aim::Grazing {
                shell,
                offset: if outside { 1.0 } else { -1.0 } * 10f64.powf(log_offset),
                at,
                side,
            }),
    ];
    ray_spec_with(aim.boxed())
}

/// Random rays aimed at a point near the z axis, inside or just outside the theta cone
/// closest to a pole.
pub fn ray_spec_near_axis() -> impl Strategy<Value = RaySpec> {
    let aim =
        (0.05..0.95f64, 0.0..2.0f64, -PI..PI).prop_map(|(height, spread, phi)| Aim::NearAxis {
            height,
            spread,
            phi,
        });
    ray_spec_with(aim.boxed())
}

/// Random rays with the given aim.
pub fn ray_spec_with(aim: BoxedStrategy<Aim>) -> impl Strategy<Value = RaySpec> {
    let unit = || {
        vec3(-1.0, 1.0)
            .prop_filter("direction away from 0", |v| v.length() > 0.1)
            .prop_map(|v| v.normalize())
    };
    let origin = prop_oneof![
        2 => vec3(-1.0, 1.0).prop_map(Origin::At),
        1 => any::<u64>().prop_map(Origin::InGrid),
        2 => (unit(), 1.0..3.0f64).prop_map(|(u, s)| Origin::At(u * s)),
        2 => (unit(), 3.0..30.0f64).prop_map(|(u, s)| Origin::At(u * s)),
    ];
    // Ranges that mostly overlap the grid's chord (`scale` is about the time to cross
    // the grid and reach it), some of them starting or ending inside it.
    let range = prop_oneof![
        2 => Just(TimeRange::FromZero),
        1 => (-1.5..0.5f64).prop_map(TimeRange::From),
        2 => (-0.1..1.5f64, -0.1..1.5f64)
            .prop_filter("a range of positive length", |(b, a)| b + a > 0.05)
            .prop_map(|(before, after)| TimeRange::Between(before, after)),
    ];
    (origin, aim, -4.0..4.0f64, range).prop_map(|(origin, aim, log_speed, range)| RaySpec {
        origin,
        aim,
        log_speed,
        range,
    })
}

impl RaySpec {
    /// The concrete ray for `grid`, or `None` for a (rare) degenerate direction.
    pub fn ray(&self, grid: &SphericalGrid) -> Option<Ray> {
        let r = grid.r_max();
        let mut origin = match self.origin {
            Origin::At(p) => p,
            Origin::InGrid(seed) => point_in_grid(grid, seed),
        };
        // The direction in grid units, and the time (in the same units) at which the ray
        // passes the point it is aimed at (`None`: it is aimed at none).
        let mut focus = Some(1.0);
        let unit_dir = match self.aim {
            Aim::Along(v) => {
                focus = None;
                v
            }
            Aim::Through(p) => p - origin,
            // Falls back to the last point tried (not the centre: rays through the
            // centre are degenerate) if no point lies in the grid.
            Aim::IntoGrid(seed) => point_in_grid(grid, seed) - origin,
            Aim::Across { from, to } => {
                let a = point_in_grid(grid, from);
                let b = point_in_grid_where(grid, to, |p| p.dot(a) < 0.0);
                let d = (b - a).normalize_or_zero();
                if d == DVec3::ZERO {
                    focus = None;
                    DVec3::X
                } else {
                    focus = Some(origin.length());
                    origin = a - d * origin.length();
                    d
                }
            }
            Aim::Grazing {
                shell,
                offset,
                at,
                side,
            } => {
                let edges = grid.radial_edges();
                let rho = edges[(shell % edges.len() as u64) as usize] / r * (1.0 + offset);
                let u = point_in_grid(grid, at).normalize_or_zero();
                let d = side - u * side.dot(u);
                if rho <= 0.0 || u == DVec3::ZERO || d.length() < 1e-3 {
                    focus = None;
                    side
                } else {
                    let d = d.normalize();
                    focus = Some(origin.length());
                    origin = u * rho - d * origin.length();
                    d
                }
            }
            Aim::NearAxis {
                height,
                spread,
                phi,
            } => {
                let e = grid.polar_edges();
                let (lo, hi) = (e[0], e[e.len() - 1]);
                let (theta, z) = if lo < PI - hi {
                    (lo, height)
                } else {
                    (PI - hi, -height)
                };
                let rho = theta.tan() * height * spread;
                DVec3::new(rho * phi.cos(), rho * phi.sin(), z) - origin
            }
        };
        if unit_dir.length() < 1e-3 {
            return None;
        }
        let direction = unit_dir * 10f64.powf(self.log_speed);
        let scale = r / direction.length();
        let origin = grid.center() + origin * r;
        let t_f = match focus {
            Some(f) => f * r / 10f64.powf(self.log_speed),
            None => -(origin - grid.center()).dot(direction) / direction.length_squared(),
        };
        let (t_begin, t_end) = match self.range {
            TimeRange::FromZero => (0.0, f64::INFINITY),
            TimeRange::From(b) => (t_f + b * scale, f64::INFINITY),
            TimeRange::Between(before, after) => (t_f - before * scale, t_f + after * scale),
        };
        Some(Ray::with_range(origin, direction, t_begin, t_end))
    }
}

/// `cases` random cases per property, or `PROPTEST_CASES` if set (for deeper searches),
/// from a fixed seed unless `PROPTEST_RNG_SEED` gives another: the test command runs the
/// same cases every time (its result depends on the code, not on the run), and a search
/// for new ones sets a seed of its own.
pub fn config(cases: u32) -> Config {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(cases);
    let rng_seed = match std::env::var_os("PROPTEST_RNG_SEED") {
        Some(_) => Config::default().rng_seed,
        None => RngSeed::Fixed(FIXED_SEED),
    };
    Config {
        cases,
        rng_seed,
        // Failures are turned into named regression tests by hand.
        failure_persistence: None,
        ..Config::default()
    }
}

/// The property tests' seed when `PROPTEST_RNG_SEED` is not set.
const FIXED_SEED: u64 = 0x5EED_F5E7;
