//! Projections: an image of a field on the grid, one line per pixel, integrated inside the
//! walkers' loops (SPEC section 6).
//!
//! A projection walks its pixels in square tiles (neighbouring lines pass through
//! neighbouring voxels, so a tile's field values stay in cache), each tile in packets of
//! adjacent pixels for the packet kernels, tiles spread over threads. The integrator
//! takes each visit where the walker finishes it: in the scalar walker's visit callback,
//! in a packet's step for every lane at once (`LaneSink`); no visit is stored.

mod builtin;
mod camera;
mod integrate;
mod runs;

pub use builtin::{Builtin, BuiltinIntegrator, UnknownIntegrator};
pub use camera::{Camera, CameraParts, MisplacedPart};
pub use integrate::{
    EmissionAbsorption, Field, Integrator, Max, Mean, Min, Segment, Shape, Step, Sum, Value,
};

use crate::batch::{Batch, ForKernel, Kernel};
use crate::grid::SphericalGrid;
use crate::packet::{LaneSink, PacketStep, walk_packet};
use crate::ray::{Ray, WalkError};
use crate::simd::{Lanes, MAX_LANES};
use crate::voxel::Visit;
use camera::PixelLines;
use glam::DVec3;
use integrate::Strides;
use rayon::prelude::*;
use std::fmt;
use std::ops::Range;
use std::sync::atomic::{AtomicUsize, Ordering};

/// An image, row 0 at the top: `PY` rows of `PX` pixels.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    width: usize,
    height: usize,
    pixels: Vec<f64>,
}

impl Image {
    /// Columns, `PX`.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Rows, `PY`.
    pub fn height(&self) -> usize {
        self.height
    }

    /// The pixel in row `row` (0 at the top), column `col`.
    pub fn get(&self, row: usize, col: usize) -> f64 {
        self.pixels[row * self.width + col]
    }

    /// Every pixel, row after row (`[PY][PX]`, C order).
    pub fn pixels(&self) -> &[f64] {
        &self.pixels
    }

    /// The pixels, row after row.
    pub fn into_pixels(self) -> Vec<f64> {
        self.pixels
    }
}

/// Why a projection could not be made.
#[derive(Clone, Debug, PartialEq)]
pub enum ProjectError {
    /// The image has no pixels, or more than memory can index.
    Size {
        /// Columns asked for.
        px: usize,
        /// Rows asked for.
        py: usize,
    },
    /// A camera vector or point has a NaN or infinite coordinate.
    NonFiniteCamera,
    /// The view direction is zero (or too small to normalise).
    ZeroView,
    /// The up direction is parallel to the view (or zero).
    UpParallelToView,
    /// An orthographic extent is not positive and finite.
    Extent {
        /// Width asked for.
        width: f64,
        /// Height asked for.
        height: f64,
    },
    /// A pinhole camera's field of view is not in `(0, pi)`.
    FieldOfView(f64),
    /// A field does not have one value per voxel.
    FieldLength {
        /// Which of the integrator's fields.
        name: &'static str,
        /// The grid's shape `[n_radial, n_polar, n_azimuthal]`.
        shape: [usize; 3],
        /// The field's length.
        len: usize,
    },
    /// A field holds NaN or an infinity.
    NonFiniteValue {
        /// Which of the integrator's fields.
        name: &'static str,
        /// The first such value's offset ([`Segment::offset`]).
        offset: usize,
    },
    /// A field that must not be negative (absorption) is.
    NegativeValue {
        /// Which of the integrator's fields.
        name: &'static str,
        /// The first such value's offset.
        offset: usize,
    },
    /// An emission-absorption transmittance cutoff
    /// ([`EmissionAbsorption::stop_below`](crate::EmissionAbsorption)) is not in `[0, 1]`.
    StopBelow(f64),
    /// Emission-absorption chosen by name ([`Builtin`]) without an absorption field.
    MissingAbsorption,
    /// An option given to a built-in integrator ([`Builtin`]) that does not take it.
    NotFor {
        /// The option: `absorption` or `stop_below`.
        option: &'static str,
        /// The integrator's name.
        integrator: &'static str,
    },
    /// A window ([`Projection::window`]) is empty or reaches past the image.
    Window {
        /// The window's rows.
        rows: Range<usize>,
        /// Its columns.
        cols: Range<usize>,
        /// The image's width.
        px: usize,
        /// Its height.
        py: usize,
    },
    /// The walk of a pixel's line failed (the camera is too far from the grid to resolve
    /// it, SPEC section 3).
    Walk {
        /// The first such pixel, `(row, col)`.
        pixel: (usize, usize),
        /// Why.
        error: WalkError,
    },
}

impl fmt::Display for ProjectError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ProjectError::Size { px, py } => {
                write!(f, "image size {px}x{py} has no pixels or too many")
            }
            ProjectError::NonFiniteCamera => write!(f, "camera vectors and points must be finite"),
            ProjectError::ZeroView => write!(f, "view direction must be non-zero"),
            ProjectError::UpParallelToView => {
                write!(f, "up direction must not be parallel to the view")
            }
            ProjectError::Extent { width, height } => {
                write!(f, "extent {width},{height} must be positive and finite")
            }
            ProjectError::FieldOfView(fov) => {
                write!(
                    f,
                    "field of view {fov} rad must lie strictly between 0 and pi"
                )
            }
            ProjectError::FieldLength { name, shape, len } => write!(
                f,
                "{name} has {len} values, the grid {}x{}x{} = {} voxels",
                shape[0],
                shape[1],
                shape[2],
                shape.iter().product::<usize>()
            ),
            ProjectError::NonFiniteValue { name, offset } => {
                write!(f, "{name} value at offset {offset} is not finite")
            }
            ProjectError::NegativeValue { name, offset } => {
                write!(f, "{name} value at offset {offset} is negative")
            }
            ProjectError::StopBelow(t) => {
                write!(f, "transmittance cutoff {t} must lie in [0, 1]")
            }
            ProjectError::MissingAbsorption => {
                write!(f, "emission-absorption needs an absorption field")
            }
            ProjectError::NotFor { option, integrator } => {
                write!(
                    f,
                    "{option} is only for emission-absorption, not {integrator}"
                )
            }
            ProjectError::Window { rows, cols, px, py } => write!(
                f,
                "window rows {rows:?}, columns {cols:?} must be non-empty and within the \
                 {px}x{py} image"
            ),
            ProjectError::Walk { pixel, error } => {
                write!(f, "pixel ({}, {}): {error}", pixel.0, pixel.1)
            }
        }
    }
}

impl std::error::Error for ProjectError {}

/// A configured projection: a camera over a grid, a kernel and a thread count; render it
/// with an [`Integrator`].
///
/// ```
/// use spherical_traversal::{Camera, Convention, Edges, Kernel, SphericalGrid, Sum};
/// use glam::DVec3;
///
/// let grid = SphericalGrid::builder(Convention::Physics)
///     .radial(Edges::uniform(0.0, 1.0, 16))
///     .build()?;
/// let density = vec![1.0f32; 16]; // one value per shell
/// let image = grid
///     .projection(Camera::orthographic(DVec3::new(1.0, 2.0, 3.0)).size(64, 64))
///     .kernel(Kernel::F64x4)
///     .render(&Sum(&density))?;
/// // The centre pixel's line passes close to the centre: a column of about 2.
/// assert!((image.get(32, 32) - 2.0).abs() < 1e-3);
/// assert_eq!(image.get(0, 0), 0.0); // the corner's line misses the sphere
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug)]
pub struct Projection<'g> {
    batch: Batch<'g>,
    camera: Camera,
    /// The pixels to render, `(rows, columns)`; the whole image when `None`.
    window: Option<(Range<usize>, Range<usize>)>,
}

impl SphericalGrid {
    /// A projection of this grid through `camera` (kernel [`Kernel::Auto`], all of
    /// rayon's threads).
    pub fn projection(&self, camera: Camera) -> Projection<'_> {
        Projection {
            batch: self.batch(),
            camera,
            window: None,
        }
    }
}

/// Pixels per side of a tile: a tile is one piece of work for a thread.
const TILE: usize = 16;

/// One tile's render: its pixel values (row after row within the tile), its first failed
/// pixel (an image index), and pixels of other tiles it rendered too (image index and
/// value: the runs kernels' mirror images of its lines).
struct TileOutput {
    values: Vec<f64>,
    failed: Option<(usize, WalkError)>,
    elsewhere: Vec<(usize, f64)>,
}

impl TileOutput {
    /// The output of `tile` before any pixel is rendered.
    fn new(tile: &Tile) -> Self {
        TileOutput {
            values: vec![0.0; tile.w * tile.h],
            failed: None,
            elsewhere: Vec::new(),
        }
    }

    /// Records that image pixel `p` failed, if it is the first.
    fn fail(&mut self, p: usize, error: WalkError) {
        if self.failed.as_ref().is_none_or(|(q, _)| p < *q) {
            self.failed = Some((p, error));
        }
    }
}

/// The tiles' spans along one axis of `range`: the image's tiles (from pixel 0 in steps of
/// [`TILE`]) cut to `range`.
fn spans(range: &Range<usize>) -> impl Iterator<Item = Range<usize>> + '_ {
    (range.start / TILE..range.end.div_ceil(TILE))
        .map(|t| (t * TILE).max(range.start)..((t + 1) * TILE).min(range.end))
}

impl Projection<'_> {
    /// Chooses the kernel (default [`Kernel::Auto`]: [`Kernel::F64Runs`] for a built-in
    /// integrator through an orthographic camera or a pinhole camera outside the grid,
    /// else the batches' `auto`): the
    /// scalar walker and the `f64` packet kernels give its image bit for bit, `f64-runs`
    /// within `1e-12` of the largest pixel, the `f32` kernels within their documented
    /// error.
    pub fn kernel(mut self, kernel: Kernel) -> Self {
        self.batch = self.batch.kernel(kernel);
        self
    }

    /// Number of threads, as for [`Batch::threads`].
    pub fn threads(mut self, threads: usize) -> Self {
        self.batch = self.batch.threads(threads);
        self
    }

    /// Renders only the pixels of `rows` x `cols` of the camera's image, into an image of
    /// that size: each pixel's line is the whole image's, so windows that tile the image
    /// put together give its render bit for bit (with every kernel where their edges are
    /// multiples of 16 pixels, with the `f64` kernels anywhere). For splitting an image
    /// across machines.
    pub fn window(mut self, rows: Range<usize>, cols: Range<usize>) -> Self {
        self.window = Some((rows, cols));
        self
    }

    /// Renders the image: one pixel per line of the camera, each the `integrator`'s value
    /// over the line's visits.
    pub fn render<I: Integrator>(&self, integrator: &I) -> Result<Image, ProjectError> {
        self.render_with_progress(integrator, |_, _| {})
    }

    /// Renders a built-in integrator chosen at run time ([`Builtin::over`]): its typed
    /// integrator's image bit for bit, through walkers' loops compiled in this crate (a
    /// caller offering every built-in compiles none of its own).
    pub fn render_builtin(
        &self,
        integrator: &BuiltinIntegrator<'_>,
    ) -> Result<Image, ProjectError> {
        integrator.render_in(self, &|_, _| {})
    }

    /// [`Projection::render_builtin`] with [`Projection::render_with_progress`]'s
    /// `progress`.
    pub fn render_builtin_with_progress(
        &self,
        integrator: &BuiltinIntegrator<'_>,
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<Image, ProjectError> {
        integrator.render_in(self, progress)
    }

    /// [`Projection::render`], calling `progress(done, total)` from the rendering threads
    /// each time one more of the image's `total` tiles (16 x 16 pixels) is done.
    pub fn render_with_progress<I: Integrator>(
        &self,
        integrator: &I,
        progress: impl Fn(usize, usize) + Sync,
    ) -> Result<Image, ProjectError> {
        let grid = self.batch.grid();
        integrator.check(grid)?;
        let lines = self.camera.lines(grid)?;
        let (px, py) = lines.size();
        let (rows, cols) = self.window.clone().unwrap_or((0..py, 0..px));
        if rows.is_empty() || cols.is_empty() || rows.end > py || cols.end > px {
            return Err(ProjectError::Window { rows, cols, px, py });
        }
        let tiles: Vec<Tile> = spans(&rows)
            .flat_map(|r| {
                spans(&cols).map(move |c| Tile {
                    row: r.start,
                    col: c.start,
                    w: c.len(),
                    h: r.len(),
                    px,
                })
            })
            .collect();
        // `auto` renders the built-in integrators with the f64 runs where they apply.
        let kernel = match self.batch.chosen_kernel() {
            Kernel::Auto => Kernel::F64Runs,
            _ => self.batch.resolved_kernel(),
        };
        let runs = match kernel {
            Kernel::F64Runs | Kernel::F32Runs => {
                runs::Plan::new(grid, &lines, integrator.shape(), kernel == Kernel::F64Runs)
            }
            _ => None,
        };
        let done = AtomicUsize::new(0);
        let render = |tile: &Tile| {
            let out = match &runs {
                Some(plan) => {
                    let mut out = TileOutput::new(tile);
                    plan.tile(grid, &lines, tile, (&rows, &cols), &mut out);
                    out
                }
                None => self.tile(&lines, integrator, tile),
            };
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, tiles.len());
            out
        };
        let parts: Vec<TileOutput> = if self.batch.is_parallel() {
            self.batch.run(|| tiles.par_iter().map(render).collect())
        } else {
            tiles.iter().map(render).collect()
        };
        let (width, height) = (cols.len(), rows.len());
        let mut pixels = vec![0.0; width * height];
        let mut failed: Option<(usize, WalkError)> = None;
        // Each tile's own pixels, then those it rendered for other tiles (which leave
        // them out).
        for (tile, part) in tiles.iter().zip(&parts) {
            for (k, chunk) in part.values.chunks(tile.w).enumerate() {
                let at = (tile.row - rows.start + k) * width + tile.col - cols.start;
                pixels[at..at + tile.w].copy_from_slice(chunk);
            }
        }
        for part in parts {
            for (p, value) in part.elsewhere {
                let (row, col) = (p / px, p % px);
                pixels[(row - rows.start) * width + col - cols.start] = value;
            }
            if let Some((p, e)) = part.failed
                && failed.as_ref().is_none_or(|(q, _)| p < *q)
            {
                failed = Some((p, e));
            }
        }
        if let Some((p, error)) = failed {
            return Err(ProjectError::Walk {
                pixel: (p / px, p % px),
                error,
            });
        }
        Ok(Image {
            width,
            height,
            pixels,
        })
    }

    /// The pixels of `tile`.
    fn tile<I: Integrator>(&self, lines: &PixelLines, integrator: &I, tile: &Tile) -> TileOutput {
        let grid = self.batch.grid();
        let mut out = TileOutput::new(tile);
        /// One tile of a projection, walked with the batch's kernel.
        struct TileWalk<'a, I> {
            tile: &'a Tile,
            grid: &'a SphericalGrid,
            lines: &'a PixelLines,
            integrator: &'a I,
            out: &'a mut TileOutput,
        }
        impl<I: Integrator> ForKernel for TileWalk<'_, I> {
            type Output = ();
            fn scalar(self) {
                self.tile
                    .scalar(self.grid, self.lines, self.integrator, self.out)
            }
            fn packets<L: Lanes>(self) {
                self.tile
                    .packets::<L, I>(self.grid, self.lines, self.integrator, self.out)
            }
        }
        self.batch.resolved_kernel().dispatch(TileWalk {
            tile,
            grid,
            lines,
            integrator,
            out: &mut out,
        });
        out
    }
}

/// Where a tile lies in the image: `h` rows of `w` pixels from `(row, col)`.
struct Tile {
    row: usize,
    col: usize,
    w: usize,
    h: usize,
    /// The image's width.
    px: usize,
}

impl Tile {
    /// Records pixel `(r, c)` of the tile: its value, or its error if it is the tile's
    /// first.
    fn put(&self, out: &mut TileOutput, r: usize, c: usize, value: Result<f64, WalkError>) {
        match value {
            Ok(v) => out.values[r * self.w + c] = v,
            Err(e) => out.fail((self.row + r) * self.px + self.col + c, e),
        }
    }

    /// The tile's pixels one by one, with the scalar walker.
    fn scalar<I: Integrator>(
        &self,
        grid: &SphericalGrid,
        lines: &PixelLines,
        integrator: &I,
        out: &mut TileOutput,
    ) {
        for r in 0..self.h {
            for c in 0..self.w {
                self.walk_pixel(grid, lines, integrator, r, c, out);
            }
        }
    }

    /// Pixel `(r, c)` of the tile, with the scalar walker.
    fn walk_pixel<I: Integrator>(
        &self,
        grid: &SphericalGrid,
        lines: &PixelLines,
        integrator: &I,
        r: usize,
        c: usize,
        out: &mut TileOutput,
    ) {
        let value = walk_line(grid, lines, integrator, self.row + r, self.col + c);
        self.put(out, r, c, value);
    }
    /// The tile's pixels in packets of `L::WIDTH` neighbours: blocks 4 pixels wide (2 for
    /// four lanes), as many rows high as fill the packet.
    fn packets<L: Lanes, I: Integrator>(
        &self,
        grid: &SphericalGrid,
        lines: &PixelLines,
        integrator: &I,
        out: &mut TileOutput,
    ) {
        let bw = if L::WIDTH == 4 { 2 } else { 4 };
        let bh = L::WIDTH / bw;
        let mut sink = Fused {
            integrator,
            states: [integrator.start(); MAX_LANES],
            strides: Strides::of(grid),
            stops: integrator.stops(),
        };
        let mut rays = [Ray::new(DVec3::ZERO, DVec3::X); MAX_LANES];
        let mut at = [(0, 0); MAX_LANES];
        let mut status = [Ok(()); MAX_LANES];
        for r0 in (0..self.h).step_by(bh) {
            for c0 in (0..self.w).step_by(bw) {
                let mut n = 0;
                for r in r0..(r0 + bh).min(self.h) {
                    for c in c0..(c0 + bw).min(self.w) {
                        rays[n] = lines.ray(self.row + r, self.col + c);
                        at[n] = (r, c);
                        n += 1;
                    }
                }
                walk_packet::<L, _>(grid, &rays[..n], &mut status, &mut sink);
                for lane in 0..n {
                    let value = status[lane].map(|()| integrator.finish(&sink.states[lane]));
                    self.put(out, at[lane].0, at[lane].1, value);
                }
            }
        }
    }
}

/// The value of image pixel `(row, col)`, with the scalar walker.
fn walk_line<I: Integrator>(
    grid: &SphericalGrid,
    lines: &PixelLines,
    integrator: &I,
    row: usize,
    col: usize,
) -> Result<f64, WalkError> {
    let strides = Strides::of(grid);
    let mut state = integrator.start();
    let ray = lines.ray(row, col);
    let walked = if integrator.stops() {
        grid.walk_while(&ray, |v| {
            integrator.visit(&mut state, &strides.segment(&v));
            !integrator.done(&state)
        })
    } else {
        grid.walk(&ray, |v| integrator.visit(&mut state, &strides.segment(&v)))
    };
    walked.map(|()| integrator.finish(&state))
}

/// A packet's lanes integrated where the walker finishes each visit.
struct Fused<'i, I: Integrator> {
    integrator: &'i I,
    states: [I::State; MAX_LANES],
    strides: Strides,
    /// Whether lines may stop early ([`Integrator::stops`]).
    stops: bool,
}

impl<I: Integrator> LaneSink for Fused<'_, I> {
    #[inline(always)]
    fn clear(&mut self) {
        self.states = [self.integrator.start(); MAX_LANES];
    }

    #[inline(always)]
    fn push(&mut self, lane: usize, visit: Visit) {
        let segment = self.strides.segment(&visit);
        self.integrator.visit(&mut self.states[lane], &segment);
    }

    #[inline(always)]
    fn put_step(&mut self, step: &PacketStep<'_>) {
        let step = Step {
            lanes: *step,
            strides: self.strides,
        };
        self.integrator.visit_step(&mut self.states, &step);
    }

    #[inline(always)]
    fn stops(&self) -> bool {
        self.stops
    }

    #[inline(always)]
    fn done(&self, lane: usize) -> bool {
        self.integrator.done(&self.states[lane])
    }

    fn count(&self, _lane: usize) -> usize {
        0
    }

    fn join_at(&mut self, _lane: usize, _k: usize) -> bool {
        false
    }
}
