//! The built-in integrators chosen at run time, by name, rendered here: a program that
//! offers every built-in (the command line, the Python binding) links walkers' loops
//! compiled once, in this crate, instead of compiling them once per integrator and field
//! precision itself.
//!
//! The built-ins fall into four shapes, each one integrator type with the choices within
//! it made without a branch per visit (a weight, a comparison) and the field's precision
//! a predictable branch: `Column` (sum, voxel-sum), `MeanOf`, `Extreme` (max, min) and
//! `Absorbing` (emission-absorption). Their arithmetic is the typed integrators'
//! (`integrate.rs`), called through the same functions, so their pixels are those of
//! [`Sum`](crate::Sum), [`Mean`](crate::Mean), ... bit for bit.

use super::integrate::{
    Field, Integrator, LaneIntegrator, LaneSum, Segment, Shape, Step, absorb, absorb_step, column,
    extreme_of, full, larger, mean, mean_of, one_by_one, smaller, update,
};
use super::{Image, ProjectError, Projection};
use crate::grid::SphericalGrid;
use crate::simd::Lanes;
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

    /// What the integrator computes, in one line (`f` the field, `dl` a visit's length),
    /// for help texts.
    pub fn summary(self) -> &'static str {
        match self {
            Builtin::Sum => "sum f dl, the column (0 off the grid)",
            Builtin::Mean => "sum f dl / sum dl (NaN off the grid)",
            Builtin::Max => "the largest value visited (NaN off the grid)",
            Builtin::Min => "the smallest value visited (NaN off the grid)",
            Builtin::VoxelSum => "sum f, each visit's value once, without its length",
            Builtin::EmissionAbsorption => {
                "emission f and an absorption field k, front to back (0 off the grid)"
            }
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

/// A built-in integrator over its fields, chosen at run time ([`Builtin::over`]), rendered
/// with [`Projection::render_builtin`]: the same pixels as the typed integrator
/// ([`Sum`](crate::Sum), ...) bit for bit, with the walkers' loops compiled in this crate.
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
///     .render_builtin(&integrator.over(&field[..]))?;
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

    /// Renders through `projection` with the integrator of this built-in's shape, after
    /// checking that its options fit it (the fields are checked by that integrator).
    pub(super) fn render_in(
        &self,
        projection: &Projection<'_>,
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<Image, ProjectError> {
        let ea = self.builtin == Builtin::EmissionAbsorption;
        let not_for = |option| ProjectError::NotFor {
            option,
            integrator: self.builtin.name(),
        };
        if !ea && self.absorption.is_some() {
            return Err(not_for("absorption"));
        }
        if !ea && self.stop_below != 0.0 {
            return Err(not_for("stop_below"));
        }
        let field = self.field;
        match self.builtin {
            Builtin::Sum | Builtin::VoxelSum => {
                let by_length = self.builtin == Builtin::Sum;
                projection.render_with_progress(&Column { field, by_length }, progress)
            }
            Builtin::Mean => projection.render_with_progress(&MeanOf { field }, progress),
            Builtin::Max | Builtin::Min => {
                let max = self.builtin == Builtin::Max;
                projection.render_with_progress(&Extreme { field, max }, progress)
            }
            Builtin::EmissionAbsorption => {
                let absorbing = Absorbing {
                    emission: field,
                    absorption: self.absorption.ok_or(ProjectError::MissingAbsorption)?,
                    stop_below: self.stop_below,
                };
                projection.render_with_progress(&absorbing, progress)
            }
        }
    }
}

/// Sum (`sum f dl`) and voxel-sum (`sum f`, a weight of 1: `f * 1` is `f` exactly): the
/// column `sum f w` with the visit's weight `w`.
struct Column<'a> {
    field: Field<'a>,
    /// Whether a visit's weight is its length (sum) or 1 (voxel-sum).
    by_length: bool,
}

impl Column<'_> {
    /// A visit's weight.
    #[inline(always)]
    fn weight(&self, dl: f64) -> f64 {
        if self.by_length { dl } else { 1.0 }
    }
}

impl Integrator for Column<'_> {
    type State = f64;
    fn start(&self) -> f64 {
        0.0
    }
    #[inline(always)]
    fn visit(&self, acc: &mut f64, s: &Segment) {
        *acc = column(*acc, self.field.at(s.offset), self.weight(s.length()));
    }
    fn finish(&self, acc: &f64) -> f64 {
        *acc
    }
    fn check(&self, grid: &SphericalGrid) -> Result<(), ProjectError> {
        self.field.check(grid, "field", false)
    }
    #[inline(always)]
    fn visit_step(&self, acc: &mut [f64], step: &Step<'_>) {
        let Some(acc) = full(acc) else {
            return one_by_one(self, acc, step);
        };
        let (f, dl) = (
            self.field.step_values(&step.offsets(), step.lanes.width),
            step.lengths(),
        );
        update(acc, step, |acc, i| column(acc, f[i], self.weight(dl[i])));
    }
    fn shape(&self) -> Option<Shape<'_>> {
        Some(Shape::Column {
            field: self.field,
            by_length: self.by_length,
        })
    }
}

impl LaneIntegrator for Column<'_> {
    type Lanes<L: Lanes> = LaneSum<L>;
    fn lanes_start<L: Lanes>(&self) -> LaneSum<L> {
        LaneSum::zero()
    }
    #[inline(always)]
    fn lanes_visit<L: Lanes>(&self, acc: &mut LaneSum<L>, offset: L, dl: L, keep: L) {
        let w = if self.by_length { dl } else { L::splat(1.0) };
        acc.add(self.field.gather(offset) * w, keep);
    }
    fn lane_state<L: Lanes>(&self, acc: &LaneSum<L>, lane: usize) -> f64 {
        acc.lane(lane)
    }
}

/// The length-weighted mean, `sum f dl / sum dl`.
struct MeanOf<'a> {
    field: Field<'a>,
}

impl Integrator for MeanOf<'_> {
    /// `(sum f dl, sum dl)`.
    type State = (f64, f64);
    fn start(&self) -> (f64, f64) {
        (0.0, 0.0)
    }
    #[inline(always)]
    fn visit(&self, state: &mut (f64, f64), s: &Segment) {
        *state = mean(*state, self.field.at(s.offset), s.length());
    }
    fn finish(&self, state: &(f64, f64)) -> f64 {
        mean_of(state)
    }
    fn check(&self, grid: &SphericalGrid) -> Result<(), ProjectError> {
        self.field.check(grid, "field", false)
    }
    #[inline(always)]
    fn visit_step(&self, states: &mut [(f64, f64)], step: &Step<'_>) {
        let Some(states) = full(states) else {
            return one_by_one(self, states, step);
        };
        let (f, dl) = (
            self.field.step_values(&step.offsets(), step.lanes.width),
            step.lengths(),
        );
        update(states, step, |state, i| mean(state, f[i], dl[i]));
    }
    fn shape(&self) -> Option<Shape<'_>> {
        Some(Shape::Mean { field: self.field })
    }
}

impl LaneIntegrator for MeanOf<'_> {
    /// `(sum f dl, sum dl)`.
    type Lanes<L: Lanes> = (LaneSum<L>, LaneSum<L>);
    fn lanes_start<L: Lanes>(&self) -> (LaneSum<L>, LaneSum<L>) {
        (LaneSum::zero(), LaneSum::zero())
    }
    #[inline(always)]
    fn lanes_visit<L: Lanes>(
        &self,
        (acc, len): &mut (LaneSum<L>, LaneSum<L>),
        offset: L,
        dl: L,
        keep: L,
    ) {
        acc.add(self.field.gather(offset) * dl, keep);
        len.add(dl, keep);
    }
    fn lane_state<L: Lanes>(
        &self,
        (acc, len): &(LaneSum<L>, LaneSum<L>),
        lane: usize,
    ) -> (f64, f64) {
        (acc.lane(lane), len.lane(lane))
    }
}

/// Max and min: the running extreme.
struct Extreme<'a> {
    field: Field<'a>,
    /// Whether it is the maximum.
    max: bool,
}

impl Extreme<'_> {
    /// The extreme after a visit of value `f`.
    #[inline(always)]
    fn next(&self, best: f64, f: f64) -> f64 {
        let (hi, lo) = (larger(best, f), smaller(best, f));
        if self.max { hi } else { lo }
    }
}

impl Integrator for Extreme<'_> {
    type State = f64;
    /// An infinity no finite value reaches.
    fn start(&self) -> f64 {
        if self.max {
            f64::NEG_INFINITY
        } else {
            f64::INFINITY
        }
    }
    #[inline(always)]
    fn visit(&self, best: &mut f64, s: &Segment) {
        *best = self.next(*best, self.field.at(s.offset));
    }
    fn finish(&self, best: &f64) -> f64 {
        extreme_of(*best, self.start())
    }
    fn check(&self, grid: &SphericalGrid) -> Result<(), ProjectError> {
        self.field.check(grid, "field", false)
    }
    #[inline(always)]
    fn visit_step(&self, best: &mut [f64], step: &Step<'_>) {
        let Some(best) = full(best) else {
            return one_by_one(self, best, step);
        };
        let f = self.field.step_values(&step.offsets(), step.lanes.width);
        update(best, step, |best, i| self.next(best, f[i]));
    }
    fn shape(&self) -> Option<Shape<'_>> {
        Some(Shape::Extreme {
            field: self.field,
            max: self.max,
        })
    }
}

impl LaneIntegrator for Extreme<'_> {
    type Lanes<L: Lanes> = L;
    fn lanes_start<L: Lanes>(&self) -> L {
        L::splat(self.start())
    }
    #[inline(always)]
    fn lanes_visit<L: Lanes>(&self, best: &mut L, offset: L, _dl: L, keep: L) {
        let f = self.field.gather(offset);
        let beats = if self.max { best.lt(f) } else { f.lt(*best) };
        *best = L::select(keep & beats, f, *best);
    }
    fn lane_state<L: Lanes>(&self, best: &L, lane: usize) -> f64 {
        best.lane(lane)
    }
}

/// Emission-absorption over fields of either precision.
struct Absorbing<'a> {
    emission: Field<'a>,
    absorption: Field<'a>,
    stop_below: f64,
}

impl Integrator for Absorbing<'_> {
    /// `(I, T)`, as [`EmissionAbsorption`](crate::EmissionAbsorption)'s.
    type State = (f64, f64);
    fn start(&self) -> (f64, f64) {
        (0.0, 1.0)
    }
    #[inline(always)]
    fn visit(&self, state: &mut (f64, f64), s: &Segment) {
        let (j, k) = (self.emission.at(s.offset), self.absorption.at(s.offset));
        *state = absorb(state.0, state.1, j, k, s.length());
    }
    fn finish(&self, state: &(f64, f64)) -> f64 {
        state.0
    }
    fn check(&self, grid: &SphericalGrid) -> Result<(), ProjectError> {
        if !(0.0..=1.0).contains(&self.stop_below) {
            return Err(ProjectError::StopBelow(self.stop_below));
        }
        self.emission.check(grid, "emission", false)?;
        self.absorption.check(grid, "absorption", true)
    }
    #[inline(always)]
    fn done(&self, state: &(f64, f64)) -> bool {
        state.1 < self.stop_below
    }
    fn stops(&self) -> bool {
        self.stop_below > 0.0
    }
    #[inline(always)]
    fn visit_step(&self, states: &mut [(f64, f64)], step: &Step<'_>) {
        let Some(states) = full(states) else {
            return one_by_one(self, states, step);
        };
        let offsets = step.offsets();
        let j = self.emission.step_values(&offsets, step.lanes.width);
        let k = self.absorption.step_values(&offsets, step.lanes.width);
        absorb_step(states, step, &j, &k);
    }
    fn shape(&self) -> Option<Shape<'_>> {
        Some(Shape::Absorbing {
            emission: self.emission,
            absorption: self.absorption,
            stop_below: self.stop_below,
        })
    }
}

impl LaneIntegrator for Absorbing<'_> {
    /// `(I, T)`.
    type Lanes<L: Lanes> = (LaneSum<L>, L);
    fn lanes_start<L: Lanes>(&self) -> (LaneSum<L>, L) {
        (LaneSum::zero(), L::splat(1.0))
    }
    #[inline(always)]
    fn lanes_visit<L: Lanes>(&self, (i, t): &mut (LaneSum<L>, L), offset: L, dl: L, keep: L) {
        let (j, k) = (self.emission.gather(offset), self.absorption.gather(offset));
        let (seen, t2) = absorb(L::splat(0.0), *t, j, k, dl);
        i.add(seen, keep);
        *t = L::select(keep, t2, *t);
    }
    /// Back to front: the light behind is seen through the visit, `I = e + T_v I`, from
    /// `I = 0` (the same pixel as front to back, `I += T e`, `T *= T_v`).
    #[inline(always)]
    fn lanes_visit_back<L: Lanes>(&self, (i, _): &mut (LaneSum<L>, L), offset: L, dl: L, keep: L) {
        let (j, k) = (self.emission.gather(offset), self.absorption.gather(offset));
        let (emitted, through) = absorb(L::splat(0.0), L::splat(1.0), j, k, dl);
        // The light so far is seen through this visit: I = e + T_v I.
        let behind = i.lane_sum();
        i.set(L::select(keep, through.mul_add(behind, emitted), behind));
    }
    #[inline(always)]
    fn lanes_done<L: Lanes>(&self, (_, t): &(LaneSum<L>, L)) -> L {
        t.lt(L::splat(self.stop_below))
    }
    fn lane_state<L: Lanes>(&self, (i, t): &(LaneSum<L>, L), lane: usize) -> (f64, f64) {
        (i.lane(lane), t.lane(lane))
    }
}

/// What is done with a built-in shape's integrator ([`Shape::dispatch`]).
pub(crate) trait ForShape {
    /// What it returns.
    type Output;
    /// With the integrator of the shape.
    fn run<S: LaneIntegrator>(self, integrator: &S) -> Self::Output;
}

impl Shape<'_> {
    /// Runs `f` with this shape's integrator.
    pub(crate) fn dispatch<F: ForShape>(self, f: F) -> F::Output {
        match self {
            Shape::Column { field, by_length } => f.run(&Column { field, by_length }),
            Shape::Mean { field } => f.run(&MeanOf { field }),
            Shape::Extreme { field, max } => f.run(&Extreme { field, max }),
            Shape::Absorbing {
                emission,
                absorption,
                stop_below,
            } => f.run(&Absorbing {
                emission,
                absorption,
                stop_below,
            }),
        }
    }
}
