//! Rays and the errors a walk can report.

use glam::DVec3;
use std::fmt;

/// A ray `p(t) = origin + t * direction`, walked over `[t_begin, t_end]`.
///
/// The direction need not have unit length: time is measured in units of `direction`.
/// `t_end` may be `f64::INFINITY` (walk until the ray leaves the grid for good).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Point at `t = 0`.
    pub origin: DVec3,
    /// Displacement per unit of time; finite and non-zero.
    pub direction: DVec3,
    /// Start of the walked time range (finite).
    pub t_begin: f64,
    /// End of the walked time range (finite or `+inf`, at least `t_begin`).
    pub t_end: f64,
}

impl Ray {
    /// A ray walked from `t = 0` until it leaves the grid.
    pub fn new(origin: DVec3, direction: DVec3) -> Self {
        Ray {
            origin,
            direction,
            t_begin: 0.0,
            t_end: f64::INFINITY,
        }
    }

    /// A ray walked over `[t_begin, t_end]`.
    pub fn with_range(origin: DVec3, direction: DVec3, t_begin: f64, t_end: f64) -> Self {
        Ray {
            origin,
            direction,
            t_begin,
            t_end,
        }
    }

    /// The point at time `t`.
    pub fn at(&self, t: f64) -> DVec3 {
        self.origin + self.direction * t
    }

    /// Checks the ray against SPEC section 3 (finite numbers, non-zero direction,
    /// `t_begin <= t_end`, `t_end` finite or `+inf`).
    pub fn validate(&self) -> Result<(), WalkError> {
        if !self.origin.is_finite() {
            return Err(WalkError::NonFiniteOrigin);
        }
        if !self.direction.is_finite() {
            return Err(WalkError::NonFiniteDirection);
        }
        if self.direction == DVec3::ZERO {
            return Err(WalkError::ZeroDirection);
        }
        if !self.t_begin.is_finite() {
            return Err(WalkError::NonFiniteTBegin(self.t_begin));
        }
        if self.t_end.is_nan() || self.t_end == f64::NEG_INFINITY {
            return Err(WalkError::InvalidTEnd(self.t_end));
        }
        if self.t_end < self.t_begin {
            return Err(WalkError::EndBeforeBegin {
                t_begin: self.t_begin,
                t_end: self.t_end,
            });
        }
        Ok(())
    }
}

/// Why a ray could not be walked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WalkError {
    /// The origin has a NaN or infinite coordinate.
    NonFiniteOrigin,
    /// The direction has a NaN or infinite coordinate.
    NonFiniteDirection,
    /// The direction is the zero vector.
    ZeroDirection,
    /// `t_begin` is NaN or infinite.
    NonFiniteTBegin(f64),
    /// `t_end` is NaN or `-inf`.
    InvalidTEnd(f64),
    /// `t_end < t_begin`.
    EndBeforeBegin {
        /// The given start time.
        t_begin: f64,
        /// The given end time.
        t_end: f64,
    },
    /// The ray's scale relative to the grid is outside what double precision can
    /// represent (for example a direction 1e300 times the grid radius per unit time and
    /// a grid radius of 1e-300): its crossing times would overflow or underflow.
    OutOfRange,
    /// The walk took more steps than its bound (SPEC section 3); this indicates a bug and
    /// is reported instead of looping.
    StepLimit,
}

impl fmt::Display for WalkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            WalkError::NonFiniteOrigin => write!(f, "ray origin must be finite"),
            WalkError::NonFiniteDirection => write!(f, "ray direction must be finite"),
            WalkError::ZeroDirection => write!(f, "ray direction must not be zero"),
            WalkError::NonFiniteTBegin(t) => write!(f, "t_begin must be finite, got {t}"),
            WalkError::InvalidTEnd(t) => write!(f, "t_end must be finite or +inf, got {t}"),
            WalkError::EndBeforeBegin { t_begin, t_end } => {
                write!(f, "t_end ({t_end}) is before t_begin ({t_begin})")
            }
            WalkError::OutOfRange => write!(
                f,
                "ray and grid scales differ too much for double-precision crossing times"
            ),
            WalkError::StepLimit => write!(f, "walk exceeded its step bound (internal error)"),
        }
    }
}

impl std::error::Error for WalkError {}
