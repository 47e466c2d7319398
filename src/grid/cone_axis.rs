//! The physics theta edges as the cone family reads them: each edge's cosine and sine,
//! exact at 0, pi/2 and pi, and their squares.

use super::error::{Axis, GridError};
use super::{BoundaryTie, LYING_TOLERANCE};
use crate::simd::Table;
use std::f64::consts::{FRAC_PI_2, PI};

/// Precomputed theta edges.
#[derive(Clone, Debug)]
pub(crate) struct ConeAxis {
    /// Number of bins.
    pub n: i32,
    /// `cos theta_k`, exact at 0, pi/2 and pi.
    pub cos: Table,
    /// `sin theta_k`, exact at 0, pi/2 and pi.
    pub sin: Table,
    pub cos2: Table,
    pub sin2: Table,
    /// How far (the sine of the angle) a direction may lie off edge `k` and still lie in
    /// its cone: 0 at 0, pi/2 and pi (exact), [`LYING_TOLERANCE`] otherwise.
    pub slack: Table,
    /// The bin of directions lying in a cone.
    pub tie: BoundaryTie,
    /// Whether the axis is one bin from `theta = 0` to `pi`: its edges are the poles,
    /// lines no ray crosses, so the walkers leave the family out
    /// (`crate::families::whole`).
    pub whole: bool,
}

impl ConeAxis {
    /// Builds the cone list for validated, strictly increasing `edges` in `[0, pi]`.
    pub fn new(edges: &[f64], axis: Axis, tie: BoundaryTie) -> Result<Self, GridError> {
        let lo = edges[0];
        let hi = edges[edges.len() - 1];
        let top = PI + 4.0 * f64::EPSILON * PI;
        if lo < 0.0 || hi > top {
            return Err(GridError::AngleRange {
                axis,
                lo,
                hi,
                reason: "physics theta edges must lie within [0, pi]",
            });
        }
        let (cos, sin): (Vec<f64>, Vec<f64>) = edges
            .iter()
            .map(|&t| {
                if t == 0.0 {
                    (1.0, 0.0)
                } else if t >= PI {
                    (-1.0, 0.0)
                } else if (t - FRAC_PI_2).abs() <= 4.0 * f64::EPSILON {
                    (0.0, 1.0)
                } else {
                    (t.cos(), t.sin())
                }
            })
            .unzip();
        // Consecutive edge directions (cos, sin) must turn strictly (by at most pi).
        let distinct = |k: usize| {
            let cross = cos[k] * sin[k + 1] - sin[k] * cos[k + 1];
            cross > 0.0 || (cross == 0.0 && cos[k] * cos[k + 1] + sin[k] * sin[k + 1] < 0.0)
        };
        if let Some(index) = (0..edges.len() - 1).find(|&k| !distinct(k)) {
            return Err(GridError::EdgesTooClose { axis, index });
        }
        Ok(ConeAxis {
            n: edges.len() as i32 - 1,
            whole: edges.len() == 2 && cos[0] == 1.0 && cos[1] == -1.0,
            cos2: Table::new(cos.iter().map(|c| c * c).collect()),
            slack: Table::new(
                cos.iter()
                    .zip(&sin)
                    .map(|(&c, &s)| {
                        if c == 0.0 || s == 0.0 {
                            0.0
                        } else {
                            LYING_TOLERANCE
                        }
                    })
                    .collect(),
            ),
            tie,
            sin2: Table::new(sin.iter().map(|s| s * s).collect()),
            cos: Table::new(cos),
            sin: Table::new(sin),
        })
    }
}
