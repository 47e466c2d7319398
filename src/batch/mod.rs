//! Many rays at once, for host renderers: flat inputs, CSR output, per-ray callbacks and a
//! streaming sampler, multi-threaded with rayon (see [`Batch`]).

mod kernel;
// Huge-page advice for result arrays; the reason for its `unsafe` is in the module.
mod pages;
mod rays;

pub(crate) use kernel::ForKernel;
pub use kernel::{Kernel, UnknownKernel};
pub use rays::{LengthMismatch, Rays, RaysSoa};

use crate::grid::SphericalGrid;
use crate::packet::{LaneVisits, walk_packet};
use crate::ray::{Ray, WalkError};
use crate::simd::{Lanes, MAX_LANES};
use crate::voxel::{Visit, VoxelIndex};
use glam::DVec3;
use rayon::prelude::*;
use std::cell::RefCell;

/// Visits of many rays in compressed sparse rows: the visits of ray `i` are
/// `visits[offsets[i]..offsets[i + 1]]`. A ray that fails has no visits and an entry in
/// `errors`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Csr {
    /// `rays + 1` offsets into `visits`, starting at 0.
    pub offsets: Vec<usize>,
    /// All visits, ray after ray.
    pub visits: Vec<Visit>,
    /// `(ray, error)` for every invalid ray, in ray order.
    pub errors: Vec<(usize, WalkError)>,
}

impl Csr {
    /// The visits of ray `i`.
    pub fn visits_of(&self, i: usize) -> &[Visit] {
        &self.visits[self.offsets[i]..self.offsets[i + 1]]
    }
}

/// Rays per chunk: enough to amortise scheduling, small enough to balance two cores even
/// on a few thousand rays.
const DEFAULT_CHUNK: usize = 256;

/// A configured batch walk: many rays at once, on all cores.
///
/// Rays are split into fixed chunks of consecutive rays; threads take chunks as they free
/// up, so uneven rays do not leave a thread idle. Every ray is walked by exactly the same
/// code whatever the thread count, so the CSR output and every callback's arguments are
/// bit for bit the same for 1 thread or many; only the order in which rays reach a
/// callback, and which accumulator of [`Batch::sample`] they land in, depend on scheduling.
///
/// Each thread keeps its scratch buffers (one packet's visits, or one ray's for the scalar
/// walker) from batch to batch: a few hundred kilobytes per thread for the seed benchmark.
///
/// ```
/// use spherical_traversal::{Convention, Edges, Ray, SphericalGrid};
/// use glam::DVec3;
///
/// let grid = SphericalGrid::builder(Convention::Seed)
///     .radial(Edges::uniform(0.0, 1.0, 8))
///     .build()?;
/// let rays: Vec<Ray> = (0..100)
///     .map(|i| Ray::new(DVec3::new(-2.0, i as f64 / 100.0 - 0.5, 0.1), DVec3::X))
///     .collect();
/// let csr = grid.batch().threads(2).walk_csr(&rays[..]);
/// assert_eq!(csr.offsets.len(), rays.len() + 1);
/// let first = csr.visits_of(0); // visits of ray 0
/// assert_eq!(first, &grid.walk_vec(&rays[0])?[..]);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Copy, Debug)]
pub struct Batch<'g> {
    grid: &'g SphericalGrid,
    kernel: Kernel,
    threads: usize,
    chunk: usize,
}

impl SphericalGrid {
    /// A batch walk over this grid (scalar-or-best kernel, all of rayon's threads).
    pub fn batch(&self) -> Batch<'_> {
        Batch {
            grid: self,
            kernel: Kernel::Auto,
            threads: 0,
            chunk: DEFAULT_CHUNK,
        }
    }
}

impl<'g> Batch<'g> {
    /// Chooses the kernel (default [`Kernel::Auto`]).
    pub fn kernel(mut self, kernel: Kernel) -> Self {
        self.kernel = kernel;
        self
    }

    /// Number of threads: 1 walks on the calling thread, 0 (the default) uses rayon's
    /// global pool (as does its own size), any other number a pool of that size built for
    /// the call (which costs a little: prefer 0 for repeated calls).
    pub fn threads(mut self, threads: usize) -> Self {
        self.threads = threads;
        self
    }

    /// Rays per scheduling chunk (default 256; at least 1).
    pub fn chunk(mut self, rays: usize) -> Self {
        self.chunk = rays.max(1);
        self
    }

    /// The grid walked.
    pub(crate) fn grid(&self) -> &'g SphericalGrid {
        self.grid
    }

    /// The kernel as chosen ([`Kernel::Auto`] included).
    pub(crate) fn chosen_kernel(&self) -> Kernel {
        self.kernel
    }

    /// The concrete kernel the batch runs ([`Kernel::resolve`]).
    pub(crate) fn resolved_kernel(&self) -> Kernel {
        self.kernel.resolve()
    }

    /// Runs `job` with the configured parallelism.
    pub(crate) fn run<R: Send>(&self, job: impl FnOnce() -> R + Send) -> R {
        match self.threads {
            0 | 1 => job(),
            n if n == rayon::current_num_threads() => job(),
            n => match rayon::ThreadPoolBuilder::new().num_threads(n).build() {
                Ok(pool) => pool.install(job),
                Err(_) => job(), // no threads to be had: walk on this one
            },
        }
    }

    /// Whether the batch spreads its work over threads.
    pub(crate) fn is_parallel(&self) -> bool {
        self.threads != 1
    }

    /// Walks rays `range` with the chosen kernel and hands each ray's visits (or its
    /// error) to `sink.ray`, in ray order, using the thread's scratch space.
    fn walk_range(
        &self,
        rays: &(impl Rays + ?Sized),
        range: std::ops::Range<usize>,
        sink: &mut impl Sink,
    ) {
        with_scratch(|out| self.walk_range_in(rays, range, out, sink));
    }

    /// [`Batch::walk_range`] with the scratch space `out`.
    fn walk_range_in(
        &self,
        rays: &(impl Rays + ?Sized),
        range: std::ops::Range<usize>,
        out: &mut Scratch,
        sink: &mut impl Sink,
    ) {
        /// One range of rays of a batch, walked with the batch's kernel.
        struct WalkRange<'a, R: ?Sized, S> {
            batch: &'a Batch<'a>,
            rays: &'a R,
            range: std::ops::Range<usize>,
            out: &'a mut Scratch,
            sink: &'a mut S,
        }
        impl<R: Rays + ?Sized, S: Sink> ForKernel for WalkRange<'_, R, S> {
            type Output = ();
            fn scalar(self) {
                let buf = &mut self.out.scalar;
                for i in self.range {
                    buf.clear();
                    let r = self.batch.grid.walk(&self.rays.ray(i), |v| buf.push(v));
                    self.sink.ray(i, r.map(|()| &buf[..]));
                }
            }
            fn packets<L: Lanes>(self) {
                let out = &mut self.out.lanes;
                self.batch
                    .walk_packets::<L>(self.rays, self.range, out, self.sink);
            }
        }
        self.resolved_kernel().dispatch(WalkRange {
            batch: self,
            rays,
            range,
            out,
            sink,
        });
    }

    fn walk_packets<L: Lanes>(
        &self,
        rays: &(impl Rays + ?Sized),
        range: std::ops::Range<usize>,
        out: &mut LaneVisits,
        sink: &mut impl Sink,
    ) {
        let mut packet = [Ray::new(DVec3::ZERO, DVec3::X); MAX_LANES];
        let mut status = [Ok(()); MAX_LANES];
        let mut base = range.start;
        while base < range.end {
            let n = (range.end - base).min(L::WIDTH);
            for (lane, slot) in packet[..n].iter_mut().enumerate() {
                *slot = rays.ray(base + lane);
            }
            walk_packet::<L, _>(self.grid, &packet[..n], &mut status, out);
            for (lane, st) in status[..n].iter().enumerate() {
                sink.ray(base + lane, st.map(|()| out.lane(lane)));
            }
            base += n;
        }
    }

    /// Walks every ray and returns the visits in CSR form ([`Batch::walk_csr_into`] into a
    /// new [`Csr`]).
    pub fn walk_csr(&self, rays: &(impl Rays + ?Sized)) -> Csr {
        let mut out = Csr::default();
        self.walk_csr_into(rays, &mut out);
        out
    }

    /// Walks every ray into `out` in CSR form, replacing what it held and reusing its
    /// arrays' memory where they are large enough (a host walking batch after batch keeps
    /// one `Csr`: fresh memory costs the system a page fault and the zeroing of every page
    /// it hands over, for large batches as much as the walk).
    ///
    /// In two passes over the rays: the first counts each ray's visits, the second walks
    /// them again and writes each chunk's visits straight into its stretch of the one
    /// visit array, in parallel. Walking twice costs less than holding the visits
    /// elsewhere first: buffers of their own per chunk, then copied, doubled the fresh
    /// memory a batch touches. A fresh visit array asks the system for huge pages.
    pub fn walk_csr_into(&self, rays: &(impl Rays + ?Sized), out: &mut Csr) {
        let n = rays.len();
        let starts: Vec<usize> = (0..n).step_by(self.chunk).collect();
        let range = |start: usize| start..(start + self.chunk).min(n);
        let count = |start: usize| {
            let mut sink = CountSink(Vec::with_capacity(range(start).len()), Vec::new());
            self.walk_range(rays, range(start), &mut sink);
            sink
        };
        let counted: Vec<CountSink> = if self.is_parallel() {
            self.run(|| starts.par_iter().map(|&s| count(s)).collect())
        } else {
            starts.iter().map(|&s| count(s)).collect()
        };
        let Csr {
            offsets,
            visits,
            errors,
        } = out;
        offsets.clear();
        offsets.reserve(n + 1);
        offsets.push(0);
        errors.clear();
        for CountSink(counts, chunk_errors) in &counted {
            for &c in counts {
                let last = *offsets.last().unwrap_or(&0);
                offsets.push(last + c);
            }
            errors.extend_from_slice(chunk_errors);
        }
        let total = offsets[n];
        if visits.len() >= total {
            // Every kept entry is written again below.
            visits.truncate(total);
        } else if visits.capacity() >= total {
            visits.resize(total, bytemuck::Zeroable::zeroed());
        } else {
            // Allocated zeroed: the system hands over fresh pages zeroed, so the array is
            // written once, by the walks.
            *visits = bytemuck::zeroed_vec(total);
            pages::prefer_huge_pages(visits);
        }
        let mut places = Vec::with_capacity(starts.len());
        let mut rest = &mut visits[..];
        for &start in &starts {
            let r = range(start);
            let (place, after) = rest.split_at_mut(offsets[r.end] - offsets[r.start]);
            places.push((start, place));
            rest = after;
        }
        let write = |(start, place): (usize, &mut [Visit])| {
            let mut sink = PlaceSink(place);
            self.walk_range(rays, range(start), &mut sink);
        };
        if self.is_parallel() {
            self.run(|| places.into_par_iter().for_each(write));
        } else {
            places.into_iter().for_each(write);
        }
    }

    /// Walks every ray and calls `per_ray(i, visits)` with ray `i`'s visits (or its error),
    /// from whichever thread walked it, in no particular order across rays.
    pub fn for_each_ray<F>(&self, rays: &(impl Rays + ?Sized), per_ray: F)
    where
        F: Fn(usize, Result<&[Visit], WalkError>) + Sync,
    {
        let n = rays.len();
        let chunk = |start: usize| {
            let mut sink = RaySink(&per_ray);
            self.walk_range(rays, start..(start + self.chunk).min(n), &mut sink);
        };
        let starts: Vec<usize> = (0..n).step_by(self.chunk).collect();
        if self.is_parallel() {
            self.run(|| starts.par_iter().for_each(|&s| chunk(s)));
        } else {
            starts.iter().for_each(|&s| chunk(s));
        }
    }

    /// The yt-style sampler: streams every visit into `cell(acc, ray, voxel, t_enter,
    /// t_exit)` without storing the batch's visits (at most one packet's are held at a
    /// time, per worker), with one accumulator per worker made by `init`.
    /// Returns the accumulators (at least one) for the caller to combine, and the errors of
    /// invalid rays in ray order. A ray's visits all reach the same accumulator, in order.
    pub fn sample<A, I, C>(
        &self,
        rays: &(impl Rays + ?Sized),
        init: I,
        cell: C,
    ) -> (Vec<A>, Vec<(usize, WalkError)>)
    where
        A: Send,
        I: Fn() -> A + Sync,
        C: Fn(&mut A, usize, VoxelIndex, f64, f64) + Sync,
    {
        let n = rays.len();
        let chunk = |mut state: SampleState<A>, start: usize| {
            let mut sink = SampleSink {
                acc: &mut state.0,
                errors: &mut state.1,
                cell: &cell,
            };
            let range = start..(start + self.chunk).min(n);
            self.walk_range(rays, range, &mut sink);
            state
        };
        let starts: Vec<usize> = (0..n).step_by(self.chunk).collect();
        let fresh = || (init(), Vec::new());
        let mut parts: Vec<SampleState<A>> = if self.is_parallel() {
            self.run(|| {
                starts
                    .par_iter()
                    .fold(fresh, |st, &s| chunk(st, s))
                    .collect()
            })
        } else {
            vec![starts.iter().fold(fresh(), |st, &s| chunk(st, s))]
        };
        if parts.is_empty() {
            parts.push(fresh());
        }
        // Already in ray order: rayon's `fold` gives each accumulator a contiguous run of
        // chunks, walked in order, and `collect` keeps the runs in order
        // (`tests/all/batch.rs` checks the order with errors spread over many chunks).
        let errors: Vec<(usize, WalkError)> =
            parts.iter_mut().flat_map(|p| p.1.drain(..)).collect();
        (parts.into_iter().map(|p| p.0).collect(), errors)
    }
}

thread_local! {
    /// Each thread's scratch space, kept from chunk to chunk and from batch to batch (a
    /// fresh one per piece of rayon's work grows and pages in its buffers each time).
    static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
}

/// Runs `f` with the thread's scratch space, or with a fresh one if that is in use (a
/// walk started from a callback of another walk on the same thread).
fn with_scratch<R>(f: impl FnOnce(&mut Scratch) -> R) -> R {
    SCRATCH.with(|cell| match cell.try_borrow_mut() {
        Ok(mut scratch) => f(&mut scratch),
        Err(_) => f(&mut Scratch::default()),
    })
}

/// Scratch space of one worker.
#[derive(Default)]
struct Scratch {
    /// The packet kernels' lane buffers.
    lanes: LaneVisits,
    /// The scalar walker's visits of one ray.
    scalar: Vec<Visit>,
}

/// A sampling worker's accumulator and the errors it met.
type SampleState<A> = (A, Vec<(usize, WalkError)>);

/// Where a batch walk delivers its results.
trait Sink {
    /// Ray `ray` is finished with these visits (in order) or this error; called in ray
    /// order.
    fn ray(&mut self, ray: usize, result: Result<&[Visit], WalkError>);
}

/// Counts each ray's visits (0 for an invalid ray) and keeps the errors.
struct CountSink(Vec<usize>, Vec<(usize, WalkError)>);

impl Sink for CountSink {
    fn ray(&mut self, ray: usize, result: Result<&[Visit], WalkError>) {
        match result {
            Ok(visits) => self.0.push(visits.len()),
            Err(e) => {
                self.0.push(0);
                self.1.push((ray, e));
            }
        }
    }
}

/// Writes each ray's visits after the last one's into its place, sized by a
/// [`CountSink`] of the same rays (the walk is deterministic: the same visits).
struct PlaceSink<'a>(&'a mut [Visit]);

impl Sink for PlaceSink<'_> {
    fn ray(&mut self, _ray: usize, result: Result<&[Visit], WalkError>) {
        if let Ok(visits) = result {
            let (here, rest) = std::mem::take(&mut self.0).split_at_mut(visits.len());
            here.copy_from_slice(visits);
            self.0 = rest;
        }
    }
}

/// Hands each finished ray's visits to a callback.
struct RaySink<'a, F>(&'a F);

impl<F: Fn(usize, Result<&[Visit], WalkError>)> Sink for RaySink<'_, F> {
    fn ray(&mut self, ray: usize, result: Result<&[Visit], WalkError>) {
        (self.0)(ray, result);
    }
}

/// Streams visits into an accumulator.
struct SampleSink<'a, A, C> {
    acc: &'a mut A,
    errors: &'a mut Vec<(usize, WalkError)>,
    cell: &'a C,
}

impl<A, C: Fn(&mut A, usize, VoxelIndex, f64, f64)> Sink for SampleSink<'_, A, C> {
    fn ray(&mut self, ray: usize, result: Result<&[Visit], WalkError>) {
        match result {
            Ok(visits) => {
                for v in visits {
                    (self.cell)(self.acc, ray, v.index, v.t_enter, v.t_exit);
                }
            }
            Err(e) => self.errors.push((ray, e)),
        }
    }
}
