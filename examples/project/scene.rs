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

/// The models' names, for messages.
pub const MODELS: [&str; 3] = ["disc", "wind", "uniform"];

/// A model's value at `(r, theta, phi)` (physics convention), or `None` for an unknown name.
fn model(name: &str) -> Option<fn(f64, f64, f64) -> f64> {
    Some(match name {
        "disc" => disc,
        "wind" => |r, _, _| 1.0 / (r * r),
        "uniform" => |_, _, _| 1.0,
        _ => return None,
    })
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

/// The field of model `name` on `grid`, sampled at each voxel's centre (mid radius, mid
/// angles), in native order; or why not.
pub fn field(grid: &SphericalGrid, name: &str) -> Result<Vec<f64>, String> {
    let f = model(name).ok_or_else(|| {
        format!(
            "unknown model '{name}' (expected one of: {})",
            MODELS.join(", ")
        )
    })?;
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
                out.push(f(r, t, p));
            }
        }
    }
    Ok(out)
}
