//! The radial edges as the shell family reads them: scaled radii, and for uniform edges
//! the terms that recompute a radius without the table.

use crate::simd::Table;

/// Radial edges in grid-local units.
#[derive(Clone, Debug)]
pub(crate) struct ShellAxis {
    /// `r_0 < r_1 < ... < r_N`, scaled.
    pub radii: Table,
    /// For uniform edges: how to recompute `radii[k]` bit for bit without a table.
    pub uniform: Option<UniformRadii>,
}

/// Uniform radial edges: `radii[k] = (lo + width * k / n) * scale`, `radii[n] = outer`,
/// the same expression [`crate::Edges::Uniform`] resolves to.
#[derive(Clone, Copy, Debug)]
pub(crate) struct UniformRadii {
    pub lo: f64,
    pub width: f64,
    pub n: f64,
    pub scale: f64,
    pub outer: f64,
    /// `n / (width * scale)` and `lo * n / width`: a radius `r` lies about
    /// `r * bins_per_unit - bins_below` bins out (a guess that a search from it settles).
    pub bins_per_unit: f64,
    pub bins_below: f64,
    /// `width * scale / n` and `lo * scale`: `f32` lanes' radius `k * step + lo_scaled`.
    pub step: f64,
    pub lo_scaled: f64,
    /// `1 / n` where `n` is a power of two: then `x / n` is exactly `x * (1 / n)`, and
    /// `f64` lanes multiply instead of dividing.
    pub inv_n: Option<f64>,
}

impl UniformRadii {
    /// The terms of `n` uniform edges from `lo` to `hi`, scaled by `scale` (a power of
    /// two), whose outer radius scales to `outer`.
    pub fn new(lo: f64, hi: f64, n: usize, scale: f64, outer: f64) -> Self {
        UniformRadii {
            lo,
            width: hi - lo,
            n: n as f64,
            scale,
            outer,
            bins_per_unit: n as f64 / ((hi - lo) * scale),
            bins_below: lo * n as f64 / (hi - lo),
            step: (hi - lo) * scale / n as f64,
            lo_scaled: lo * scale,
            inv_n: n.is_power_of_two().then(|| 1.0 / n as f64),
        }
    }
}

impl ShellAxis {
    /// Number of shells `N`.
    pub fn bins(&self) -> i32 {
        self.radii.len() as i32 - 1
    }
}
