//! Integrators: what a projection computes along each pixel's line, one visit at a time
//! (SPEC section 6), and the built-in ones.
//!
//! Every built-in integrator's per-visit arithmetic is written once and run the same way
//! for one ray and for a packet's lanes (lane by lane, branch-free), so the `f64` packet
//! kernels give the scalar walker's pixels bit for bit.

use super::ProjectError;
use crate::grid::SphericalGrid;
use crate::packet::PacketStep;
use crate::simd::{Lanes, MAX_LANES, Real, exp_m1_nonpositive};
use crate::voxel::{Visit, VoxelIndex};
use wide::f64x8;

/// One visit as an integrator sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// The voxel.
    pub index: VoxelIndex,
    /// The voxel's position in a field array of the grid's shape in native order, C order:
    /// `(radial * n_polar + polar) * n_azimuthal + azimuthal`.
    pub offset: usize,
    /// Where the line enters the voxel, in world units along it.
    pub t_enter: f64,
    /// Where it leaves; `t_exit - t_enter` is the world length of the visit.
    pub t_exit: f64,
}

impl Segment {
    /// The world length of the visit, `t_exit - t_enter`.
    #[inline(always)]
    pub fn length(&self) -> f64 {
        self.t_exit - self.t_enter
    }
}

/// The field offsets' strides: `(n_polar * n_azimuthal, n_azimuthal)`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Strides(pub usize, pub usize);

impl Strides {
    /// The strides of `grid`'s field arrays.
    pub fn of(grid: &SphericalGrid) -> Self {
        let [_, np, na] = grid.shape();
        Strides(np * na, na)
    }

    /// The offset of voxel `(r, p, a)`.
    #[inline(always)]
    fn offset(self, r: u32, p: u32, a: u32) -> usize {
        r as usize * self.0 + p as usize * self.1 + a as usize
    }

    /// `visit` as a segment.
    #[inline(always)]
    pub fn segment(self, visit: &Visit) -> Segment {
        let [r, p, a] = visit.index.to_array();
        Segment {
            index: visit.index,
            offset: self.offset(r, p, a),
            t_enter: visit.t_enter,
            t_exit: visit.t_exit,
        }
    }
}

/// One step of a packet of rays: every lane whose bit is set in the step's mask has
/// finished a visit. An integrator that handles lanes together overrides
/// [`Integrator::visit_step`]; the default takes the step's segments one by one.
#[derive(Clone, Copy, Debug)]
pub struct Step<'a> {
    pub(crate) lanes: PacketStep<'a>,
    pub(crate) strides: Strides,
}

impl Step<'_> {
    /// The packet's width: lanes `0..width` may have visits in this step.
    pub fn width(&self) -> usize {
        self.lanes.width
    }

    /// The lanes that finished a visit in this step, in increasing order.
    pub fn lanes(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.lanes.width).filter(|&i| self.keeps(i))
    }

    /// Whether lane `lane` finished a visit in this step.
    #[inline(always)]
    pub fn keeps(&self, lane: usize) -> bool {
        (self.lanes.keep >> lane) & 1 != 0
    }

    /// Lane `lane`'s visit of this step (meaningful only where [`Step::keeps`]).
    #[inline(always)]
    pub fn segment(&self, lane: usize) -> Segment {
        let b = self.lanes.bins;
        let (r, p, a) = (b[0][lane] as u32, b[1][lane] as u32, b[2][lane] as u32);
        Segment {
            index: VoxelIndex::new(r, p, a),
            offset: self.strides.offset(r, p, a),
            t_enter: self.lanes.t_enter[lane],
            t_exit: self.lanes.t_exit[lane],
        }
    }

    /// The lanes' lengths `t_exit - t_enter`, 0 for lanes without a visit in this step.
    #[inline(always)]
    pub(super) fn lengths(&self) -> [f64; MAX_LANES] {
        let mut out = [0.0; MAX_LANES];
        for (i, dl) in out.iter_mut().enumerate().take(self.lanes.width) {
            let length = self.lanes.t_exit[i] - self.lanes.t_enter[i];
            *dl = if self.keeps(i) { length } else { 0.0 };
        }
        out
    }

    /// The lanes' voxels' offsets into a field ([`Segment::offset`]), 0 for lanes without
    /// a visit in this step.
    #[inline(always)]
    pub(super) fn offsets(&self) -> [usize; MAX_LANES] {
        let mut out = [0; MAX_LANES];
        for (i, o) in out.iter_mut().enumerate().take(self.lanes.width) {
            let [r, p, a] = [0, 1, 2].map(|k| self.lanes.bins[k][i] as u32);
            let offset = self.strides.offset(r, p, a);
            *o = if self.keeps(i) { offset } else { 0 };
        }
        out
    }
}

/// `field` at each lane's offset (lanes `0..width`; a field's last value for an offset
/// past its end, which the walkers never pass).
#[inline(always)]
pub(super) fn values<V: Value>(
    field: &[V],
    offsets: &[usize; MAX_LANES],
    width: usize,
) -> [f64; MAX_LANES] {
    let last = field.len().saturating_sub(1);
    let mut out = [0.0; MAX_LANES];
    for (v, &o) in out.iter_mut().zip(offsets).take(width) {
        *v = field[o.min(last)].into();
    }
    out
}

/// `states` as an array of a packet's full width, which the walkers always pass; `None`
/// for a shorter slice (the built-ins then take the step's segments one by one).
#[inline(always)]
pub(super) fn full<S>(states: &mut [S]) -> Option<&mut [S; MAX_LANES]> {
    states.try_into().ok()
}

/// Replaces the state of every lane that finished a visit in `step` with `next(state,
/// lane)`; the other lanes keep theirs (branch-free).
#[inline(always)]
pub(super) fn update<S: Copy>(
    states: &mut [S; MAX_LANES],
    step: &Step<'_>,
    next: impl Fn(S, usize) -> S,
) {
    for (i, state) in states.iter_mut().enumerate().take(step.lanes.width) {
        let after = next(*state, i);
        *state = if step.keeps(i) { after } else { *state };
    }
}

/// The default [`Integrator::visit_step`]: the step's segments one by one.
#[inline(always)]
pub(super) fn one_by_one<I: Integrator + ?Sized>(
    integrator: &I,
    states: &mut [I::State],
    step: &Step<'_>,
) {
    for lane in step.lanes() {
        integrator.visit(&mut states[lane], &step.segment(lane));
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
    pub(super) fn at(self, offset: usize) -> f64 {
        match self {
            Field::F32(v) => v[offset].into(),
            Field::F64(v) => v[offset],
        }
    }

    /// The values at a packet step's offsets.
    #[inline(always)]
    pub(super) fn step_values(
        self,
        offsets: &[usize; MAX_LANES],
        width: usize,
    ) -> [f64; MAX_LANES] {
        match self {
            Field::F32(v) => values(v, offsets, width),
            Field::F64(v) => values(v, offsets, width),
        }
    }

    /// The values at offsets `idx` (whole numbers in lanes), for every lane.
    #[inline(always)]
    pub(crate) fn gather<L: Lanes>(self, idx: L) -> L {
        match self {
            Field::F32(v) => L::gather_f32(v, idx),
            Field::F64(v) => L::gather_f64(v, idx),
        }
    }

    /// `check_field` for either precision.
    pub(super) fn check(
        self,
        grid: &SphericalGrid,
        name: &'static str,
        non_negative: bool,
    ) -> Result<(), ProjectError> {
        match self {
            Field::F32(v) => check_field(grid, name, v, non_negative),
            Field::F64(v) => check_field(grid, name, v, non_negative),
        }
    }
}

/// What a built-in integrator computes, for the kernels that integrate in lanes (the
/// runs kernels, [`Integrator::shape`]): every built-in is one of these four shapes.
#[doc(hidden)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape<'a> {
    /// `sum f w`, the weight `w` the visit's length (sum) or 1 (voxel-sum).
    Column {
        /// The field.
        field: Field<'a>,
        /// Whether the weight is the length.
        by_length: bool,
    },
    /// `sum f dl / sum dl`.
    Mean {
        /// The field.
        field: Field<'a>,
    },
    /// The largest (or smallest) value visited.
    Extreme {
        /// The field.
        field: Field<'a>,
        /// Whether it is the largest.
        max: bool,
    },
    /// Emission and absorption.
    Absorbing {
        /// The emission coefficient.
        emission: Field<'a>,
        /// The absorption coefficient.
        absorption: Field<'a>,
        /// The transmittance cutoff.
        stop_below: f64,
    },
}

/// An integrator whose state runs in lanes: the built-in shapes.
pub(crate) trait LaneIntegrator: Integrator {
    /// The state of a packet's lines, one per lane.
    type Lanes<L: Lanes>: Copy;
    /// Every lane's state before its first visit.
    fn lanes_start<L: Lanes>(&self) -> Self::Lanes<L>;
    /// Takes in, in every lane set in `keep`, a visit of length `dl` through the voxel at
    /// field offset `offset` (whole numbers in the lanes).
    fn lanes_visit<L: Lanes>(&self, state: &mut Self::Lanes<L>, offset: L, dl: L, keep: L);
    /// As [`LaneIntegrator::lanes_visit`], for a line taken back to front (its visits in
    /// reverse order); the default, for integrators whose value does not depend on the
    /// order of the visits, is `lanes_visit`. Only asked of integrators that never stop.
    #[inline(always)]
    fn lanes_visit_back<L: Lanes>(&self, state: &mut Self::Lanes<L>, offset: L, dl: L, keep: L) {
        self.lanes_visit(state, offset, dl, keep);
    }
    /// The lanes whose state is final ([`Integrator::done`]), asked only where
    /// [`Integrator::stops`].
    fn lanes_done<L: Lanes>(&self, state: &Self::Lanes<L>) -> L {
        let _ = state;
        L::mask(0)
    }
    /// Lane `lane`'s state as the scalar integrator's.
    fn lane_state<L: Lanes>(&self, state: &Self::Lanes<L>, lane: usize) -> Self::State;
}

/// A running sum in lanes: plain in `f64` lanes, compensated in `f32` lanes (Neumaier's
/// summation: each addition's rounding error is carried, so that a line's hundreds of
/// visits sum to about `f32` precision instead of its hundreds of roundings).
#[derive(Clone, Copy, Debug)]
pub(crate) struct LaneSum<L> {
    sum: L,
    carry: L,
}

impl<L: Lanes> LaneSum<L> {
    /// Zero in every lane.
    #[inline(always)]
    pub fn zero() -> Self {
        LaneSum {
            sum: L::splat(0.0),
            carry: L::splat(0.0),
        }
    }

    /// Adds `x` in the lanes set in `keep`.
    #[inline(always)]
    pub fn add(&mut self, x: L, keep: L) {
        let x = L::select(keep, x, L::splat(0.0));
        let t = self.sum + x;
        if !L::DOUBLE {
            let lost = L::select(
                x.abs().le(self.sum.abs()),
                (self.sum - t) + x,
                (x - t) + self.sum,
            );
            self.carry = self.carry + lost;
        }
        self.sum = t;
    }

    /// Lane `lane`'s sum.
    #[inline(always)]
    pub fn lane(&self, lane: usize) -> f64 {
        self.sum.lane(lane) + self.carry.lane(lane)
    }

    /// The sums, their carries folded in.
    #[inline(always)]
    pub fn lane_sum(&self) -> L {
        self.sum + self.carry
    }

    /// Replaces the sums (no carry).
    #[inline(always)]
    pub fn set(&mut self, sum: L) {
        self.sum = sum;
        self.carry = L::splat(0.0);
    }
}

/// What a projection computes along each pixel's line: a running state per line, taken
/// through the line's visits in order (front to back along the view), then turned into
/// the pixel's value.
///
/// The built-in integrators are [`Sum`], [`Mean`], [`Max`], [`Min`] and
/// [`EmissionAbsorption`]. Any other is a type implementing this trait: it is called
/// from inside the walker's loop (inlined, no call through a pointer), once per visit,
/// from the thread that walks the line.
///
/// ```
/// use spherical_traversal::{Camera, Convention, Edges, Integrator, Segment, SphericalGrid};
/// use glam::DVec3;
///
/// /// The number of voxels each line passes through.
/// struct Count;
/// impl Integrator for Count {
///     type State = u32;
///     fn start(&self) -> u32 { 0 }
///     fn visit(&self, n: &mut u32, _: &Segment) { *n += 1 }
///     fn finish(&self, n: &u32) -> f64 { *n as f64 }
/// }
///
/// let grid = SphericalGrid::builder(Convention::Physics)
///     .radial(Edges::uniform(0.0, 1.0, 4))
///     .build()?;
/// let image = grid.projection(Camera::orthographic(DVec3::Z).size(8, 8)).render(&Count)?;
/// // Near the centre: the innermost ball once, the three shells around it twice.
/// assert_eq!(image.get(4, 4), 7.0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// With the `f32` kernels, a voxel's stay may reach `visit` as two touching segments
/// (the second entering when the first leaves) where a packet hands a lane to the scalar
/// walker; integrators that add up over a segment's length see no difference beyond
/// rounding.
pub trait Integrator: Sync {
    /// The running state of one line.
    type State: Copy + Send;

    /// The state before the first visit.
    fn start(&self) -> Self::State;

    /// Takes in one visit.
    fn visit(&self, state: &mut Self::State, segment: &Segment);

    /// The pixel's value.
    fn finish(&self, state: &Self::State) -> f64;

    /// Checks the integrator's data against the grid (the built-ins: each field's length
    /// and values) before a projection starts.
    fn check(&self, grid: &SphericalGrid) -> Result<(), ProjectError> {
        let _ = grid;
        Ok(())
    }

    /// Whether `state` is final for the pixel (no later visit can change it beyond what the
    /// integrator documents): the walkers then stop the line. Asked after each of a line's
    /// visits, only where [`Integrator::stops`]. The default: never.
    #[inline(always)]
    fn done(&self, state: &Self::State) -> bool {
        let _ = state;
        false
    }

    /// Whether [`Integrator::done`] may ever hold, asked once per projection; `false` (the
    /// default) leaves the question out of the walks.
    fn stops(&self) -> bool {
        false
    }

    /// Takes in one packet step: lane `i`'s state is `states[i]` (the walkers pass one
    /// state per lane of their widest packet, at least [`Step::width`]). The default
    /// visits the step's segments one by one.
    #[inline(always)]
    fn visit_step(&self, states: &mut [Self::State], step: &Step<'_>) {
        one_by_one(self, states, step);
    }

    /// The built-in shape this integrator computes, for the kernels that integrate in
    /// lanes (`f64-runs`, `f32-runs`); `None` (the default) for any other integrator,
    /// which those kernels render with the packet kernel of their precision.
    #[doc(hidden)]
    fn shape(&self) -> Option<Shape<'_>> {
        None
    }
}

/// The number types a field may hold: `f32` or `f64`.
pub trait Value: Copy + Send + Sync + Into<f64> + 'static {
    /// `values` as a [`Field`], for the built-in shapes; `None` for other types.
    #[doc(hidden)]
    fn field(values: &[Self]) -> Option<Field<'_>> {
        let _ = values;
        None
    }
}
impl Value for f32 {
    fn field(values: &[f32]) -> Option<Field<'_>> {
        Some(Field::F32(values))
    }
}
impl Value for f64 {
    fn field(values: &[f64]) -> Option<Field<'_>> {
        Some(Field::F64(values))
    }
}

/// Checks that `field` (called `name`) has one finite value per voxel of `grid`, and,
/// where `non_negative`, none below zero.
pub(super) fn check_field<V: Value>(
    grid: &SphericalGrid,
    name: &'static str,
    field: &[V],
    non_negative: bool,
) -> Result<(), ProjectError> {
    let shape = grid.shape();
    let voxels: usize = shape.iter().product();
    if field.len() != voxels {
        return Err(ProjectError::FieldLength {
            name,
            shape,
            len: field.len(),
        });
    }
    for (offset, &v) in field.iter().enumerate() {
        let v: f64 = v.into();
        if !v.is_finite() {
            return Err(ProjectError::NonFiniteValue { name, offset });
        }
        if non_negative && v < 0.0 {
            return Err(ProjectError::NegativeValue { name, offset });
        }
    }
    Ok(())
}

/// The column: `sum f * dl` over the line's visits; 0 where the line misses the grid.
#[derive(Clone, Copy, Debug)]
pub struct Sum<'a, V>(
    /// The field, one value per voxel in native order, C order ([`Segment::offset`]).
    pub &'a [V],
);

/// The visit's share of a column.
#[inline(always)]
pub(super) fn column(acc: f64, f: f64, dl: f64) -> f64 {
    acc + f * dl
}

/// A visit of length `dl` through a voxel of value `f` added to a mean's `(sum f * dl,
/// sum dl)`.
#[inline(always)]
pub(super) fn mean((acc, len): (f64, f64), f: f64, dl: f64) -> (f64, f64) {
    (column(acc, f, dl), len + dl)
}

/// The mean of a line's `(sum f * dl, sum dl)`; NaN where it has no length.
pub(super) fn mean_of(&(acc, len): &(f64, f64)) -> f64 {
    if len > 0.0 { acc / len } else { f64::NAN }
}

/// The running maximum after a visit of value `f`.
#[inline(always)]
pub(super) fn larger(best: f64, f: f64) -> f64 {
    if f > best { f } else { best }
}

/// The running minimum after a visit of value `f`.
#[inline(always)]
pub(super) fn smaller(best: f64, f: f64) -> f64 {
    if f < best { f } else { best }
}

/// A running extreme's pixel: NaN while it is still its start (no visit).
pub(super) fn extreme_of(best: f64, start: f64) -> f64 {
    if best == start { f64::NAN } else { best }
}

impl<V: Value> Integrator for Sum<'_, V> {
    type State = f64;
    fn start(&self) -> f64 {
        0.0
    }
    #[inline(always)]
    fn visit(&self, acc: &mut f64, s: &Segment) {
        *acc = column(*acc, self.0[s.offset].into(), s.length());
    }
    fn finish(&self, acc: &f64) -> f64 {
        *acc
    }
    fn check(&self, grid: &SphericalGrid) -> Result<(), ProjectError> {
        check_field(grid, "field", self.0, false)
    }
    #[inline(always)]
    fn visit_step(&self, acc: &mut [f64], step: &Step<'_>) {
        let Some(acc) = full(acc) else {
            return one_by_one(self, acc, step);
        };
        let (f, dl) = (
            values(self.0, &step.offsets(), step.lanes.width),
            step.lengths(),
        );
        update(acc, step, |acc, i| column(acc, f[i], dl[i]));
    }
    fn shape(&self) -> Option<Shape<'_>> {
        Some(Shape::Column {
            field: V::field(self.0)?,
            by_length: true,
        })
    }
}

/// The length-weighted mean: `sum f * dl / sum dl`; NaN where the line misses the grid.
#[derive(Clone, Copy, Debug)]
pub struct Mean<'a, V>(
    /// The field, one value per voxel in native order, C order ([`Segment::offset`]).
    pub &'a [V],
);

impl<V: Value> Integrator for Mean<'_, V> {
    /// `(sum f * dl, sum dl)`.
    type State = (f64, f64);
    fn start(&self) -> (f64, f64) {
        (0.0, 0.0)
    }
    #[inline(always)]
    fn visit(&self, state: &mut (f64, f64), s: &Segment) {
        *state = mean(*state, self.0[s.offset].into(), s.length());
    }
    fn finish(&self, state: &(f64, f64)) -> f64 {
        mean_of(state)
    }
    fn check(&self, grid: &SphericalGrid) -> Result<(), ProjectError> {
        check_field(grid, "field", self.0, false)
    }
    #[inline(always)]
    fn visit_step(&self, states: &mut [(f64, f64)], step: &Step<'_>) {
        let Some(states) = full(states) else {
            return one_by_one(self, states, step);
        };
        let (f, dl) = (
            values(self.0, &step.offsets(), step.lanes.width),
            step.lengths(),
        );
        update(states, step, |state, i| mean(state, f[i], dl[i]));
    }
    fn shape(&self) -> Option<Shape<'_>> {
        Some(Shape::Mean {
            field: V::field(self.0)?,
        })
    }
}

/// The largest value of the field in the voxels the line passes through; NaN where it
/// misses the grid.
#[derive(Clone, Copy, Debug)]
pub struct Max<'a, V>(
    /// The field, one value per voxel in native order, C order ([`Segment::offset`]).
    pub &'a [V],
);

/// The smallest value of the field in the voxels the line passes through; NaN where it
/// misses the grid.
#[derive(Clone, Copy, Debug)]
pub struct Min<'a, V>(
    /// The field, one value per voxel in native order, C order ([`Segment::offset`]).
    pub &'a [V],
);

/// `Max` and `Min`: the running extreme (starting at an infinity no finite value
/// reaches) and the comparison that replaces it.
macro_rules! extreme {
    ($name:ident, $start:expr, $beats:expr, $max:expr) => {
        impl<V: Value> Integrator for $name<'_, V> {
            type State = f64;
            fn start(&self) -> f64 {
                $start
            }
            #[inline(always)]
            fn visit(&self, best: &mut f64, s: &Segment) {
                *best = $beats(*best, self.0[s.offset].into());
            }
            fn finish(&self, best: &f64) -> f64 {
                extreme_of(*best, $start)
            }
            fn check(&self, grid: &SphericalGrid) -> Result<(), ProjectError> {
                check_field(grid, "field", self.0, false)
            }
            #[inline(always)]
            fn visit_step(&self, best: &mut [f64], step: &Step<'_>) {
                let Some(best) = full(best) else {
                    return one_by_one(self, best, step);
                };
                let f = values(self.0, &step.offsets(), step.lanes.width);
                update(best, step, |best, i| $beats(best, f[i]));
            }
            fn shape(&self) -> Option<Shape<'_>> {
                Some(Shape::Extreme {
                    field: V::field(self.0)?,
                    max: $max,
                })
            }
        }
    };
}

extreme!(Max, f64::NEG_INFINITY, larger, true);
extreme!(Min, f64::INFINITY, smaller, false);

/// Emission and absorption, front to back along the view: per visit, with `j` the
/// emission and `k` the absorption coefficient of the voxel and `dl` the visit's length,
/// `I += T * j * (1 - exp(-k dl)) / k` (`T * j * dl` where `k dl` is 0) and
/// `T *= exp(-k dl)`, from `I = 0`, `T = 1`; the pixel is `I`.
///
/// `1 - exp(-k dl)` is computed as `-expm1(-k dl)` (to a few ulps, one implementation
/// for one ray and for lanes), accurate for optically thin voxels.
///
/// With `stop_below` above 0, a line stops once `T` falls below it: what it would have
/// gathered further is at most `T` times the largest `j / k` behind (or `T` times the
/// largest `j` times the remaining length where `k` is 0). At 0, the default of
/// [`EmissionAbsorption::new`], every line runs to its end and the image is exact.
#[derive(Clone, Copy, Debug)]
pub struct EmissionAbsorption<'a, J, K> {
    /// The emission coefficient `j`, one value per voxel ([`Segment::offset`]).
    pub emission: &'a [J],
    /// The absorption coefficient `k` (at least 0), one value per voxel.
    pub absorption: &'a [K],
    /// The transmittance below which a line stops, in `[0, 1]` (0: never).
    pub stop_below: f64,
}

impl<'a, J, K> EmissionAbsorption<'a, J, K> {
    /// Emission and absorption of these fields, every line to its end.
    pub fn new(emission: &'a [J], absorption: &'a [K]) -> Self {
        EmissionAbsorption {
            emission,
            absorption,
            stop_below: 0.0,
        }
    }

    /// The same, each line stopping once its transmittance falls below `t` (in `[0, 1]`,
    /// checked when the projection starts).
    pub fn stop_below(self, t: f64) -> Self {
        EmissionAbsorption {
            stop_below: t,
            ..self
        }
    }
}

/// The visit's part in emission-absorption: `(I, T)` after a visit of length `dl` with
/// emission `j` and absorption `k` (for one lane, `f64`, or eight, `f64x8`).
#[inline(always)]
pub(super) fn absorb<T: Real>(i: T, t: T, j: T, k: T, dl: T) -> (T, T) {
    let x = k * dl;
    let e = exp_m1_nonpositive(-x);
    let emitted = T::select(T::splat(0.0).lt(x), -e / k, dl);
    (i + t * j * emitted, t * (T::splat(1.0) + e))
}

/// One packet step of emission-absorption: every lane that finished a visit takes in its
/// emission `j`, absorption `k` and length, eight lanes at a time.
#[inline(always)]
pub(super) fn absorb_step(
    states: &mut [(f64, f64); MAX_LANES],
    step: &Step<'_>,
    j: &[f64; MAX_LANES],
    k: &[f64; MAX_LANES],
) {
    let dl = step.lengths();
    for q in 0..step.lanes.width.div_ceil(8).min(MAX_LANES / 8) {
        let lanes = &mut states[8 * q..8 * q + 8];
        let octet = |a: &[f64; MAX_LANES]| f64x8::load(&a[8 * q..]);
        let before = (
            f64x8::new(std::array::from_fn(|l| lanes[l].0)),
            f64x8::new(std::array::from_fn(|l| lanes[l].1)),
        );
        let after = absorb(before.0, before.1, octet(j), octet(k), octet(&dl));
        let keep = <f64x8 as Lanes>::mask(step.lanes.keep >> (8 * q));
        let (i, t) = (
            Real::select(keep, after.0, before.0).to_array(),
            Real::select(keep, after.1, before.1).to_array(),
        );
        for (l, state) in lanes.iter_mut().enumerate() {
            *state = (i[l], t[l]);
        }
    }
}

impl<J: Value, K: Value> Integrator for EmissionAbsorption<'_, J, K> {
    /// `(I, T)`: the light gathered so far and the transmittance in front of the next
    /// visit.
    type State = (f64, f64);
    fn start(&self) -> (f64, f64) {
        (0.0, 1.0)
    }
    #[inline(always)]
    fn visit(&self, state: &mut (f64, f64), s: &Segment) {
        let (j, k): (f64, f64) = (
            self.emission[s.offset].into(),
            self.absorption[s.offset].into(),
        );
        *state = absorb(state.0, state.1, j, k, s.length());
    }
    fn finish(&self, state: &(f64, f64)) -> f64 {
        state.0
    }
    fn check(&self, grid: &SphericalGrid) -> Result<(), ProjectError> {
        if !(0.0..=1.0).contains(&self.stop_below) {
            return Err(ProjectError::StopBelow(self.stop_below));
        }
        check_field(grid, "emission", self.emission, false)?;
        check_field(grid, "absorption", self.absorption, true)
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
        let j = values(self.emission, &offsets, step.lanes.width);
        let k = values(self.absorption, &offsets, step.lanes.width);
        absorb_step(states, step, &j, &k);
    }
    fn shape(&self) -> Option<Shape<'_>> {
        Some(Shape::Absorbing {
            emission: J::field(self.emission)?,
            absorption: K::field(self.absorption)?,
            stop_below: self.stop_below,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_state_slices_take_the_segments_one_by_one() {
        // Four lanes of a 2 x 1 x 3 grid, lane 2 without a visit.
        let bins = {
            let mut b = [[0; MAX_LANES]; 3];
            b[0][..4].copy_from_slice(&[0, 1, 7, 1]);
            b[2][..4].copy_from_slice(&[2, 0, 9, 1]);
            b
        };
        let mut t_enter = [0.0; MAX_LANES];
        let mut t_exit = [0.0; MAX_LANES];
        t_enter[..4].copy_from_slice(&[0.0, 1.0, 5.0, 2.0]);
        t_exit[..4].copy_from_slice(&[0.5, 3.0, 6.0, 2.25]);
        let step = Step {
            lanes: PacketStep {
                width: 4,
                keep: 0b1011,
                bins: &bins,
                t_enter: &t_enter,
                t_exit: &t_exit,
            },
            strides: Strides(3, 3),
        };
        let field = [1.0, 2.0, 4.0, 8.0, 16.0, 32.0];
        let want = [4.0 * 0.5, 8.0 * 2.0, 0.0, 16.0 * 0.25];
        let mut full_width = [0.0; MAX_LANES];
        Sum(&field[..]).visit_step(&mut full_width, &step);
        let mut short = [0.0; 4];
        Sum(&field[..]).visit_step(&mut short, &step);
        assert_eq!(full_width[..4], want);
        assert_eq!(short, want);
        let mut best = [f64::NEG_INFINITY; 4];
        Max(&field[..]).visit_step(&mut best, &step);
        assert_eq!(best, [4.0, 8.0, f64::NEG_INFINITY, 16.0]);
    }
}
