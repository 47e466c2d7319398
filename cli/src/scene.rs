//! The built-in scene: a physics-convention grid with log-spaced shells and a hollow core,
//! and analytic fields to put on a grid (`--model`).

use spherical_traversal::{Convention, Edges, SphericalGrid};
use std::f64::consts::{PI, TAU};

/// The demo's grid: 96 log-spaced shells from r = 0.05 to 1, 64 theta cones, 128 phi
/// half-planes.
pub fn demo_grid() -> SphericalGrid {
    SphericalGrid::builder(Convention::Physics)
        .radial(Edges::log_spaced(0.05, 1.0, 96))
        .polar(Edges::uniform(0.0, PI, 64))
        .azimuthal(Edges::uniform(0.0, TAU, 128))
        .build()
        .expect("the demo grid is valid")
}

/// A built-in field (`--model`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Model {
    /// A flared disc with two spiral arms in a clumpy `r^-2` wind: the demo's.
    #[default]
    Disc,
    /// `1 / r^2`.
    Wind,
    /// 1 everywhere.
    Uniform,
}

/// The models by name.
pub const MODELS: &[(&str, Model)] = &[
    ("disc", Model::Disc),
    ("wind", Model::Wind),
    ("uniform", Model::Uniform),
];

impl Model {
    /// The model's value at `(r, theta, phi)` (physics convention).
    fn at(self, r: f64, theta: f64, phi: f64) -> f64 {
        match self {
            Model::Disc => disc(r, theta, phi),
            Model::Wind => 1.0 / (r * r),
            Model::Uniform => 1.0,
        }
    }
}

/// A flared disc with two logarithmic spiral arms, inside a clumpy r^-2 wind.
fn disc(r: f64, theta: f64, phi: f64) -> f64 {
    let (z, cyl) = (r * theta.cos(), r * theta.sin());
    let h = 0.06 * cyl + 0.005;
    let pitch = 0.3f64; // radians
    let phase = phi - (cyl / 0.05).max(1e-3).ln() / pitch.tan();
    let arms = (-(1.0 - (2.0 * phase).cos()) / 0.25).exp();
    let disc = (-(z * z) / (2.0 * h * h)).exp() * (0.3 + 3.0 * arms) / cyl.max(0.02);
    let wave = (23.0 * phi).sin() * (17.0 * theta).sin() * (9.0 * r.ln()).sin();
    let clumps = (1.0 + wave).powi(4);
    disc + 0.002 * clumps / (r * r)
}

/// The field of `model` on `grid`, sampled at each voxel's centre (mid radius, mid
/// angles), in native order; or why not.
pub fn field(grid: &SphericalGrid, model: Model) -> Result<Vec<f64>, String> {
    if grid.convention() != Convention::Physics {
        return Err("--model needs a physics-convention grid (--convention physics)".into());
    }
    let mid = |e: &[f64]| {
        e.windows(2)
            .map(|w| 0.5 * (w[0] + w[1]))
            .collect::<Vec<_>>()
    };
    let (rs, ts, ps) = (
        mid(grid.radial_edges()),
        mid(grid.polar_edges()),
        mid(grid.azimuthal_edges()),
    );
    let mut out = Vec::with_capacity(rs.len() * ts.len() * ps.len());
    for &r in &rs {
        for &t in &ts {
            for &p in &ps {
                out.push(model.at(r, t, p));
            }
        }
    }
    Ok(out)
}
