//! The runs kernels' projections (`f64-runs`, `f32-runs`): a traversal built for
//! images.
//!
//! Each family's crossings have closed forms in a line's closest approach to the centre
//! and its direction; every line of an orthographic image has the same direction, whose
//! terms are the image's ([`view`]), and a pinhole camera's lines from an eye outside the
//! grid compute theirs as they go (a division per crossing of a fan, one per cone in
//! range). Each line's crossings are computed family by family as sorted runs
//! ([`line`]), then merged in lanes, each lane its own line, with the integrator's state
//! in the lanes ([`merge`]). No walker state is stepped: a visit costs the lookups of the
//! crossing families' next times, the entered bins' arithmetic, the field's lookup and the
//! integrator's arithmetic. Lines the closed forms cannot place to the
//! `f64` bound (near the centre, a fan's axis, tangent to a shell or a cone, along a fan
//! plane) are walked by the scalar walker.
//!
//! Built-in integrators only ([`Integrator::shape`]); pinhole cameras inside or on the
//! grid's outer sphere, other integrators and, for `f32` lanes, grids of more than
//! `2^24` voxels are rendered by the packet kernel of the same precision.

mod line;
mod merge;
mod view;

use super::builtin::ForShape;
use super::camera::PixelLines;
use super::integrate::{LaneIntegrator, Shape};
use super::{Tile, TileOutput, walk_line};
use crate::frame::{EVENT_TOLERANCE, TIME_RESOLUTION};
use crate::grid::SphericalGrid;
use crate::ray::WalkError;
use crate::simd::{Lanes, MAX_LANES, RegisterF32, RegisterF64};
use line::{Aim, Line, Runs, Start};
use std::ops::Range;
use view::View;

/// A pinhole camera's eye farther than this times `r_max` from the centre is outside the
/// grid: its lines' chords lie wholly ahead of it or wholly behind.
const EYE_OUTSIDE: f64 = 1.0 + 1e-9;

/// A pinhole camera's eye farther than this times `r_max` from the centre takes the
/// packets: its lines' times, counted from the eye, lose resolution against the grid (the
/// walkers decide where a chord falls below it, `WalkError::OutOfRange`).
const EYE_FAR: f64 = 1e6;

/// Largest voxel count whose field offsets `f32` lanes hold exactly.
const F32_OFFSETS: usize = 1 << 24;

/// A projection the runs kernels render: the image's shared terms, the integrator's
/// shape and the lanes' precision.
pub(super) struct Plan<'a> {
    view: View,
    /// Whether the lines share the view's direction or each has its own.
    aim: Aim,
    shape: Shape<'a>,
    double: bool,
    /// Whether each line serves its mirror image's pixel too ([`merge::merge`]'s
    /// `MIRROR`): a centred image of a grid that point inversion maps onto itself, an
    /// integrator that never stops.
    mirror: bool,
    /// Visits shorter than this (in the lines' time, world units) join the next.
    tol: f64,
}

impl<'a> Plan<'a> {
    /// The plan for `lines` over `grid` in `double` or single precision, or `None` where
    /// the runs kernels do not apply (a pinhole camera inside the grid, an integrator
    /// without a built-in shape, too many voxels for `f32` lanes).
    pub fn new(
        grid: &SphericalGrid,
        lines: &PixelLines,
        shape: Option<Shape<'a>>,
        double: bool,
    ) -> Option<Self> {
        // Orthographic lines share the view's terms; a pinhole camera's lines each have
        // their own, from an eye outside the grid (an eye inside or on the outer sphere:
        // the packets).
        let (d, aim, reach) = match (lines.parallel(), lines.eye()) {
            (Some(d), _) => (d, Aim::View, 2.0 * grid.r_max()),
            (None, Some(eye)) => {
                let distance = (eye - grid.center()).length();
                let r_max = grid.r_max();
                if !(distance > EYE_OUTSIDE * r_max && distance <= EYE_FAR * r_max) {
                    return None;
                }
                (lines.view(), Aim::FromEye, distance)
            }
            (None, None) => return None,
        };
        let shape = shape?;
        let voxels: usize = grid.shape().iter().product();
        if !double && voxels > F32_OFFSETS {
            return None;
        }
        let r_max = grid.r_max();
        // The walkers' event tolerance for these lines, `EVENT_TOLERANCE r_max +
        // TIME_RESOLUTION |t_closest|`, with `|t_closest|` taken as `2 r_max` for an
        // orthographic image and the eye's distance for a pinhole camera (within `4 eps
        // r_max` of every line's own: its closest approach lies between `sqrt(D^2 -
        // r_max^2)` and `D` from the eye); and in f32 lanes two of their ulps at the
        // grid's radius: the times are computed in f64, so rounding them to f32 keeps
        // their order, and crossings the f64 tolerance would join land at most an ulp
        // apart.
        let mut tol = EVENT_TOLERANCE * r_max + TIME_RESOLUTION * reach;
        if !double {
            tol = tol.max(2.0 * f32::EPSILON as f64 * r_max);
        }
        let view = View::new(grid, d);
        let stops = matches!(shape, Shape::Absorbing { stop_below, .. } if stop_below > 0.0);
        Some(Plan {
            mirror: view.symmetric() && lines.centred() && !stops,
            view,
            aim,
            shape,
            double,
            tol,
        })
    }

    /// The pixels of `tile` of a render of the pixels `window` (rows, columns), and
    /// those of other tiles that are mirror images of its lines.
    pub fn tile(
        &self,
        grid: &SphericalGrid,
        lines: &PixelLines,
        tile: &Tile,
        window: (&Range<usize>, &Range<usize>),
        out: &mut TileOutput,
    ) {
        self.shape.dispatch(TileRuns {
            plan: self,
            grid,
            lines,
            tile,
            window,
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
    window: (&'p Range<usize>, &'p Range<usize>),
    out: &'p mut TileOutput,
}

/// Where a pixel's value goes: a pixel of the tile, `(row, col)` within it, or of another
/// tile (an image index).
#[derive(Clone, Copy, Debug)]
enum Dest {
    Tile(usize, usize),
    Image(usize),
}

/// A line a tile renders: image pixel `(row, col)`'s, its value for `forward` and its
/// mirror image's for `mirror`.
#[derive(Clone, Copy, Debug)]
struct Job {
    row: usize,
    col: usize,
    forward: Option<Dest>,
    mirror: Option<Dest>,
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
    /// The lines the tile renders, in blocks 4 pixels wide (2 for four lanes), as many
    /// high as fill a packet of `width` lanes. With mirror images, a pixel's value comes
    /// from the line of whichever of it and its mirror pixel comes first in the image
    /// (row after row), whatever the window: a line also gives its mirror pixel's value
    /// where that lies in the window, and a pixel whose mirror pixel comes first takes it
    /// from that line here only where that pixel is outside the window.
    fn jobs(&self, width: usize) -> Vec<Job> {
        let tile = self.tile;
        let (rows, cols) = self.window;
        let (px, py) = self.lines.size();
        let in_window = |r: usize, c: usize| rows.contains(&r) && cols.contains(&c);
        let dest = |r: usize, c: usize| {
            let local = r.wrapping_sub(tile.row) < tile.h && c.wrapping_sub(tile.col) < tile.w;
            if local {
                Dest::Tile(r - tile.row, c - tile.col)
            } else {
                Dest::Image(r * px + c)
            }
        };
        let bw = if width == 4 { 2 } else { 4 };
        let bh = width / bw;
        let mut jobs = Vec::with_capacity(tile.w * tile.h);
        for r0 in (0..tile.h).step_by(bh) {
            for c0 in (0..tile.w).step_by(bw) {
                for r in r0..(r0 + bh).min(tile.h) {
                    for c in c0..(c0 + bw).min(tile.w) {
                        let (row, col) = (tile.row + r, tile.col + c);
                        let here = Some(Dest::Tile(r, c));
                        let (mrow, mcol) = (py - 1 - row, px - 1 - col);
                        let (q, m) = (row * px + col, mrow * px + mcol);
                        let job = if !self.plan.mirror || q == m {
                            Job {
                                row,
                                col,
                                forward: here,
                                mirror: None,
                            }
                        } else if q < m {
                            let mirror = in_window(mrow, mcol).then(|| dest(mrow, mcol));
                            Job {
                                row,
                                col,
                                forward: here,
                                mirror,
                            }
                        } else if in_window(mrow, mcol) {
                            continue; // the mirror pixel's line gives this one
                        } else {
                            Job {
                                row: mrow,
                                col: mcol,
                                forward: None,
                                mirror: here,
                            }
                        };
                        jobs.push(job);
                    }
                }
            }
        }
        jobs
    }

    /// Records `value` at `dest`.
    fn put(&mut self, dest: Dest, value: Result<f64, WalkError>) {
        match (dest, value) {
            (Dest::Tile(r, c), value) => self.tile.put(self.out, r, c, value),
            (Dest::Image(p), Ok(v)) => self.out.elsewhere.push((p, v)),
            (Dest::Image(p), Err(e)) => self.out.fail(p, e),
        }
    }

    /// Renders the tile's jobs in packets of `L::WIDTH` lines.
    fn render<L: Lanes, S: LaneIntegrator>(mut self, integrator: &S) {
        let jobs = self.jobs(L::WIDTH);
        let (plan, grid, lines) = (self.plan, self.grid, self.lines);
        let (px, py) = lines.size();
        let mut runs = Runs::<L::Scalar>::default();
        let families = plan.view.families();
        let mut starts = [Start::IDLE; MAX_LANES];
        let mut walk = [false; MAX_LANES];
        for packet in jobs.chunks(L::WIDTH) {
            runs.clear::<L>();
            for (lane, job) in packet.iter().enumerate() {
                let ray = lines.ray(job.row, job.col);
                (starts[lane], walk[lane]) = match line::build::<L>(
                    &plan.view,
                    plan.aim,
                    ray.origin,
                    ray.direction,
                    &mut runs,
                ) {
                    Line::Runs(start) => (start, false),
                    Line::Walk => (Start::IDLE, true),
                };
            }
            let n = packet.len();
            let (forward, mirrored) = if plan.mirror {
                merge::merge::<L, S, true>(integrator, &runs, &families, &starts[..n], plan.tol)
            } else {
                merge::merge::<L, S, false>(integrator, &runs, &families, &starts[..n], plan.tol)
            };
            for (lane, job) in packet.iter().enumerate() {
                if walk[lane] {
                    // Each pixel's own line, walked.
                    if let Some(dest) = job.forward {
                        self.put(dest, walk_line(grid, lines, integrator, job.row, job.col));
                    }
                    if let Some(dest) = job.mirror {
                        let (row, col) = (py - 1 - job.row, px - 1 - job.col);
                        self.put(dest, walk_line(grid, lines, integrator, row, col));
                    }
                    continue;
                }
                if let Some(dest) = job.forward {
                    self.put(dest, Ok(forward[lane]));
                }
                if let Some(dest) = job.mirror {
                    self.put(dest, Ok(mirrored[lane]));
                }
            }
        }
    }
}
