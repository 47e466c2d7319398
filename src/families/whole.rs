//! An angular axis of one bin over its whole range: a full circle of fans with one bin, or
//! cones from `theta = 0` to `pi`. Such an axis has no boundary a line can cross (its one
//! fan edge changes no bin, the poles are lines), so its family reduces to "always bin 0,
//! never a crossing". The walkers take [`Whole`] in its place, which leaves out its set-up
//! (classifying each ray's start) and its part of every step: a spherically symmetric
//! model walks its shells only, an axisymmetric one its shells and polar edges.
//!
//! The general families report no crossing on such an axis either (fans skip edges that
//! change no bin, cones never cross the poles, and neither jumps from a bin to itself), so
//! the walks are the same, bit for bit (`tests/all/scenes.rs`).

use super::{Family, LaneFamily};
use crate::simd::Lanes;

/// The state of an axis with one bin over its whole range: bin 0, no crossings.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Whole;

impl Family for Whole {
    #[inline(always)]
    fn next(&self) -> f64 {
        f64::INFINITY
    }

    #[inline(always)]
    fn advance(&mut self) {}

    #[inline(always)]
    fn bin(&self) -> i32 {
        0
    }

    #[inline(always)]
    fn bins(&self) -> i32 {
        1
    }

    fn refresh(&mut self) {}

    #[inline(always)]
    fn settle(&mut self, _lim: f64, _steps: &mut usize) {}
}

impl<L: Lanes> LaneFamily<L> for Whole {
    type Scalar = Whole;

    fn lane(&self, _i: usize) -> Whole {
        Whole
    }

    #[inline(always)]
    fn next(&self) -> L {
        L::splat(f64::INFINITY)
    }

    #[inline(always)]
    fn advance(&mut self, _mask: L, _bits: u32) {}

    #[inline(always)]
    fn bins(&self) -> L {
        L::splat(0.0)
    }

    #[inline(always)]
    fn count(&self) -> f64 {
        1.0
    }

    fn always_inside(&self) -> bool {
        true
    }

    #[inline(always)]
    fn settle(&mut self, _lim: L, _active: L) -> usize {
        0
    }
}
