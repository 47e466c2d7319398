//! The runs kernels' projections (`f64-runs`, `f32-runs`): a traversal built for
//! orthographic images.
//!
//! Every line of an orthographic image has the same direction, so each family's
//! crossings have closed forms whose direction-dependent terms are the image's
//! ([`view`]): each line's crossings are computed family by family as sorted runs
//! ([`line`]), then merged in lanes, each lane its own line, with the integrator's state
//! in the lanes ([`merge`]). No walker state is stepped: a visit costs three table
//! lookups of next times, the entered bins' lookups where a family crosses, the field's
//! lookup and the integrator's arithmetic. Lines the closed forms cannot place to the
//! `f64` bound (near the centre, a fan's axis, tangent to a shell or a cone, along a fan
//! plane) are walked by the scalar walker.
//!
//! Built-in integrators only ([`Integrator::shape`]); pinhole cameras, other integrators
//! and, for `f32` lanes, grids of more than `2^24` voxels are rendered by the packet
//! kernel of the same precision.

mod line;
mod merge;
mod view;

use super::builtin::ForShape;
use super::camera::PixelLines;
use super::integrate::{LaneIntegrator, Shape};
use super::{Tile, TileOutput};
use crate::frame::{EVENT_TOLERANCE, TIME_RESOLUTION};
use crate::grid::SphericalGrid;
use crate::simd::{Lanes, MAX_LANES, RegisterF32, RegisterF64};
use line::{Line, Runs, Start};
use view::View;

/// Largest voxel count whose field offsets `f32` lanes hold exactly.
const F32_OFFSETS: usize = 1 << 24;

/// A projection the runs kernels render: the image's shared terms, the integrator's
/// shape and the lanes' precision.
pub(super) struct Plan<'a> {
    view: View,
    shape: Shape<'a>,
    double: bool,
    /// Visits shorter than this (in the lines' time, world units) join the next.
    tol: f64,
}

impl<'a> Plan<'a> {
    /// The plan for `lines` over `grid` in `double` or single precision, or `None` where
    /// the runs kernels do not apply (a pinhole camera, an integrator without a built-in
    /// shape, too many voxels for `f32` lanes).
    pub fn new(
        grid: &SphericalGrid,
        lines: &PixelLines,
        shape: Option<Shape<'a>>,
        double: bool,
    ) -> Option<Self> {
        let d = lines.parallel()?;
        let shape = shape?;
        let voxels: usize = grid.shape().iter().product();
        if !double && voxels > F32_OFFSETS {
            return None;
        }
        let r_max = grid.r_max();
        // The walkers' event tolerance for these lines (they start `2 r_max` before their
        // closest approach, SPEC section 6), and in f32 lanes 64 of their ulps.
        let mut tol = EVENT_TOLERANCE * r_max + TIME_RESOLUTION * 2.0 * r_max;
        if !double {
            tol = tol.max(64.0 * f32::EPSILON as f64 * r_max);
        }
        Some(Plan {
            view: View::new(grid, d),
            shape,
            double,
            tol,
        })
    }

    /// The pixels of `tile`.
    pub fn tile(
        &self,
        grid: &SphericalGrid,
        lines: &PixelLines,
        tile: &Tile,
        out: &mut TileOutput,
    ) {
        self.shape.dispatch(TileRuns {
            plan: self,
            grid,
            lines,
            tile,
            out,
        });
    }
}

/// One tile rendered by a plan, for the integrator of its shape.
struct TileRuns<'p, 'a> {
    plan: &'p Plan<'a>,
    grid: &'p SphericalGrid,
    lines: &'p PixelLines,
    tile: &'p Tile,
    out: &'p mut TileOutput,
}

impl ForShape for TileRuns<'_, '_> {
    type Output = ();
    fn run<S: LaneIntegrator>(self, integrator: &S) {
        if self.plan.double {
            self.render::<RegisterF64, S>(integrator)
        } else {
            self.render::<RegisterF32, S>(integrator)
        }
    }
}

impl TileRuns<'_, '_> {
    /// The tile's pixels in packets of `L::WIDTH` neighbours (blocks 4 pixels wide, 2 for
    /// four lanes, as the packet kernels take them).
    fn render<L: Lanes, S: LaneIntegrator>(self, integrator: &S) {
        let TileRuns {
            plan,
            grid,
            lines,
            tile,
            out,
        } = self;
        let bw = if L::WIDTH == 4 { 2 } else { 4 };
        let bh = L::WIDTH / bw;
        let mut runs = Runs::<L::Scalar>::default();
        let families = plan.view.families();
        let mut starts = [Start::default(); MAX_LANES];
        let mut at = [(0, 0); MAX_LANES];
        let mut walk = [false; MAX_LANES];
        for r0 in (0..tile.h).step_by(bh) {
            for c0 in (0..tile.w).step_by(bw) {
                runs.clear::<L>();
                let mut n = 0;
                for r in r0..(r0 + bh).min(tile.h) {
                    for c in c0..(c0 + bw).min(tile.w) {
                        let ray = lines.ray(tile.row + r, tile.col + c);
                        at[n] = (r, c);
                        match line::build::<L>(&plan.view, ray.origin, &mut runs) {
                            Line::Runs(start) => {
                                starts[n] = start;
                                walk[n] = false;
                            }
                            Line::Walk => {
                                starts[n] = Start::IDLE;
                                walk[n] = true;
                            }
                        }
                        n += 1;
                    }
                }
                let pixels =
                    merge::merge::<L, S>(integrator, &runs, &families, &starts[..n], plan.tol);
                for lane in 0..n {
                    let (r, c) = at[lane];
                    if walk[lane] {
                        tile.walk_pixel(grid, lines, integrator, r, c, out);
                    } else {
                        tile.put(out, r, c, Ok(pixels[lane]));
                    }
                }
            }
        }
    }
}
