//! Grids the suites use often, and grids and rays as code ([`GridSpec`], [`ray_code`]).

use glam::DVec3;
use spherical_traversal::{Convention, Edges, GridError, Ray, SphericalGrid};
use std::f64::consts::{PI, TAU};

/// Seed-convention grid with full angular ranges.
pub fn seed_grid(radial: Edges, n_polar: usize, n_azimuthal: usize) -> SphericalGrid {
    seed_grid_at(DVec3::ZERO, radial, n_polar, n_azimuthal)
}

/// Seed-convention grid with full angular ranges, centred at `center`.
pub fn seed_grid_at(
    center: DVec3,
    radial: Edges,
    n_polar: usize,
    n_azimuthal: usize,
) -> SphericalGrid {
    SphericalGrid::builder(Convention::Seed)
        .center(center)
        .radial(radial)
        .polar(Edges::uniform(0.0, TAU, n_polar))
        .azimuthal(Edges::uniform(0.0, TAU, n_azimuthal))
        .build()
        .unwrap()
}

/// Physics-convention grid with full angular ranges.
pub fn physics_grid(radial: Edges, n_theta: usize, n_phi: usize) -> SphericalGrid {
    SphericalGrid::builder(Convention::Physics)
        .radial(radial)
        .polar(Edges::uniform(0.0, PI, n_theta))
        .azimuthal(Edges::uniform(0.0, TAU, n_phi))
        .build()
        .unwrap()
}

/// A grid kept as its builder's inputs, so that a failure prints as code that reproduces
/// it: the property suites' random grids and the fuzzer's.
#[derive(Clone, Debug)]
pub struct GridSpec {
    pub convention: Convention,
    pub center: DVec3,
    pub radial: Edges,
    /// `None`: the builder's default (one bin over the full range).
    pub polar: Option<Edges>,
    /// `None`: the builder's default (one bin over the full range).
    pub azimuthal: Option<Edges>,
    /// Why the spec is invalid, if it was made so (its build must fail).
    pub bad: Option<&'static str>,
}

impl GridSpec {
    /// Builds the grid.
    pub fn try_build(&self) -> Result<SphericalGrid, GridError> {
        let mut b = SphericalGrid::builder(self.convention)
            .center(self.center)
            .radial(self.radial.clone());
        if let Some(p) = &self.polar {
            b = b.polar(p.clone());
        }
        if let Some(a) = &self.azimuthal {
            b = b.azimuthal(a.clone());
        }
        b.build()
    }

    /// Builds the grid of a spec meant to be valid (panics, printing the spec, if not).
    #[track_caller]
    pub fn build(&self) -> SphericalGrid {
        self.try_build()
            .unwrap_or_else(|e| panic!("valid grid {self:?} rejected: {e}"))
    }

    /// The builder calls as Rust code.
    pub fn code(&self) -> String {
        let c = self.center;
        let mut s = format!(
            "SphericalGrid::builder(Convention::{:?})\n    .center(DVec3::new({:?}, {:?}, {:?}))\n    .radial({})",
            self.convention,
            c.x,
            c.y,
            c.z,
            edges_code(&self.radial)
        );
        if let Some(p) = &self.polar {
            s += &format!("\n    .polar({})", edges_code(p));
        }
        if let Some(a) = &self.azimuthal {
            s += &format!("\n    .azimuthal({})", edges_code(a));
        }
        s + "\n    .build()"
    }
}

/// `e` as Rust code.
pub fn edges_code(e: &Edges) -> String {
    match e {
        Edges::Uniform { lo, hi, n } => format!("Edges::uniform({lo:?}, {hi:?}, {n})"),
        Edges::Explicit(v) => format!("Edges::explicit(vec!{v:?})"),
        Edges::LogSpaced { lo, hi, n } => format!("Edges::log_spaced({lo:?}, {hi:?}, {n})"),
    }
}

/// `r` as Rust code.
pub fn ray_code(r: &Ray) -> String {
    let (o, d) = (r.origin, r.direction);
    format!(
        "Ray::with_range(DVec3::new({:?}, {:?}, {:?}), DVec3::new({:?}, {:?}, {:?}), {:?}, {:?})",
        o.x, o.y, o.z, d.x, d.y, d.z, r.t_begin, r.t_end
    )
}
