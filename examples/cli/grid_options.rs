//! The grid options the command-line examples share (SPEC section 5): `--center`,
//! `--radial`, `--radial-edges`, `--polar`, `--polar-edges`, `--azimuthal`,
//! `--azimuthal-edges`, `--convention`.

use glam::DVec3;
use spherical_traversal::{Convention, Edges, SphericalGrid};

/// The grid options' names (each takes a value).
pub const NAMES: [&str; 8] = [
    "--center",
    "--radial",
    "--radial-edges",
    "--polar",
    "--polar-edges",
    "--azimuthal",
    "--azimuthal-edges",
    "--convention",
];

/// The grid options given so far.
#[derive(Default)]
pub struct GridOptions {
    center: Option<DVec3>,
    radial: Option<Edges>,
    polar: Option<Edges>,
    azimuthal: Option<Edges>,
    convention: Option<Convention>,
}

/// `value` as comma-separated numbers, or why not.
pub fn numbers(option: &str, value: &str) -> Result<Vec<f64>, String> {
    value
        .split(',')
        .map(|s| {
            s.trim()
                .parse::<f64>()
                .map_err(|_| format!("{option}: cannot parse '{s}' as a number"))
        })
        .collect()
}

/// `value` as `X,Y,Z`, or why not.
pub fn vector(option: &str, value: &str) -> Result<DVec3, String> {
    match numbers(option, value)?[..] {
        [x, y, z] => Ok(DVec3::new(x, y, z)),
        _ => Err(format!("{option} expects X,Y,Z, got '{value}'")),
    }
}

/// `value` as uniform edges `MIN,MAX,N`, or why not.
fn uniform(option: &str, value: &str) -> Result<Edges, String> {
    let parts: Vec<&str> = value.split(',').collect();
    if parts.len() != 3 {
        return Err(format!("{option} expects MIN,MAX,N, got '{value}'"));
    }
    let lo = numbers(option, parts[0])?[0];
    let hi = numbers(option, parts[1])?[0];
    let n = parts[2].trim().parse::<usize>().map_err(|_| {
        format!(
            "{option}: N must be a non-negative integer, got '{}'",
            parts[2]
        )
    })?;
    Ok(Edges::uniform(lo, hi, n))
}

impl GridOptions {
    /// Takes grid option `name` (one of [`NAMES`]) with `value`.
    pub fn set(&mut self, name: &str, value: &str) -> Result<(), String> {
        match name {
            "--center" => self.center = Some(vector(name, value)?),
            "--radial" => self.radial = Some(uniform(name, value)?),
            "--radial-edges" => self.radial = Some(Edges::explicit(numbers(name, value)?)),
            "--polar" => self.polar = Some(uniform(name, value)?),
            "--polar-edges" => self.polar = Some(Edges::explicit(numbers(name, value)?)),
            "--azimuthal" => self.azimuthal = Some(uniform(name, value)?),
            "--azimuthal-edges" => self.azimuthal = Some(Edges::explicit(numbers(name, value)?)),
            "--convention" => {
                self.convention = Some(match value {
                    "seed" => Convention::Seed,
                    "physics" => Convention::Physics,
                    _ => {
                        return Err(format!(
                            "--convention must be seed or physics, got '{value}'"
                        ));
                    }
                })
            }
            _ => return Err(format!("unknown option '{name}'")),
        }
        Ok(())
    }

    /// Whether any grid option was given.
    #[allow(dead_code)] // the walk example always builds its grid from the options
    pub fn any(&self) -> bool {
        self.center.is_some()
            || self.radial.is_some()
            || self.polar.is_some()
            || self.azimuthal.is_some()
            || self.convention.is_some()
    }

    /// The grid (convention `default_convention` unless one was given), or why not.
    pub fn build(self, default_convention: Convention) -> Result<SphericalGrid, String> {
        let radial = self
            .radial
            .ok_or("--radial MIN,MAX,N or --radial-edges E0,...,EN is required")?;
        let mut builder = SphericalGrid::builder(self.convention.unwrap_or(default_convention))
            .center(self.center.unwrap_or(DVec3::ZERO))
            .radial(radial);
        if let Some(p) = self.polar {
            builder = builder.polar(p);
        }
        if let Some(a) = self.azimuthal {
            builder = builder.azimuthal(a);
        }
        builder.build().map_err(|e| format!("bad grid: {e}"))
    }
}
