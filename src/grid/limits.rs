//! The largest grids the library accepts.

/// Most bins an axis may have: 2^22 = 4,194,304. Within it every bin and gap index the
/// kernels use (up to three turns of a fan's ring) is a whole number that single-precision
/// lanes hold exactly, and the edge tables stay tens of megabytes at most. More bins give
/// [`GridError::TooManyBins`](super::GridError::TooManyBins).
pub const MAX_BINS: usize = 1 << 22;

/// Largest magnitude of an angular edge, in radians (polar and azimuthal fans). Doubles
/// near it are `2^-42` (2.3e-13 rad) apart, so an edge is placed to within that and a
/// range's width (and whether it is the full circle) is known to a few of those; far beyond
/// it a double cannot place an edge at all (at 1e15 rad they are an eighth of a radian
/// apart). Any sector can be written within it. A larger edge gives
/// [`GridError::AngleRange`](super::GridError::AngleRange).
pub const MAX_ANGLE: f64 = 1024.0;
