//! Sources of rays for a batch: slices of [`Ray`] or structure-of-arrays slices.

use crate::ray::Ray;
use glam::DVec3;
use std::fmt;

/// A source of rays: a slice of [`Ray`] or structure-of-arrays slices ([`RaysSoa`]).
pub trait Rays: Sync {
    /// Number of rays.
    fn len(&self) -> usize;
    /// Whether there are no rays.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Ray `i`.
    fn ray(&self, i: usize) -> Ray;
}

impl Rays for [Ray] {
    fn len(&self) -> usize {
        <[Ray]>::len(self)
    }
    fn ray(&self, i: usize) -> Ray {
        self[i]
    }
}

/// Rays as structure-of-arrays slices, one slice per component, all of one length.
#[derive(Clone, Copy, Debug)]
pub struct RaysSoa<'a> {
    ox: &'a [f64],
    oy: &'a [f64],
    oz: &'a [f64],
    dx: &'a [f64],
    dy: &'a [f64],
    dz: &'a [f64],
    t_begin: &'a [f64],
    t_end: &'a [f64],
}

/// The slices of a [`RaysSoa`] differ in length.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LengthMismatch {
    /// Length of the first slice (`ox`).
    pub expected: usize,
    /// Position of the first slice of another length (0 = `ox`, ..., 7 = `t_end`).
    pub slice: usize,
    /// Its length.
    pub found: usize,
}

impl fmt::Display for LengthMismatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        const NAMES: [&str; 8] = ["ox", "oy", "oz", "dx", "dy", "dz", "t_begin", "t_end"];
        write!(
            f,
            "ray slice {} has {} elements, ox has {}",
            NAMES[self.slice], self.found, self.expected
        )
    }
}

impl std::error::Error for LengthMismatch {}

impl<'a> RaysSoa<'a> {
    /// Rays from component slices; all must have the same length.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        ox: &'a [f64],
        oy: &'a [f64],
        oz: &'a [f64],
        dx: &'a [f64],
        dy: &'a [f64],
        dz: &'a [f64],
        t_begin: &'a [f64],
        t_end: &'a [f64],
    ) -> Result<Self, LengthMismatch> {
        let lens = [
            ox.len(),
            oy.len(),
            oz.len(),
            dx.len(),
            dy.len(),
            dz.len(),
            t_begin.len(),
            t_end.len(),
        ];
        if let Some(slice) = lens.iter().position(|&l| l != lens[0]) {
            return Err(LengthMismatch {
                expected: lens[0],
                slice,
                found: lens[slice],
            });
        }
        Ok(RaysSoa {
            ox,
            oy,
            oz,
            dx,
            dy,
            dz,
            t_begin,
            t_end,
        })
    }
}

impl Rays for RaysSoa<'_> {
    fn len(&self) -> usize {
        self.ox.len()
    }
    fn ray(&self, i: usize) -> Ray {
        Ray::with_range(
            DVec3::new(self.ox[i], self.oy[i], self.oz[i]),
            DVec3::new(self.dx[i], self.dy[i], self.dz[i]),
            self.t_begin[i],
            self.t_end[i],
        )
    }
}
