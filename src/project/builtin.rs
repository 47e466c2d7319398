//! The built-in integrators chosen at run time, by name: one integrator type for all of
//! them, so a program that offers every built-in (the command line, the Python binding)
//! compiles the walkers' loops once, not once per integrator and field precision.
//!
//! Its arithmetic is the typed integrators' (`integrate.rs`), called through the same
//! functions, so its pixels are theirs bit for bit.

use super::ProjectError;
use super::integrate::{
    Integrator, Segment, Step, Value, absorb, absorb_step, check_field, column, extreme_of, full,
    larger, mean, mean_of, one_by_one, smaller, update, values,
};
use crate::grid::SphericalGrid;
use crate::simd::MAX_LANES;
use std::fmt;
use std::str::FromStr;

/// A built-in integrator, by its name on the command line and in Python (SPEC section 6).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Builtin {
    /// `sum f dl`, the column ([`Sum`](crate::Sum)).
    Sum,
    /// `sum f dl / sum dl` ([`Mean`](crate::Mean)).
    Mean,
    /// The largest value visited ([`Max`](crate::Max)).
    Max,
    /// The smallest value visited ([`Min`](crate::Min)).
    Min,
    /// `sum f`, each visit's value once, without its length (yt's `method="sum"`). With the
    /// `f32` kernels a voxel's stay may count twice (it can reach an integrator as two
    /// touching visits): use the `f64` kernels.
    VoxelSum,
    /// Emission and absorption ([`EmissionAbsorption`](crate::EmissionAbsorption)): the
    /// field is the emission, and an absorption field is needed.
    EmissionAbsorption,
}

impl Builtin {
    /// Every built-in integrator, in the order the documentation lists them.
    pub const ALL: &'static [Builtin] = &[
        Builtin::Sum,
        Builtin::Mean,
        Builtin::Max,
        Builtin::Min,
        Builtin::VoxelSum,
        Builtin::EmissionAbsorption,
    ];

    /// The integrator's name on the command line and in Python.
    pub fn name(self) -> &'static str {
        match self {
            Builtin::Sum => "sum",
            Builtin::Mean => "mean",
            Builtin::Max => "max",
            Builtin::Min => "min",
            Builtin::VoxelSum => "voxel-sum",
            Builtin::EmissionAbsorption => "emission-absorption",
        }
    }

    /// This integrator over `field` (for emission-absorption, the emission; give the
    /// absorption with [`BuiltinIntegrator::absorption`]).
    pub fn over<'a>(self, field: impl Into<Field<'a>>) -> BuiltinIntegrator<'a> {
        BuiltinIntegrator {
            builtin: self,
            field: field.into(),
            absorption: None,
            stop_below: 0.0,
        }
    }
}

impl fmt::Display for Builtin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that no built-in integrator has ([`Builtin`]'s `FromStr`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownIntegrator(pub String);

impl fmt::Display for UnknownIntegrator {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names: Vec<&str> = Builtin::ALL.iter().map(|b| b.name()).collect();
        write!(
            f,
            "unknown integrator '{}' (expected one of: {})",
            self.0,
            names.join(", ")
        )
    }
}

impl std::error::Error for UnknownIntegrator {}

impl FromStr for Builtin {
    type Err = UnknownIntegrator;

    /// The built-in integrator called `name` ([`Builtin::name`]).
    fn from_str(name: &str) -> Result<Self, UnknownIntegrator> {
        Builtin::ALL
            .iter()
            .copied()
            .find(|b| b.name() == name)
            .ok_or_else(|| UnknownIntegrator(name.to_string()))
    }
}

/// A field of either precision, one value per voxel in native order, C order
/// ([`Segment::offset`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Field<'a> {
    /// Single precision.
    F32(&'a [f32]),
    /// Double precision.
    F64(&'a [f64]),
}

impl<'a> From<&'a [f32]> for Field<'a> {
    fn from(values: &'a [f32]) -> Self {
        Field::F32(values)
    }
}

impl<'a> From<&'a [f64]> for Field<'a> {
    fn from(values: &'a [f64]) -> Self {
        Field::F64(values)
    }
}

impl Field<'_> {
    /// The value at `offset`.
    #[inline(always)]
    fn at(self, offset: usize) -> f64 {
        match self {
            Field::F32(v) => v[offset].into(),
            Field::F64(v) => v[offset],
        }
    }

    /// The values at a packet step's offsets.
    #[inline(always)]
    fn step_values(self, offsets: &[usize; MAX_LANES], width: usize) -> [f64; MAX_LANES] {
        match self {
            Field::F32(v) => values(v, offsets, width),
            Field::F64(v) => values(v, offsets, width),
        }
    }

    /// `check_field` for either precision.
    fn check(
        self,
        grid: &SphericalGrid,
        name: &'static str,
        non_negative: bool,
    ) -> Result<(), ProjectError> {
        fn checked<V: Value>(
            grid: &SphericalGrid,
            name: &'static str,
            values: &[V],
            non_negative: bool,
        ) -> Result<(), ProjectError> {
            check_field(grid, name, values, non_negative)
        }
        match self {
            Field::F32(v) => checked(grid, name, v, non_negative),
            Field::F64(v) => checked(grid, name, v, non_negative),
        }
    }
}

/// A built-in integrator over its fields, chosen at run time ([`Builtin::over`]): the same
/// pixels as the typed integrator ([`Sum`](crate::Sum), ...) bit for bit, through one
/// compiled walk for every built-in and precision (at the cost of a predictable branch per
/// visit).
///
/// ```
/// use spherical_traversal::{Builtin, Camera, Convention, Edges, SphericalGrid};
/// use glam::DVec3;
///
/// let grid = SphericalGrid::builder(Convention::Physics)
///     .radial(Edges::uniform(0.0, 1.0, 4))
///     .build()?;
/// let field = [1.0f32; 4];
/// let integrator: Builtin = "max".parse()?;
/// let image = grid
///     .projection(Camera::orthographic(DVec3::Z).size(8, 8))
///     .render(&integrator.over(&field[..]))?;
/// assert_eq!(image.get(4, 4), 1.0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BuiltinIntegrator<'a> {
    builtin: Builtin,
    field: Field<'a>,
    absorption: Option<Field<'a>>,
    stop_below: f64,
}

impl<'a> BuiltinIntegrator<'a> {
    /// The same with an absorption field (emission-absorption's `k`; an error, when the
    /// projection starts, for any other integrator).
    pub fn absorption(self, absorption: impl Into<Field<'a>>) -> Self {
        BuiltinIntegrator {
            absorption: Some(absorption.into()),
            ..self
        }
    }

    /// The same with a transmittance cutoff (emission-absorption's
    /// [`stop_below`](crate::EmissionAbsorption::stop_below); anything but 0 is an error,
    /// when the projection starts, for any other integrator).
    pub fn stop_below(self, t: f64) -> Self {
        BuiltinIntegrator {
            stop_below: t,
            ..self
        }
    }

    /// Which built-in this is.
    pub fn builtin(&self) -> Builtin {
        self.builtin
    }

    /// The absorption field, known to be there for emission-absorption once
    /// [`Integrator::check`] passed.
    #[inline(always)]
    fn absorption_field(&self) -> Field<'a> {
        self.absorption.unwrap_or(self.field)
    }
}

impl Integrator for BuiltinIntegrator<'_> {
    /// The typed integrator's state in the first place (and a mean's length or
    /// emission-absorption's transmittance in the second).
    type State = (f64, f64);

    fn start(&self) -> (f64, f64) {
        match self.builtin {
            Builtin::Sum | Builtin::Mean | Builtin::VoxelSum => (0.0, 0.0),
            Builtin::Max => (f64::NEG_INFINITY, 0.0),
            Builtin::Min => (f64::INFINITY, 0.0),
            Builtin::EmissionAbsorption => (0.0, 1.0),
        }
    }

    #[inline(always)]
    fn visit(&self, state: &mut (f64, f64), s: &Segment) {
        let f = self.field.at(s.offset);
        *state = match self.builtin {
            Builtin::Sum => (column(state.0, f, s.length()), state.1),
            Builtin::Mean => mean(*state, f, s.length()),
            Builtin::Max => (larger(state.0, f), state.1),
            Builtin::Min => (smaller(state.0, f), state.1),
            Builtin::VoxelSum => (state.0 + f, state.1),
            Builtin::EmissionAbsorption => {
                let k = self.absorption_field().at(s.offset);
                absorb(state.0, state.1, f, k, s.length())
            }
        };
    }

    fn finish(&self, state: &(f64, f64)) -> f64 {
        match self.builtin {
            Builtin::Mean => mean_of(state),
            Builtin::Max => extreme_of(state.0, f64::NEG_INFINITY),
            Builtin::Min => extreme_of(state.0, f64::INFINITY),
            Builtin::Sum | Builtin::VoxelSum | Builtin::EmissionAbsorption => state.0,
        }
    }

    fn check(&self, grid: &SphericalGrid) -> Result<(), ProjectError> {
        let ea = self.builtin == Builtin::EmissionAbsorption;
        if ea && self.absorption.is_none() {
            return Err(ProjectError::MissingAbsorption);
        }
        if !ea && self.absorption.is_some() {
            return Err(ProjectError::NotFor {
                option: "absorption",
                integrator: self.builtin.name(),
            });
        }
        if !ea && self.stop_below != 0.0 {
            return Err(ProjectError::NotFor {
                option: "stop_below",
                integrator: self.builtin.name(),
            });
        }
        if !(0.0..=1.0).contains(&self.stop_below) {
            return Err(ProjectError::StopBelow(self.stop_below));
        }
        let name = if ea { "emission" } else { "field" };
        self.field.check(grid, name, false)?;
        match self.absorption {
            Some(k) => k.check(grid, "absorption", true),
            None => Ok(()),
        }
    }

    #[inline(always)]
    fn done(&self, state: &(f64, f64)) -> bool {
        state.1 < self.stop_below
    }

    fn stops(&self) -> bool {
        self.builtin == Builtin::EmissionAbsorption && self.stop_below > 0.0
    }

    #[inline(always)]
    fn visit_step(&self, states: &mut [(f64, f64)], step: &Step<'_>) {
        let Some(states) = full(states) else {
            return one_by_one(self, states, step);
        };
        let offsets = step.offsets();
        let (f, dl) = (self.field.step_values(&offsets, step.width), step.lengths());
        match self.builtin {
            Builtin::Sum => update(states, step, |(acc, b), i| (column(acc, f[i], dl[i]), b)),
            Builtin::Mean => update(states, step, |state, i| mean(state, f[i], dl[i])),
            Builtin::Max => update(states, step, |(best, b), i| (larger(best, f[i]), b)),
            Builtin::Min => update(states, step, |(best, b), i| (smaller(best, f[i]), b)),
            Builtin::VoxelSum => update(states, step, |(acc, b), i| (acc + f[i], b)),
            Builtin::EmissionAbsorption => {
                let k = self.absorption_field().step_values(&offsets, step.width);
                absorb_step(states, step, &f, &k);
            }
        }
    }
}
