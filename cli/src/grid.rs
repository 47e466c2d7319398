//! The grid options both commands take (SPEC section 5), and the parsers of the numbers,
//! vectors and names the options hold.

use clap::builder::{PossibleValuesParser, TypedValueParser};
use glam::DVec3;
use spherical_traversal::{BoundaryTie, Convention, Edges, SphericalGrid};
use std::str::FromStr;

/// The grid: its centre and the edges of its three axes. The convention is each command's
/// own option, since their defaults differ.
#[derive(clap::Args, Debug, Default)]
#[command(next_help_heading = "Grid (radians for angles)")]
pub struct GridArgs {
    /// The grid's centre [default: 0,0,0]
    #[arg(long, value_name = "X,Y,Z", value_parser = vector, allow_hyphen_values = true)]
    pub center: Option<DVec3>,
    /// N uniform radial shells from MIN to MAX
    #[arg(long, value_name = "MIN,MAX,N", value_parser = uniform, allow_hyphen_values = true,
          conflicts_with = "radial_edges")]
    pub radial: Option<Edges>,
    /// The radial edges, strictly increasing
    #[arg(long, value_name = "E0,...,EN", value_parser = explicit, allow_hyphen_values = true)]
    pub radial_edges: Option<Edges>,
    /// N uniform polar sections [default: one over the convention's whole range]
    #[arg(long, value_name = "MIN,MAX,N", value_parser = uniform, allow_hyphen_values = true,
          conflicts_with = "polar_edges")]
    pub polar: Option<Edges>,
    /// The polar edges, strictly increasing
    #[arg(long, value_name = "E0,...,EN", value_parser = explicit, allow_hyphen_values = true)]
    pub polar_edges: Option<Edges>,
    /// N uniform azimuthal sections [default: one over 2 pi]
    #[arg(long, value_name = "MIN,MAX,N", value_parser = uniform, allow_hyphen_values = true,
          conflicts_with = "azimuthal_edges")]
    pub azimuthal: Option<Edges>,
    /// The azimuthal edges, strictly increasing
    #[arg(long, value_name = "E0,...,EN", value_parser = explicit, allow_hyphen_values = true)]
    pub azimuthal_edges: Option<Edges>,
    /// The bin of a ray lying in an angular boundary: above it (the half-open rule) or
    /// below it (the seed's)
    #[arg(long, value_name = "RULE", default_value = "above",
          value_parser = named::<BoundaryTie, _>(BoundaryTie::ALL.iter().map(|t| t.name())))]
    pub boundary_tie: BoundaryTie,
}

impl GridArgs {
    /// Whether any grid option was given (`convention`: the command's, if given).
    pub fn any(&self, convention: Option<Convention>) -> bool {
        self.center.is_some()
            || self.radial.is_some()
            || self.radial_edges.is_some()
            || self.polar.is_some()
            || self.polar_edges.is_some()
            || self.azimuthal.is_some()
            || self.azimuthal_edges.is_some()
            || convention.is_some()
    }

    /// The grid in `convention`, or why not.
    pub fn build(&self, convention: Convention) -> Result<SphericalGrid, String> {
        let radial = self
            .radial
            .clone()
            .or_else(|| self.radial_edges.clone())
            .ok_or("--radial MIN,MAX,N or --radial-edges E0,...,EN is required")?;
        let mut builder = SphericalGrid::builder(convention)
            .center(self.center.unwrap_or(DVec3::ZERO))
            .radial(radial)
            .boundary_tie(self.boundary_tie);
        if let Some(p) = self.polar.clone().or_else(|| self.polar_edges.clone()) {
            builder = builder.polar(p);
        }
        if let Some(a) = self
            .azimuthal
            .clone()
            .or_else(|| self.azimuthal_edges.clone())
        {
            builder = builder.azimuthal(a);
        }
        builder.build().map_err(|e| format!("bad grid: {e}"))
    }
}

/// `value` as comma-separated numbers, or why not.
pub fn numbers(value: &str) -> Result<Vec<f64>, String> {
    value
        .split(',')
        .map(|s| {
            s.trim()
                .parse::<f64>()
                .map_err(|_| format!("cannot parse '{s}' as a number"))
        })
        .collect()
}

/// `value` as `X,Y,Z`, or why not.
pub fn vector(value: &str) -> Result<DVec3, String> {
    match numbers(value)?[..] {
        [x, y, z] => Ok(DVec3::new(x, y, z)),
        _ => Err("expects X,Y,Z".into()),
    }
}

/// `value` as uniform edges `MIN,MAX,N`, or why not.
fn uniform(value: &str) -> Result<Edges, String> {
    let parts: Vec<&str> = value.split(',').collect();
    let [lo, hi, n] = parts[..] else {
        return Err("expects MIN,MAX,N".into());
    };
    let lo = numbers(lo)?[0];
    let hi = numbers(hi)?[0];
    let n = n
        .trim()
        .parse::<usize>()
        .map_err(|_| format!("N must be a non-negative integer, got '{n}'"))?;
    Ok(Edges::uniform(lo, hi, n))
}

/// `value` as explicit edges `E0,...,EN`, or why not.
fn explicit(value: &str) -> Result<Edges, String> {
    numbers(value).map(Edges::explicit)
}

/// A parser of the names in `names` (plain, or clap `PossibleValue`s with a help line) into
/// `T` by its `FromStr`: `--help` lists the names and clap rejects any other (the names come
/// from the library's tables, so `T` parses each of them).
pub fn named<T, N>(names: impl IntoIterator<Item = N>) -> impl TypedValueParser<Value = T>
where
    T: FromStr + Clone + Send + Sync + 'static,
    T::Err: std::error::Error + Send + Sync + 'static,
    N: Into<clap::builder::PossibleValue>,
{
    PossibleValuesParser::new(names).try_map(|name| name.parse::<T>())
}

/// A parser of the names in `table` into their values: `--help` lists the names and clap
/// rejects any other.
pub fn choice<T>(table: &'static [(&'static str, T)]) -> impl TypedValueParser<Value = T>
where
    T: Clone + Send + Sync + 'static,
{
    PossibleValuesParser::new(table.iter().map(|(name, _)| *name)).try_map(move |name| {
        table
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, value)| value.clone())
            .ok_or_else(|| format!("unknown name '{name}'"))
    })
}

/// The conventions by name.
pub const CONVENTIONS: &[(&str, Convention)] =
    &[("seed", Convention::Seed), ("physics", Convention::Physics)];
