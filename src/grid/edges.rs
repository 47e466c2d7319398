//! Bin edges of one axis: uniform, log-spaced or explicit.

use super::error::{Axis, GridError};
use super::limits::MAX_BINS;
use crate::simd::Lanes;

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

/// Index of the bin of `x` in sorted `edges`: the largest `j` with `edges[j] <= x`,
/// `-1` below the first edge and `edges.len() - 1` at or above the last one.
pub(crate) fn search(edges: &[f64], x: f64) -> i32 {
    edges.partition_point(|&e| e <= x) as i32 - 1
}

/// [`search`] from a guess: the same result, found by walking from `guess` (any value;
/// clamped), in a step or two when the guess is within a bin or two of the answer, as it
/// is for nearly uniform edges. The binary search's chain of dependent loads is what it
/// saves.
pub(crate) fn search_from(edges: &[f64], x: f64, guess: i32) -> i32 {
    let last = edges.len() - 1;
    // Also NaN: below every edge, as for `search`.
    if x.is_nan() || x < edges[0] {
        return -1;
    }
    if x >= edges[last] {
        return last as i32;
    }
    // Now edges[0] <= x < edges[last]: the answer is in 0..last, and both walks stop.
    let mut k = (guess.max(0) as usize).min(last - 1);
    while edges[k] > x {
        k -= 1;
    }
    while edges[k + 1] <= x {
        k += 1;
    }
    k as i32
}

/// [`search_from`] in every lane of `live` (bit `i`: lane `i`): the same bins, whatever
/// the guesses (lanes holding whole numbers). Other lanes are unspecified.
#[inline(always)]
pub(crate) fn search_from_lanes<L: Lanes>(edges: &[f64], x: L, guess: L, live: u32) -> L {
    let last = (edges.len() - 1) as f64;
    // Also NaN: below every edge.
    let below = !L::splat(edges[0]).le(x);
    let above = L::splat(edges[edges.len() - 1]).le(x);
    let walk = L::mask(live) & !below & !above;
    let one = L::splat(1.0);
    let mut k = guess.max(L::splat(0.0)).min(L::splat(last - 1.0));
    loop {
        let down = walk & x.lt(L::gather(edges, k));
        if !L::any(down) {
            break;
        }
        k = L::select(down, k - one, k);
    }
    loop {
        let up = walk & L::gather(edges, k + one).le(x);
        if !L::any(up) {
            break;
        }
        k = L::select(up, k + one, k);
    }
    L::select(below, -one, L::select(above, L::splat(last), k))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn search_from_any_guess_agrees_with_search() {
        let edges = [0.0, 0.5, 0.75, 2.0, 3.0];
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
        for x in xs {
            for guess in [-100, -1, 0, 1, 2, 3, 4, 5, 100, i32::MIN, i32::MAX] {
                assert_eq!(
                    search_from(&edges, x, guess),
                    search(&edges, x),
                    "x {x}, guess {guess}"
                );
            }
        }
        // In lanes: eight of the points at a time, with guesses anywhere (NaN included).
        let guesses = [-100.0, -1.0, 0.0, 2.0, 4.0, 100.0, f64::NAN, 1e30];
        for shift in 0..xs.len() {
            let x: Vec<f64> = (0..8).map(|j| xs[(shift + j) % xs.len()]).collect();
            let g: Vec<f64> = (0..8).map(|j| guesses[(shift + j) % 8]).collect();
            let got = search_from_lanes(
                &edges,
                wide::f64x8::new(x[..].try_into().unwrap()),
                wide::f64x8::new(g[..].try_into().unwrap()),
                0xff,
            );
            for (j, &xj) in x.iter().enumerate() {
                assert_eq!(got.to_array()[j], search(&edges, xj) as f64, "x {xj}");
            }
        }
    }
}
