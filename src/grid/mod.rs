//! The grid model: centre, radial / polar / azimuthal edges, angle convention, validated,
//! and each axis' edges precomputed in the form its boundary family reads
//! (`shell_axis.rs`, `fan_axis.rs`, `cone_axis.rs`).

pub(crate) mod cone_axis;
pub(crate) mod edges;
mod error;
pub(crate) mod fan_axis;
#[cfg(test)]
pub(crate) mod fixtures;
mod limits;
pub(crate) mod shell_axis;

pub use edges::Edges;
pub use error::{Axis, GridError};
pub use limits::{MAX_ANGLE, MAX_BINS};

use crate::frame::GridFrame;
use crate::simd::Table;
use crate::simd::exact::{PLAIN_POW2, pow2, scale_pow2};
use cone_axis::ConeAxis;
use fan_axis::{FanAxis, FanPlane};
use glam::DVec3;
use shell_axis::{ShellAxis, UniformRadii};
use std::f64::consts::{PI, TAU};

/// Which angles the polar and azimuthal edges measure (SPEC section 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Convention {
    /// The seed document's: polar `atan2(y, x)` (half-planes containing the z axis) and
    /// azimuthal `atan2(z, x)` (half-planes containing the y axis), both in `[0, 2 pi)`.
    Seed,
    /// Physics (yt, RADMC-3D, Hyperion): polar `theta = acos(z / r)` in `[0, pi]` (cones
    /// around the z axis) and azimuthal `phi = atan2(y, x)` in `[0, 2 pi)`.
    Physics,
}

/// Which bin a ray lying in an angular boundary surface belongs to (SPEC section 1): a
/// fan's half-plane (a ray through the fan's axis, or parallel to it, in the plane of an
/// edge), the physics equatorial plane, or a physics cone (a ray through the centre along
/// one of its lines). Points off the boundaries, and rays that cross them, are classified
/// by the half-open bins under either rule.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum BoundaryTie {
    /// The bin above the boundary, whose lower edge it is: the half-open rule that every
    /// point follows.
    #[default]
    Above,
    /// The bin below it, which the boundary closes (the seed document's rule): an angle on
    /// an interior edge belongs to the bin under the edge. The range's lowest edge still
    /// belongs to the first bin (angle 0 of a full circle to bin 0), and a sector's top
    /// edge closes the last bin under either rule.
    Below,
}

impl BoundaryTie {
    /// Both rules, the default first.
    pub const ALL: &'static [BoundaryTie] = &[BoundaryTie::Above, BoundaryTie::Below];

    /// The rule's name on the command line and in Python: `above` or `below`.
    pub fn name(self) -> &'static str {
        match self {
            BoundaryTie::Above => "above",
            BoundaryTie::Below => "below",
        }
    }
}

impl std::fmt::Display for BoundaryTie {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that no [`BoundaryTie`] has (its `FromStr`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownBoundaryTie(pub String);

impl std::fmt::Display for UnknownBoundaryTie {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "unknown boundary tie '{}' (expected above or below)",
            self.0
        )
    }
}

impl std::error::Error for UnknownBoundaryTie {}

impl std::str::FromStr for BoundaryTie {
    type Err = UnknownBoundaryTie;

    /// The rule called `name` ([`BoundaryTie::name`]).
    fn from_str(name: &str) -> Result<Self, UnknownBoundaryTie> {
        BoundaryTie::ALL
            .iter()
            .copied()
            .find(|t| t.name() == name)
            .ok_or_else(|| UnknownBoundaryTie(name.to_string()))
    }
}

/// How close a ray must come to an angular boundary that is not a coordinate plane to lie
/// in it ([`BoundaryTie`]): the sine of its angle to the boundary at most this, and its
/// distance from the boundary's axis line (a fan's) or point (the centre, for a cone) at
/// most this many units of the grid's local frame (`r_max` rounded up to a power of two).
/// 64 ulps: the rounding of the edges' directions and of the ray's line, many times over.
/// A ray's side of a coordinate plane is exact (SPEC section 1).
pub const LYING_TOLERANCE: f64 = 64.0 * f64::EPSILON;

/// The polar family's precomputed geometry.
#[derive(Clone, Debug)]
pub(crate) enum PolarAxis {
    Fan(FanAxis),
    Cone(ConeAxis),
}

impl PolarAxis {
    /// Whether the axis is one bin over its whole range, with no boundary to cross.
    pub fn is_whole(&self) -> bool {
        match self {
            PolarAxis::Fan(axis) => axis.whole,
            PolarAxis::Cone(axis) => axis.whole,
        }
    }
}

/// A validated spherical grid. Build one with [`SphericalGrid::builder`] or
/// [`SphericalGrid::new`]; walk rays through it with [`SphericalGrid::walk`].
#[derive(Clone, Debug)]
pub struct SphericalGrid {
    convention: Convention,
    center: DVec3,
    radial_edges: Vec<f64>,
    polar_edges: Vec<f64>,
    azimuthal_edges: Vec<f64>,
    /// Centre and scale of the rays' local frames (outer radius in `[0.5, 1)`).
    pub(crate) frame: GridFrame,
    pub(crate) shells: ShellAxis,
    pub(crate) polar: PolarAxis,
    pub(crate) azimuthal: FanAxis,
    specialised: bool,
    boundary_tie: BoundaryTie,
}

impl SphericalGrid {
    /// Starts a grid of the given convention: centre at the origin, one bin over the full
    /// polar and azimuthal range; radial edges must be set.
    pub fn builder(convention: Convention) -> GridBuilder {
        GridBuilder {
            convention,
            center: DVec3::ZERO,
            radial: None,
            polar: None,
            azimuthal: None,
            specialise: true,
            boundary_tie: BoundaryTie::Above,
        }
    }

    /// A grid from all of its parts.
    pub fn new(
        convention: Convention,
        center: DVec3,
        radial: Edges,
        polar: Edges,
        azimuthal: Edges,
    ) -> Result<Self, GridError> {
        Self::builder(convention)
            .center(center)
            .radial(radial)
            .polar(polar)
            .azimuthal(azimuthal)
            .build()
    }

    /// The angle convention.
    pub fn convention(&self) -> Convention {
        self.convention
    }

    /// The centre.
    pub fn center(&self) -> DVec3 {
        self.center
    }

    /// Radial edges `r_0 < ... < r_N`.
    pub fn radial_edges(&self) -> &[f64] {
        &self.radial_edges
    }

    /// Polar edges (radians).
    pub fn polar_edges(&self) -> &[f64] {
        &self.polar_edges
    }

    /// Azimuthal edges (radians).
    pub fn azimuthal_edges(&self) -> &[f64] {
        &self.azimuthal_edges
    }

    /// Number of bins per axis, `[radial, polar, azimuthal]`.
    pub fn shape(&self) -> [usize; 3] {
        [
            self.radial_edges.len() - 1,
            self.polar_edges.len() - 1,
            self.azimuthal_edges.len() - 1,
        ]
    }

    /// Number of radial shells `N`.
    pub fn radial_bins(&self) -> u32 {
        (self.radial_edges.len() - 1) as u32
    }

    /// Whether walks leave out what the grid does not need (`GridBuilder::specialise`, a
    /// switch for tests and measurements).
    #[doc(hidden)]
    pub fn is_specialised(&self) -> bool {
        self.specialised
    }

    /// The bin of rays lying in an angular boundary ([`GridBuilder::boundary_tie`]).
    pub fn boundary_tie(&self) -> BoundaryTie {
        self.boundary_tie
    }

    /// The same grid with rays lying in an angular boundary in the bin `tie` gives
    /// ([`GridBuilder::boundary_tie`]).
    pub fn with_boundary_tie(mut self, tie: BoundaryTie) -> Self {
        self.boundary_tie = tie;
        self.azimuthal.tie = tie;
        match &mut self.polar {
            PolarAxis::Fan(axis) => axis.tie = tie,
            PolarAxis::Cone(axis) => axis.tie = tie,
        }
        self
    }

    /// Outer radius `r_N`.
    pub fn r_max(&self) -> f64 {
        self.radial_edges[self.radial_edges.len() - 1]
    }
}

/// Collects the parts of a [`SphericalGrid`]; [`GridBuilder::build`] validates them.
#[derive(Clone, Debug)]
pub struct GridBuilder {
    convention: Convention,
    center: DVec3,
    radial: Option<Edges>,
    polar: Option<Edges>,
    azimuthal: Option<Edges>,
    specialise: bool,
    boundary_tie: BoundaryTie,
}

impl GridBuilder {
    /// Sets the centre (default the origin).
    pub fn center(mut self, center: DVec3) -> Self {
        self.center = center;
        self
    }

    /// Sets the radial edges (required).
    pub fn radial(mut self, edges: Edges) -> Self {
        self.radial = Some(edges);
        self
    }

    /// Sets the polar edges (default: one bin over `[0, 2 pi]` (seed) or `[0, pi]` (physics)).
    pub fn polar(mut self, edges: Edges) -> Self {
        self.polar = Some(edges);
        self
    }

    /// Sets the azimuthal edges (default: one bin over `[0, 2 pi]`).
    pub fn azimuthal(mut self, edges: Edges) -> Self {
        self.azimuthal = Some(edges);
        self
    }

    /// Whether walks through the grid may leave out what it does not need (default
    /// `true`): the family of an angular axis with one bin over its whole range (a full
    /// circle, or `[0, pi]` of physics theta), which has no boundary. The walks are the same
    /// bit for bit either way; `false` runs the general walk. A switch for the library's
    /// tests and measurements, hidden from the documentation and not part of the stable API.
    #[doc(hidden)]
    pub fn specialise(mut self, on: bool) -> Self {
        self.specialise = on;
        self
    }

    /// Which bin a ray lying in an angular boundary surface belongs to (default
    /// [`BoundaryTie::Above`], the half-open rule; the seed-compatible function uses
    /// [`BoundaryTie::Below`]).
    pub fn boundary_tie(mut self, tie: BoundaryTie) -> Self {
        self.boundary_tie = tie;
        self
    }

    /// Validates everything and precomputes the boundary geometry.
    pub fn build(self) -> Result<SphericalGrid, GridError> {
        if !self.center.is_finite() {
            return Err(GridError::NonFiniteCenter);
        }
        let radial_spec = self
            .radial
            .ok_or(GridError::NoBins { axis: Axis::Radial })?;
        let radial = radial_spec.resolve(Axis::Radial)?;
        if radial[0] < 0.0 {
            return Err(GridError::NegativeRadius { value: radial[0] });
        }
        let frame = GridFrame::new(self.center, radial[radial.len() - 1]);
        let scale_exp = frame.scale_exp;
        let scaled: Vec<f64> = radial.iter().map(|&r| scale_pow2(r, scale_exp)).collect();
        if let Some(&r) = radial
            .iter()
            .zip(&scaled)
            .find(|(r, s)| **r > 0.0 && **s < f64::MIN_POSITIVE)
            .map(|(r, _)| r)
        {
            return Err(GridError::RadiusOutOfRange { value: r });
        }
        let polar_default = match self.convention {
            Convention::Seed => Edges::uniform(0.0, TAU, 1),
            Convention::Physics => Edges::uniform(0.0, PI, 1),
        };
        let polar_edges = self.polar.unwrap_or(polar_default).resolve(Axis::Polar)?;
        let azimuthal_edges = self
            .azimuthal
            .unwrap_or(Edges::uniform(0.0, TAU, 1))
            .resolve(Axis::Azimuthal)?;
        let tie = self.boundary_tie;
        let (mut polar, mut azimuthal) = match self.convention {
            Convention::Seed => (
                PolarAxis::Fan(FanAxis::new(FanPlane::Xy, &polar_edges, Axis::Polar, tie)?),
                FanAxis::new(FanPlane::Xz, &azimuthal_edges, Axis::Azimuthal, tie)?,
            ),
            Convention::Physics => (
                PolarAxis::Cone(ConeAxis::new(&polar_edges, Axis::Polar, tie)?),
                FanAxis::new(FanPlane::Xy, &azimuthal_edges, Axis::Azimuthal, tie)?,
            ),
        };
        if !self.specialise {
            azimuthal.whole = false;
            match &mut polar {
                PolarAxis::Fan(axis) => axis.whole = false,
                PolarAxis::Cone(axis) => axis.whole = false,
            }
        }
        Ok(SphericalGrid {
            convention: self.convention,
            center: self.center,
            radial_edges: radial,
            polar_edges,
            azimuthal_edges,
            frame,
            shells: ShellAxis {
                uniform: match radial_spec {
                    Edges::Uniform { lo, hi, n } if PLAIN_POW2.contains(&scale_exp) => {
                        Some(UniformRadii::new(lo, hi, n, pow2(scale_exp), scaled[n]))
                    }
                    _ => None,
                },
                radii: Table::new(scaled),
            },
            polar,
            azimuthal,
            specialised: self.specialise,
            boundary_tie: tie,
        })
    }
}
