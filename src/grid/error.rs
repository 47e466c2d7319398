//! Errors raised while building a grid.

use std::fmt;

/// Which list of bin edges an error is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    /// Radial shell edges.
    Radial,
    /// Polar edges (seed: angle in the x-y plane; physics: theta).
    Polar,
    /// Azimuthal edges (seed: angle in the x-z plane; physics: phi).
    Azimuthal,
}

impl fmt::Display for Axis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Axis::Radial => "radial",
            Axis::Polar => "polar",
            Axis::Azimuthal => "azimuthal",
        })
    }
}

/// Why a grid could not be built. Every variant names the offending axis or value.
#[derive(Clone, Debug, PartialEq)]
pub enum GridError {
    /// The centre has a NaN or infinite coordinate.
    NonFiniteCenter,
    /// An edge (or a uniform bound) is NaN or infinite.
    NonFiniteEdge {
        /// The axis.
        axis: Axis,
        /// The offending value.
        value: f64,
    },
    /// An axis has no bins (`n = 0`, or fewer than two explicit edges).
    NoBins {
        /// The axis.
        axis: Axis,
    },
    /// Edges are not strictly increasing (`edges[index] >= edges[index + 1]`).
    NotIncreasing {
        /// The axis.
        axis: Axis,
        /// Position of the first edge of the offending pair.
        index: usize,
    },
    /// A radial edge is negative.
    NegativeRadius {
        /// The offending value.
        value: f64,
    },
    /// An angular range violates the limits of SPEC section 1 (`0 < hi - lo <= 2 pi`;
    /// physics theta within `[0, pi]`), or an angular edge's magnitude exceeds
    /// [`MAX_ANGLE`](crate::MAX_ANGLE).
    AngleRange {
        /// The axis.
        axis: Axis,
        /// Lowest edge.
        lo: f64,
        /// Highest edge.
        hi: f64,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// Two neighbouring edges are too close to be told apart in double precision
    /// (their boundary surfaces round to the same one).
    EdgesTooClose {
        /// The axis.
        axis: Axis,
        /// Position of the first edge of the offending pair.
        index: usize,
    },
    /// An axis has more bins than [`MAX_BINS`](crate::MAX_BINS).
    TooManyBins {
        /// The axis.
        axis: Axis,
        /// Its number of bins.
        bins: usize,
    },
    /// The grid's radii span more than the double-precision exponent range allows.
    RadiusOutOfRange {
        /// The offending value.
        value: f64,
    },
}

impl fmt::Display for GridError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GridError::NonFiniteCenter => write!(f, "the grid centre must be finite"),
            GridError::NonFiniteEdge { axis, value } => {
                write!(f, "{axis} edges must be finite, got {value}")
            }
            GridError::NoBins { axis } => write!(f, "the {axis} axis needs at least one bin"),
            GridError::TooManyBins { axis, bins } => write!(
                f,
                "the {axis} axis has {bins} bins, more than the {} supported",
                super::limits::MAX_BINS
            ),
            GridError::NotIncreasing { axis, index } => write!(
                f,
                "{axis} edges must be strictly increasing (edge {index} >= edge {})",
                index + 1
            ),
            GridError::NegativeRadius { value } => {
                write!(f, "radial edges must not be negative, got {value}")
            }
            GridError::AngleRange {
                axis,
                lo,
                hi,
                reason,
            } => write!(f, "{axis} range [{lo}, {hi}]: {reason}"),
            GridError::EdgesTooClose { axis, index } => write!(
                f,
                "{axis} edges {index} and {} are too close to be resolved in double precision",
                index + 1
            ),
            GridError::RadiusOutOfRange { value } => write!(
                f,
                "radial edge {value} is out of the representable range relative to the outer radius"
            ),
        }
    }
}

impl std::error::Error for GridError {}
