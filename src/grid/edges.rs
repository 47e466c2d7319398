//! Bin edges of one axis: uniform, log-spaced or explicit.

use super::error::{Axis, GridError};
use super::limits::MAX_BINS;
use crate::simd::{Int, Real, Table};

/// The bin edges of one axis.
///
/// Uniform edges are `lo + (hi - lo) * j / n` for `j = 0..=n` (the last one is `hi` exactly);
/// explicit edges are used as given and must be strictly increasing.
#[derive(Clone, Debug, PartialEq)]
pub enum Edges {
    /// `n` equal bins from `lo` to `hi`.
    Uniform {
        /// Lowest edge.
        lo: f64,
        /// Highest edge.
        hi: f64,
        /// Number of bins.
        n: usize,
    },
    /// `n` logarithmically spaced bins from `lo > 0` to `hi`: edges
    /// `lo * (hi/lo)^(j/n)`, with `lo` and `hi` exact (see [`Edges::log_spaced`]).
    LogSpaced {
        /// Lowest edge.
        lo: f64,
        /// Highest edge.
        hi: f64,
        /// Number of bins.
        n: usize,
    },
    /// Explicit edges `e_0 < e_1 < ... < e_n` (`n + 1` values for `n` bins).
    Explicit(Vec<f64>),
}

impl Edges {
    /// `n` equal bins from `lo` to `hi`.
    pub fn uniform(lo: f64, hi: f64, n: usize) -> Self {
        Edges::Uniform { lo, hi, n }
    }

    /// Explicit, strictly increasing edges.
    pub fn explicit(edges: impl Into<Vec<f64>>) -> Self {
        Edges::Explicit(edges.into())
    }

    /// `n` logarithmically spaced bins from `lo > 0` to `hi` (edges `lo * (hi/lo)^(j/n)`,
    /// with `lo` and `hi` exact, computed when the grid is built).
    pub fn log_spaced(lo: f64, hi: f64, n: usize) -> Self {
        Edges::LogSpaced { lo, hi, n }
    }

    /// The edge list, validated: finite, at least one bin, strictly increasing.
    pub(crate) fn resolve(&self, axis: Axis) -> Result<Vec<f64>, GridError> {
        let bins = match self {
            Edges::Uniform { n, .. } | Edges::LogSpaced { n, .. } => *n,
            Edges::Explicit(e) => e.len().saturating_sub(1),
        };
        if bins > MAX_BINS {
            return Err(GridError::TooManyBins { axis, bins });
        }
        // The bounds of the generated kinds: finite, and at least one bin.
        let bounds = |lo: f64, hi: f64, n: usize| {
            if let Some(value) = [lo, hi].into_iter().find(|v| !v.is_finite()) {
                Err(GridError::NonFiniteEdge { axis, value })
            } else if n == 0 {
                Err(GridError::NoBins { axis })
            } else {
                Ok(n as f64)
            }
        };
        let edges = match *self {
            Edges::Uniform { lo, hi, n } => {
                let nf = bounds(lo, hi, n)?;
                let w = hi - lo;
                (0..=n)
                    .map(|j| if j == n { hi } else { lo + w * (j as f64) / nf })
                    .collect()
            }
            Edges::LogSpaced { lo, hi, n } => {
                let nf = bounds(lo, hi, n)?;
                (0..=n)
                    .map(|j| match j {
                        0 => lo,
                        j if j == n => hi,
                        j => lo * (hi / lo).powf(j as f64 / nf),
                    })
                    .collect()
            }
            Edges::Explicit(ref e) => e.clone(),
        };
        if let Some(v) = edges.iter().find(|v| !v.is_finite()) {
            return Err(GridError::NonFiniteEdge { axis, value: *v });
        }
        if edges.len() < 2 {
            return Err(GridError::NoBins { axis });
        }
        if let Some(index) = edges.windows(2).position(|w| w[0] >= w[1]) {
            return Err(GridError::NotIncreasing { axis, index });
        }
        Ok(edges)
    }
}

/// The bin of `x` among the sorted `edges` ([`Real::search`]) from a guess, in the lanes of
/// `live` (others unspecified): the same result, found by walking from `guess` (any value;
/// clamped), in a step or two when the guess is within a bin or two of the answer, as it
/// is for nearly uniform edges. The binary search's chain of dependent loads is what it
/// saves.
#[inline(always)]
pub(crate) fn search_from<R: Real>(edges: &Table, x: R, guess: R::Int, live: R::Mask) -> R::Int {
    let last = edges.len() as i32 - 1;
    // Also NaN: below every edge.
    let below = !R::splat(edges[0]).le(x);
    let above = R::splat(edges[edges.len() - 1]).le(x);
    // Now edges[0] <= x < edges[last] in the lanes that walk: the answer is in 0..last,
    // and both walks stop.
    let walk = live & !below & !above;
    let one = R::Int::splat(1);
    let mut k = guess
        .at_least(R::Int::splat(0))
        .at_most(R::Int::splat(last - 1));
    loop {
        let down = walk & x.lt(edges.at(k));
        if !R::any(down) {
            break;
        }
        k = R::Int::select(down, k - one, k);
    }
    loop {
        let up = walk & edges.at(k + one).le(x);
        if !R::any(up) {
            break;
        }
        k = R::Int::select(up, k + one, k);
    }
    R::Int::select(below, -one, R::Int::select(above, R::Int::splat(last), k))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simd::Lanes;

    #[test]
    fn search_from_any_guess_agrees_with_search() {
        let edges = [0.0, 0.5, 0.75, 2.0, 3.0];
        let table = Table::new(edges.to_vec());
        let xs = [
            -1.0,
            0.0,
            0.1,
            0.5,
            0.6,
            0.75,
            1.0,
            2.0,
            2.5,
            3.0,
            9.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        let guesses = [-100.0, -1.0, 0.0, 2.0, 4.0, 100.0, f64::NAN, 1e30];
        for x in xs {
            let want = f64::search(&edges, x, true);
            assert_eq!(want, edges.partition_point(|&e| e <= x) as i32 - 1);
            for guess in guesses {
                let guess = guess as i32;
                assert_eq!(
                    search_from(&table, x, guess, true),
                    want,
                    "x {x}, guess {guess}"
                );
            }
        }
        // In lanes: eight of the points at a time, with guesses anywhere (NaN included).
        for shift in 0..xs.len() {
            let x: Vec<f64> = (0..8).map(|j| xs[(shift + j) % xs.len()]).collect();
            let g: Vec<f64> = (0..8).map(|j| guesses[(shift + j) % 8]).collect();
            let (x, g) = (wide::f64x8::load(&x), wide::f64x8::load(&g));
            let all = wide::f64x8::all_lanes();
            let got = search_from(&table, x, g, all);
            assert_eq!(got.to_array(), f64x8_search(&edges, x));
            assert_eq!(
                wide::f64x8::search(&edges, x, all).to_array(),
                f64x8_search(&edges, x)
            );
        }
    }

    fn f64x8_search(edges: &[f64], x: wide::f64x8) -> [f64; 8] {
        x.to_array().map(|x| f64::search(edges, x, true) as f64)
    }
}
