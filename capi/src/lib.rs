//! The C ABI of spherical-traversal: grids, walks of one ray, of batches (compressed sparse
//! rows or a callback per ray) and of Embree-style packets of 4, 8 and 16 rays with valid
//! masks, and projections into a caller's image. The header, `include/spherical_traversal.h`,
//! is generated from this file by cbindgen (`tests/header.rs` fails when it is stale).
//!
//! Every call returns a status (`ST_OK`, or a negative `ST_ERROR_*`) and, on failure, leaves
//! a message that `st_last_error` returns on the same thread. No panic crosses the
//! boundary: a panic inside a call is caught and returned as `ST_ERROR_INTERNAL` (running
//! out of memory aborts, as it does in C++ without exceptions).
//!
//! Thread safety: a grid is immutable once created and may be used by any number of
//! threads at once; a CSR result likewise. The batch calls run on the library's thread
//! pool (`threads`: 0 for every core), and call a per-ray callback from those threads,
//! concurrently.

#![allow(non_camel_case_types)]

use glam::DVec3;
use spherical_traversal::{
    Batch, BoundaryTie, Builtin, Camera, CameraParts, Convention, Csr, Edges, Kernel, Ray, Rays,
    SphericalGrid, Visit,
};
use std::cell::RefCell;
use std::ffi::{CStr, CString, c_char, c_void};
use std::mem::{offset_of, size_of};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// The call succeeded.
pub const ST_OK: i32 = 0;
/// A pointer the call needs is null.
pub const ST_ERROR_NULL: i32 = -1;
/// An argument is invalid: a grid, ray, camera, field, name or size (`st_last_error` says
/// which and why).
pub const ST_ERROR_INVALID: i32 = -2;
/// A caller's buffer is too small: the count returned is the size needed.
pub const ST_ERROR_BUFFER: i32 = -3;
/// A defect of the library, caught before it crossed the boundary.
pub const ST_ERROR_INTERNAL: i32 = -4;

/// Axis kinds of [`st_axis`].
/// One bin over the axis' whole range (not for the radial axis).
pub const ST_AXIS_WHOLE: i32 = 0;
/// `n` uniform bins from `lo` to `hi`.
pub const ST_AXIS_UNIFORM: i32 = 1;
/// `n` log-spaced bins from `lo > 0` to `hi` (radial only in practice).
pub const ST_AXIS_LOG: i32 = 2;
/// The `n + 1` strictly increasing edges at `edges`.
pub const ST_AXIS_EXPLICIT: i32 = 3;

/// The seed document's angles (polar `atan2(y, x)`, azimuthal `atan2(z, x)`).
pub const ST_CONVENTION_SEED: i32 = 0;
/// Physics angles (theta from +z in `[0, pi]`, phi `atan2(y, x)`).
pub const ST_CONVENTION_PHYSICS: i32 = 1;

/// A ray lying in an angular boundary takes the bin above it (the half-open rule).
pub const ST_TIE_ABOVE: i32 = 0;
/// A ray lying in an angular boundary takes the bin below it (the seed's rule).
pub const ST_TIE_BELOW: i32 = 1;

/// An orthographic camera.
pub const ST_CAMERA_ORTHOGRAPHIC: i32 = 0;
/// A pinhole camera.
pub const ST_CAMERA_PINHOLE: i32 = 1;

/// The lane is valid (Embree's convention for packet masks).
pub const ST_LANE_VALID: i32 = -1;

/// One axis of a grid.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct st_axis {
    /// `ST_AXIS_WHOLE`, `ST_AXIS_UNIFORM`, `ST_AXIS_LOG` or `ST_AXIS_EXPLICIT`.
    pub kind: i32,
    /// Lowest edge (uniform, log).
    pub lo: f64,
    /// Highest edge (uniform, log).
    pub hi: f64,
    /// Number of bins.
    pub n: usize,
    /// `n + 1` edges (explicit; otherwise ignored, may be null).
    pub edges: *const f64,
}

/// A grid's description (SPEC section 1).
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct st_grid_desc {
    /// `ST_CONVENTION_SEED` or `ST_CONVENTION_PHYSICS`.
    pub convention: i32,
    /// The centre.
    pub center: [f64; 3],
    /// Radial edges (`ST_AXIS_WHOLE` is not allowed).
    pub radial: st_axis,
    /// Polar edges.
    pub polar: st_axis,
    /// Azimuthal edges.
    pub azimuthal: st_axis,
    /// `ST_TIE_ABOVE` or `ST_TIE_BELOW`.
    pub boundary_tie: i32,
}

/// A validated grid (opaque). Create with `st_grid_create`, free with `st_grid_destroy`.
pub struct st_grid {
    grid: SphericalGrid,
}

/// A ray `origin + t * direction`, `t` in `[t_begin, t_end]` (`t_end` may be `INFINITY`).
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct st_ray {
    /// Origin.
    pub origin: [f64; 3],
    /// Direction (finite, non-zero, any length).
    pub direction: [f64; 3],
    /// Start of the walk.
    pub t_begin: f64,
    /// End of the walk.
    pub t_end: f64,
}

/// One visit: a voxel (native indexing, radial 0 innermost) and the ray's times in it.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct st_visit {
    /// `[radial, polar, azimuthal]`.
    pub index: [u32; 3],
    /// Indeterminate (padding): never read it, nor compare or hash whole `st_visit`s.
    pub reserved: u32,
    /// Where the ray enters the voxel.
    pub t_enter: f64,
    /// Where it leaves.
    pub t_exit: f64,
}

// `st_visit` is the library's `Visit`, field for field, so that visits are handed over
// without a copy.
const _: () = {
    assert!(size_of::<st_visit>() == size_of::<Visit>());
    assert!(offset_of!(st_visit, t_enter) == offset_of!(Visit, t_enter));
    assert!(offset_of!(st_visit, t_exit) == offset_of!(Visit, t_exit));
    assert!(offset_of!(Visit, index) == 0 && size_of::<spherical_traversal::VoxelIndex>() == 12);
};

/// A packet of `N` rays in structure-of-arrays layout (Embree's `RTCRayN`).
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct st_rays<const N: usize> {
    /// Origins' x.
    pub org_x: [f64; N],
    /// Origins' y.
    pub org_y: [f64; N],
    /// Origins' z.
    pub org_z: [f64; N],
    /// Directions' x.
    pub dir_x: [f64; N],
    /// Directions' y.
    pub dir_y: [f64; N],
    /// Directions' z.
    pub dir_z: [f64; N],
    /// Starts.
    pub t_begin: [f64; N],
    /// Ends.
    pub t_end: [f64; N],
}

/// A packet of 4 rays.
pub type st_ray4 = st_rays<4>;
/// A packet of 8 rays.
pub type st_ray8 = st_rays<8>;
/// A packet of 16 rays.
pub type st_ray16 = st_rays<16>;

/// A camera (SPEC section 6). Zeros ask for the defaults of `up` (all three zero), `extent`
/// (both zero) and `fov_y`; `view` (orthographic), `eye` (pinhole), `width` and `height`
/// must be given.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct st_camera {
    /// `ST_CAMERA_ORTHOGRAPHIC` or `ST_CAMERA_PINHOLE`.
    pub kind: i32,
    /// Orthographic: the viewing direction (need not be unit).
    pub view: [f64; 3],
    /// The image's up direction (all zero: `(0, 1, 0)`, or `(1, 0, 0)` along y).
    pub up: [f64; 3],
    /// Whether `look_at` is given (else the grid's centre).
    pub has_look_at: i32,
    /// Orthographic: the image's centre; pinhole: the point looked at.
    pub look_at: [f64; 3],
    /// Orthographic: the image's world width and height (zero: the grid's diameter).
    pub extent: [f64; 2],
    /// Pinhole: the eye.
    pub eye: [f64; 3],
    /// Pinhole: the vertical field of view in radians (zero: 30 degrees).
    pub fov_y: f64,
    /// Pixels: columns.
    pub width: usize,
    /// Pixels: rows.
    pub height: usize,
}

/// A batch's visits in compressed sparse rows (opaque): ray `i`'s visits are
/// `visits[offsets[i]..offsets[i + 1]]`. Free with `st_csr_free`.
pub struct st_csr {
    csr: Csr,
    /// The messages of the invalid rays, in the order of `csr.errors`.
    messages: Vec<CString>,
}

/// Called once per ray of `st_walk_batch_each`, from the library's worker threads
/// (concurrently, in no particular order): `error` is null and `visits[0..count]` the
/// ray's visits, or `error` is the reason the ray is invalid (and `count` 0). The pointers
/// are valid during the call only. The callback must not throw (C++) or `longjmp` out: it
/// returns into the library's threads.
pub type st_ray_callback = Option<
    unsafe extern "C" fn(
        user: *mut c_void,
        ray: usize,
        visits: *const st_visit,
        count: usize,
        error: *const c_char,
    ),
>;

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

/// A failed call's status and message.
struct Failure(i32, String);

impl Failure {
    fn null(what: &str) -> Self {
        Failure(ST_ERROR_NULL, format!("{what} is null"))
    }
    fn invalid(why: impl ToString) -> Self {
        Failure(ST_ERROR_INVALID, why.to_string())
    }
}

/// Runs `body`, catching panics; records the message of a failure for `st_last_error`.
fn call(body: impl FnOnce() -> Result<(), Failure>) -> i32 {
    let outcome = catch_unwind(AssertUnwindSafe(body)).unwrap_or_else(|panic| {
        let why = panic
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_default();
        Err(Failure(ST_ERROR_INTERNAL, format!("internal error: {why}")))
    });
    match outcome {
        Ok(()) => ST_OK,
        Err(Failure(code, message)) => {
            let message = CString::new(message.replace('\0', " ")).unwrap_or_default();
            let _ = LAST_ERROR.try_with(|e| *e.borrow_mut() = message);
            code
        }
    }
}

/// The message of the last failing call on this thread (empty if none): valid until the
/// next failing call on this thread.
#[unsafe(no_mangle)]
pub extern "C" fn st_last_error() -> *const c_char {
    // `try_with`: a call during the thread's teardown gets an empty message, not an abort.
    LAST_ERROR
        .try_with(|e| e.borrow().as_ptr())
        .unwrap_or(c"".as_ptr())
}

/// The library's version, e.g. `"0.1.0"` (static).
#[unsafe(no_mangle)]
pub extern "C" fn st_version() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr().cast()
}

/// `&*ptr`, or a null-pointer failure naming `what`.
///
/// # Safety
/// `ptr` is null or points to a valid `T` for the returned lifetime.
unsafe fn reference<'a, T>(ptr: *const T, what: &str) -> Result<&'a T, Failure> {
    // SAFETY: the caller's contract: a non-null pointer points to a valid `T`.
    unsafe { ptr.as_ref() }.ok_or_else(|| Failure::null(what))
}

/// The slice of `len` values at `ptr` (an empty slice for `len` 0, whatever `ptr`).
///
/// # Safety
/// `ptr` is null or points to `len` valid values for the returned lifetime.
unsafe fn slice<'a, T>(ptr: *const T, len: usize, what: &str) -> Result<&'a [T], Failure> {
    if len == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() {
        return Err(Failure::null(what));
    }
    // SAFETY: non-null, and the caller's contract gives `len` valid values.
    Ok(unsafe { std::slice::from_raw_parts(ptr, len) })
}

/// The string at `name`, or `default` for a null pointer.
///
/// # Safety
/// `name` is null or a NUL-terminated string.
unsafe fn name(name: *const c_char, default: &str) -> Result<&str, Failure> {
    if name.is_null() {
        return Ok(default);
    }
    // SAFETY: the caller's contract: a NUL-terminated string.
    unsafe { CStr::from_ptr(name) }
        .to_str()
        .map_err(|_| Failure::invalid("a name is not UTF-8"))
}

/// The most threads a batch may ask for.
const MAX_THREADS: usize = 4096;

/// `threads`, or why not.
fn threads(threads: usize) -> Result<usize, Failure> {
    if threads > MAX_THREADS {
        return Err(Failure::invalid(format!(
            "threads must be at most {MAX_THREADS}, got {threads}"
        )));
    }
    Ok(threads)
}

/// The kernel called `kernel` (null: `auto`).
///
/// # Safety
/// As [`name`].
unsafe fn kernel(kernel: *const c_char) -> Result<Kernel, Failure> {
    // SAFETY: passed on.
    unsafe { name(kernel, "auto") }?
        .parse()
        .map_err(Failure::invalid)
}

/// The edges `axis` describes (`None`: one bin over the whole range).
///
/// # Safety
/// An explicit axis' `edges` points to `n + 1` values.
unsafe fn edges(axis: &st_axis, what: &str) -> Result<Option<Edges>, Failure> {
    Ok(Some(match axis.kind {
        ST_AXIS_WHOLE => return Ok(None),
        ST_AXIS_UNIFORM => Edges::uniform(axis.lo, axis.hi, axis.n),
        ST_AXIS_LOG => Edges::log_spaced(axis.lo, axis.hi, axis.n),
        ST_AXIS_EXPLICIT => {
            let count = axis
                .n
                .checked_add(1)
                .ok_or_else(|| Failure::invalid(format!("{what}: too many edges")))?;
            // SAFETY: the caller's contract.
            Edges::explicit(unsafe { slice(axis.edges, count, what) }?.to_vec())
        }
        other => {
            return Err(Failure::invalid(format!(
                "{what}: unknown axis kind {other}"
            )));
        }
    }))
}

/// Creates a grid from `desc` into `*grid`: `ST_OK`, or an error (bad edges, convention,
/// rule; null pointers) with `*grid` left unchanged.
///
/// # Safety
/// `desc` and `grid` are null or valid; an explicit axis' `edges` points to `n + 1` doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn st_grid_create(desc: *const st_grid_desc, grid: *mut *mut st_grid) -> i32 {
    call(|| {
        // SAFETY: the caller's contract.
        let desc = unsafe { reference(desc, "desc") }?;
        if grid.is_null() {
            return Err(Failure::null("grid"));
        }
        let convention = match desc.convention {
            ST_CONVENTION_SEED => Convention::Seed,
            ST_CONVENTION_PHYSICS => Convention::Physics,
            other => return Err(Failure::invalid(format!("unknown convention {other}"))),
        };
        let tie = match desc.boundary_tie {
            ST_TIE_ABOVE => BoundaryTie::Above,
            ST_TIE_BELOW => BoundaryTie::Below,
            other => return Err(Failure::invalid(format!("unknown boundary tie {other}"))),
        };
        // SAFETY: the caller's contract for each axis.
        let radial = unsafe { edges(&desc.radial, "radial") }?
            .ok_or_else(|| Failure::invalid("the radial axis needs edges"))?;
        let mut builder = SphericalGrid::builder(convention)
            .center(DVec3::from_array(desc.center))
            .radial(radial)
            .boundary_tie(tie);
        // SAFETY: as above.
        if let Some(polar) = unsafe { edges(&desc.polar, "polar") }? {
            builder = builder.polar(polar);
        }
        // SAFETY: as above.
        if let Some(azimuthal) = unsafe { edges(&desc.azimuthal, "azimuthal") }? {
            builder = builder.azimuthal(azimuthal);
        }
        let built = builder
            .build()
            .map_err(|e| Failure::invalid(format!("bad grid: {e}")))?;
        let boxed = Box::into_raw(Box::new(st_grid { grid: built }));
        // SAFETY: `grid` is non-null and, by the caller's contract, writable.
        unsafe { grid.write(boxed) };
        Ok(())
    })
}

/// Frees a grid (null: nothing). No call may use it afterwards.
///
/// # Safety
/// `grid` is null or from `st_grid_create`, not yet destroyed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn st_grid_destroy(grid: *mut st_grid) {
    if !grid.is_null() {
        // SAFETY: the caller's contract: the pointer came from `Box::into_raw` above.
        drop(unsafe { Box::from_raw(grid) });
    }
}

/// Writes the grid's bins per axis, `[radial, polar, azimuthal]`, to `shape`.
///
/// # Safety
/// `grid` is null or valid; `shape` is null or points to 3 writable `size_t`s.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn st_grid_shape(grid: *const st_grid, shape: *mut usize) -> i32 {
    call(|| {
        // SAFETY: the caller's contract.
        let grid = unsafe { reference(grid, "grid") }?;
        if shape.is_null() {
            return Err(Failure::null("shape"));
        }
        let s = grid.grid.shape();
        // SAFETY: non-null, and 3 writable values by the caller's contract.
        unsafe { std::ptr::copy_nonoverlapping(s.as_ptr(), shape, 3) };
        Ok(())
    })
}

impl st_ray {
    fn ray(&self) -> Ray {
        Ray::with_range(
            DVec3::from_array(self.origin),
            DVec3::from_array(self.direction),
            self.t_begin,
            self.t_end,
        )
    }
}

/// The caller's rays, as a batch reads them (no copy).
struct CRays<'a>(&'a [st_ray]);

impl Rays for CRays<'_> {
    fn len(&self) -> usize {
        self.0.len()
    }
    fn ray(&self, i: usize) -> Ray {
        self.0[i].ray()
    }
}

/// Copies `visits` into the caller's buffer of `capacity` and sets `*count` to their
/// number: `ST_ERROR_BUFFER` (with the first `capacity` written) when they do not fit.
///
/// # Safety
/// `out` is valid for `capacity` writes (the callers reject a null `out` with room before
/// walking); `count` is valid.
unsafe fn deliver(
    visits: &[Visit],
    out: *mut st_visit,
    capacity: usize,
    count: *mut usize,
) -> Result<(), Failure> {
    // SAFETY: the caller's contract.
    unsafe { count.write(visits.len()) };
    let n = visits.len().min(capacity);
    if n > 0 {
        // SAFETY: `st_visit` has `Visit`'s layout (asserted above); `out` holds `capacity
        // >= n` values; the buffers are distinct (the caller's and ours).
        unsafe { std::ptr::copy_nonoverlapping(visits.as_ptr().cast::<st_visit>(), out, n) };
    }
    if visits.len() > capacity {
        return Err(Failure(
            ST_ERROR_BUFFER,
            format!("{} visits do not fit in {capacity}", visits.len()),
        ));
    }
    Ok(())
}

/// Walks one ray with the scalar walker into `visits` (room for `capacity`): `ST_OK` with
/// `*count` visits; `ST_ERROR_BUFFER` with `*count` the number needed (the first `capacity`
/// written); `ST_ERROR_INVALID` for a bad ray (`*count` 0). `capacity` 0 (and `visits`
/// null) asks for the count: `ST_ERROR_BUFFER` with it, or `ST_OK` for a ray with none.
///
/// # Safety
/// `grid`, `ray` and `count` are null or valid; `visits` is valid for `capacity` writes
/// (it may be null when `capacity` is 0, to ask for the count).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn st_walk(
    grid: *const st_grid,
    ray: *const st_ray,
    visits: *mut st_visit,
    capacity: usize,
    count: *mut usize,
) -> i32 {
    call(|| {
        // SAFETY: the caller's contract.
        let (grid, ray) = unsafe { (reference(grid, "grid")?, reference(ray, "ray")?) };
        if count.is_null() {
            return Err(Failure::null("count"));
        }
        if capacity > 0 && visits.is_null() {
            return Err(Failure::null("visits"));
        }
        // SAFETY: `count` is non-null and writable by the caller's contract.
        unsafe { count.write(0) };
        let walked = grid.grid.walk_vec(&ray.ray()).map_err(Failure::invalid)?;
        // SAFETY: the caller's contract.
        unsafe { deliver(&walked, visits, capacity, count) }
    })
}

/// The batch and the rays of a batch call: the grid, `n` rays at `rays`, the kernel called
/// `kernel` (null: `auto`), `threads` threads (0: every core).
///
/// # Safety
/// As `st_walk_batch`.
unsafe fn batch<'a>(
    grid: *const st_grid,
    rays: *const st_ray,
    n: usize,
    kernel: *const c_char,
    threads: usize,
) -> Result<(Batch<'a>, CRays<'a>), Failure> {
    // SAFETY: the caller's contract.
    let (grid, rays, kernel) = unsafe {
        (
            reference(grid, "grid")?,
            slice(rays, n, "rays")?,
            self::kernel(kernel)?,
        )
    };
    let batch = grid
        .grid
        .batch()
        .kernel(kernel)
        .threads(self::threads(threads)?);
    Ok((batch, CRays(rays)))
}

/// Walks `n` rays on `threads` threads (0: every core) with `kernel` (null: `"auto"`) into
/// a new CSR result `*out` (free with `st_csr_free`). Invalid rays do not fail the call:
/// they have no visits and are listed (`st_csr_error`).
///
/// # Safety
/// `grid` and `out` are null or valid; `rays` points to `n` rays (null if `n` is 0);
/// `kernel` is null or a NUL-terminated string.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn st_walk_batch(
    grid: *const st_grid,
    rays: *const st_ray,
    n: usize,
    kernel: *const c_char,
    threads: usize,
    out: *mut *mut st_csr,
) -> i32 {
    call(|| {
        // SAFETY: the caller's contract.
        let (batch, rays) = unsafe { self::batch(grid, rays, n, kernel, threads) }?;
        if out.is_null() {
            return Err(Failure::null("out"));
        }
        let csr = batch.walk_csr(&rays);
        let messages = csr
            .errors
            .iter()
            .map(|(_, e)| CString::new(e.to_string()).unwrap_or_default())
            .collect();
        let boxed = Box::into_raw(Box::new(st_csr { csr, messages }));
        // SAFETY: non-null and writable by the caller's contract.
        unsafe { out.write(boxed) };
        Ok(())
    })
}

/// The number of rays of a CSR result (0 for null).
///
/// # Safety
/// `csr` is null or valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn st_csr_rays(csr: *const st_csr) -> usize {
    // SAFETY: the caller's contract.
    unsafe { csr.as_ref() }.map_or(0, |c| c.csr.offsets.len().saturating_sub(1))
}

/// The `rays + 1` offsets of a CSR result into its visits (null for null), valid while it
/// lives.
///
/// # Safety
/// `csr` is null or valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn st_csr_offsets(csr: *const st_csr) -> *const usize {
    // SAFETY: the caller's contract.
    unsafe { csr.as_ref() }.map_or(std::ptr::null(), |c| c.csr.offsets.as_ptr())
}

/// The visits of a CSR result, ray after ray (null for null), valid while it lives.
///
/// # Safety
/// `csr` is null or valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn st_csr_visits(csr: *const st_csr) -> *const st_visit {
    // SAFETY: the caller's contract. `st_visit` has `Visit`'s layout.
    unsafe { csr.as_ref() }.map_or(std::ptr::null(), |c| c.csr.visits.as_ptr().cast())
}

/// The number of invalid rays of a CSR result (0 for null).
///
/// # Safety
/// `csr` is null or valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn st_csr_error_count(csr: *const st_csr) -> usize {
    // SAFETY: the caller's contract.
    unsafe { csr.as_ref() }.map_or(0, |c| c.csr.errors.len())
}

/// The `k`-th invalid ray of a CSR result (in ray order): its index in `*ray` and its
/// reason in `*message` (valid while the result lives).
///
/// # Safety
/// `csr`, `ray` and `message` are null or valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn st_csr_error(
    csr: *const st_csr,
    k: usize,
    ray: *mut usize,
    message: *mut *const c_char,
) -> i32 {
    call(|| {
        // SAFETY: the caller's contract.
        let csr = unsafe { reference(csr, "csr") }?;
        if ray.is_null() || message.is_null() {
            return Err(Failure::null("ray or message"));
        }
        let (index, _) =
            csr.csr.errors.get(k).ok_or_else(|| {
                Failure::invalid(format!("error {k} of {}", csr.csr.errors.len()))
            })?;
        // SAFETY: both non-null and writable by the caller's contract.
        unsafe {
            ray.write(*index);
            message.write(csr.messages[k].as_ptr());
        }
        Ok(())
    })
}

/// Frees a CSR result (null: nothing).
///
/// # Safety
/// `csr` is null or from `st_walk_batch`, not yet freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn st_csr_free(csr: *mut st_csr) {
    if !csr.is_null() {
        // SAFETY: the caller's contract: the pointer came from `Box::into_raw` above.
        drop(unsafe { Box::from_raw(csr) });
    }
}

/// The user pointer of a callback, shared by the worker threads.
struct User(*mut c_void);
// SAFETY: the pointer is only handed back to the caller's callback, which the caller
// declared callable from several threads at once (`st_walk_batch_each`).
unsafe impl Sync for User {}

/// Walks `n` rays as `st_walk_batch` does and calls `callback(user, ray, visits, count,
/// error)` once per ray, from the worker threads, concurrently and in no order: the
/// callback must be safe to call so.
///
/// # Safety
/// As `st_walk_batch`; `callback` is non-null and safe to call from several threads.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn st_walk_batch_each(
    grid: *const st_grid,
    rays: *const st_ray,
    n: usize,
    kernel: *const c_char,
    threads: usize,
    callback: st_ray_callback,
    user: *mut c_void,
) -> i32 {
    call(|| {
        // SAFETY: the caller's contract.
        let (batch, rays) = unsafe { self::batch(grid, rays, n, kernel, threads) }?;
        let callback = callback.ok_or_else(|| Failure::null("callback"))?;
        let user = User(user);
        batch.for_each_ray(&rays, |i, visits| {
            let user = &user;
            match visits {
                // SAFETY: the caller's contract for the callback; the pointers live for
                // the call (`st_visit` has `Visit`'s layout).
                Ok(v) => unsafe {
                    callback(user.0, i, v.as_ptr().cast(), v.len(), std::ptr::null())
                },
                Err(e) => {
                    let message = CString::new(e.to_string()).unwrap_or_default();
                    // SAFETY: as above.
                    unsafe { callback(user.0, i, std::ptr::null(), 0, message.as_ptr()) }
                }
            }
        });
        Ok(())
    })
}

/// [`st_walk4`] for `N` lanes.
///
/// # Safety
/// `valid`, `counts` and `status` point to `N` values; `grid` and `rays` are valid;
/// `visits` is valid for `N * capacity` writes (null if `capacity` is 0).
unsafe fn walk_packet<const N: usize>(
    valid: *const i32,
    grid: *const st_grid,
    rays: *const st_rays<N>,
    visits: *mut st_visit,
    capacity: usize,
    counts: *mut usize,
    status: *mut i32,
) -> i32 {
    call(|| {
        // SAFETY: the caller's contract.
        let (valid, grid, rays) = unsafe {
            (
                slice(valid, N, "valid")?,
                reference(grid, "grid")?,
                reference(rays, "rays")?,
            )
        };
        if counts.is_null() || status.is_null() {
            return Err(Failure::null("counts or status"));
        }
        if capacity > 0 && visits.is_null() {
            return Err(Failure::null("visits"));
        }
        let room = N
            .checked_mul(capacity)
            .and_then(|v| v.checked_mul(size_of::<st_visit>()))
            .filter(|&bytes| bytes <= isize::MAX as usize);
        if room.is_none() {
            return Err(Failure::invalid(format!(
                "capacity {capacity} per lane is more than memory holds"
            )));
        }
        let lanes: Vec<usize> = (0..N).filter(|&i| valid[i] == ST_LANE_VALID).collect();
        let batch: Vec<Ray> = lanes
            .iter()
            .map(|&i| {
                Ray::with_range(
                    DVec3::new(rays.org_x[i], rays.org_y[i], rays.org_z[i]),
                    DVec3::new(rays.dir_x[i], rays.dir_y[i], rays.dir_z[i]),
                    rays.t_begin[i],
                    rays.t_end[i],
                )
            })
            .collect();
        let kernel = match N {
            4 => Kernel::F64x4,
            _ => Kernel::F64x8,
        };
        let csr = grid
            .grid
            .batch()
            .kernel(kernel)
            .threads(1)
            .walk_csr(&batch[..]);
        let mut first: Option<Failure> = None;
        let mut errors = csr.errors.iter().peekable();
        for i in 0..N {
            // SAFETY: `counts` and `status` hold `N` values by the caller's contract.
            unsafe {
                counts.add(i).write(0);
                status.add(i).write(ST_OK);
            }
        }
        for (k, &lane) in lanes.iter().enumerate() {
            let outcome = match errors.next_if(|e| e.0 == k) {
                Some((_, e)) => Err(Failure::invalid(format!("lane {lane}: {e}"))),
                // SAFETY: lane `lane`'s part of `visits` holds `capacity` values (the
                // caller's contract; `N * capacity` values fit in memory, checked above);
                // `counts` holds `N`. A null `visits` has `capacity` 0: offset 0.
                None => unsafe {
                    deliver(
                        csr.visits_of(k),
                        visits.add(lane * capacity),
                        capacity,
                        counts.add(lane),
                    )
                },
            };
            if let Err(failure) = outcome {
                // SAFETY: as above.
                unsafe { status.add(lane).write(failure.0) };
                first.get_or_insert(failure);
            }
        }
        first.map_or(Ok(()), Err)
    })
}

/// Walks the valid lanes of a packet of 4 rays (Embree's `rtcIntersect4` layout and masks:
/// lane `i` is walked where `valid[i]` is `-1`): lane `i`'s visits go to
/// `visits[i * capacity ..]` (room for `capacity` each; `visits` may be null when
/// `capacity` is 0, to ask for the counts), their number to `counts[i]` and its status to
/// `status[i]`: `ST_OK`, `ST_ERROR_BUFFER` with the count needed (the first `capacity`
/// written), or `ST_ERROR_INVALID` (count 0); invalid lanes get count 0 and `ST_OK`. The
/// call returns `ST_OK` if every valid lane did, else the first failing lane's status (its
/// message in `st_last_error`); on a null or oversized argument it returns at once,
/// `counts` and `status` unwritten. The lanes are walked as one packet of the `f64` packet
/// kernel (4 lanes here, 8 for `st_walk8`, two of 8 for `st_walk16`): the scalar walker's
/// visits bit for bit.
///
/// # Safety
/// `valid`, `counts` and `status` point to 4 values; `grid` and `rays` are valid;
/// `visits` is valid for `4 * capacity` writes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn st_walk4(
    valid: *const i32,
    grid: *const st_grid,
    rays: *const st_ray4,
    visits: *mut st_visit,
    capacity: usize,
    counts: *mut usize,
    status: *mut i32,
) -> i32 {
    // SAFETY: passed on.
    unsafe { walk_packet(valid, grid, rays, visits, capacity, counts, status) }
}

/// A packet of 8 rays, as `st_walk4`.
///
/// # Safety
/// As `st_walk4`, with 8 lanes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn st_walk8(
    valid: *const i32,
    grid: *const st_grid,
    rays: *const st_ray8,
    visits: *mut st_visit,
    capacity: usize,
    counts: *mut usize,
    status: *mut i32,
) -> i32 {
    // SAFETY: passed on.
    unsafe { walk_packet(valid, grid, rays, visits, capacity, counts, status) }
}

/// A packet of 16 rays, as `st_walk4`.
///
/// # Safety
/// As `st_walk4`, with 16 lanes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn st_walk16(
    valid: *const i32,
    grid: *const st_grid,
    rays: *const st_ray16,
    visits: *mut st_visit,
    capacity: usize,
    counts: *mut usize,
    status: *mut i32,
) -> i32 {
    // SAFETY: passed on.
    unsafe { walk_packet(valid, grid, rays, visits, capacity, counts, status) }
}

/// The camera `c` describes.
fn camera(c: &st_camera, grid: &SphericalGrid) -> Result<Camera, Failure> {
    // Zero means the default; the kind says which of the struct's parts apply.
    let given = |v: [f64; 3]| (v != [0.0; 3]).then(|| DVec3::from_array(v));
    let (orthographic, pinhole) = match c.kind {
        ST_CAMERA_ORTHOGRAPHIC => (true, false),
        ST_CAMERA_PINHOLE => (false, true),
        other => return Err(Failure::invalid(format!("unknown camera kind {other}"))),
    };
    let parts = CameraParts {
        view: orthographic.then(|| DVec3::from_array(c.view)),
        eye: pinhole.then(|| DVec3::from_array(c.eye)),
        look_at: (c.has_look_at != 0).then(|| DVec3::from_array(c.look_at)),
        extent: (orthographic && c.extent != [0.0, 0.0]).then_some((c.extent[0], c.extent[1])),
        fov_y: (pinhole && c.fov_y != 0.0).then_some(c.fov_y),
        up: given(c.up),
        size: Some((c.width, c.height)),
    };
    parts
        .camera(grid)
        .map_err(|e| Failure::invalid(e.to_string()))
}

/// Renders the projection of SPEC section 6 into `image` (`width * height` doubles, row 0
/// at the top): `field` has one value per voxel in native C order (`field_len` of them),
/// `integrator` is a built-in's name (`"sum"`, `"mean"`, `"max"`, `"min"`, `"voxel-sum"`,
/// `"emission-absorption"`; null: `"sum"`), `absorption` (same length; null unless emission-absorption)
/// and `stop_below` (emission-absorption's transmittance cutoff, 0 for none) as there,
/// `kernel` a kernel's name (null: `"auto"`), `threads` 0 for every core.
///
/// # Safety
/// `grid` and `camera` are null or valid; `field` (and `absorption`, if not null) point to
/// `field_len` doubles; `image` to `image_len` writable doubles; the names are null or
/// NUL-terminated.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn st_project(
    grid: *const st_grid,
    camera: *const st_camera,
    integrator: *const c_char,
    field: *const f64,
    absorption: *const f64,
    field_len: usize,
    stop_below: f64,
    kernel: *const c_char,
    threads: usize,
    image: *mut f64,
    image_len: usize,
) -> i32 {
    call(|| {
        // SAFETY: the caller's contract.
        let (grid, c, kernel, integrator) = unsafe {
            (
                reference(grid, "grid")?,
                reference(camera, "camera")?,
                self::kernel(kernel)?,
                name(integrator, "sum")?,
            )
        };
        let builtin: Builtin = integrator.parse().map_err(Failure::invalid)?;
        let camera = self::camera(c, &grid.grid)?;
        let pixels = c.width.saturating_mul(c.height);
        if image_len != pixels {
            return Err(Failure::invalid(format!(
                "image of {image_len} doubles for {} x {} pixels",
                c.width, c.height
            )));
        }
        if image.is_null() && pixels > 0 {
            return Err(Failure::null("image"));
        }
        // SAFETY: the caller's contract.
        let field = unsafe { slice(field, field_len, "field") }?;
        let mut chosen = builtin.over(field).stop_below(stop_below);
        if !absorption.is_null() {
            // SAFETY: the caller's contract.
            chosen = chosen.absorption(unsafe { slice(absorption, field_len, "absorption") }?);
        }
        let rendered = grid
            .grid
            .projection(camera)
            .kernel(kernel)
            .threads(self::threads(threads)?)
            .render_builtin(&chosen)
            .map_err(Failure::invalid)?;
        let out = rendered.pixels();
        if out.len() != image_len {
            return Err(Failure(
                ST_ERROR_INTERNAL,
                format!("{} pixels rendered", out.len()),
            ));
        }
        // SAFETY: `image` holds `image_len == out.len()` writable doubles.
        unsafe { std::ptr::copy_nonoverlapping(out.as_ptr(), image, out.len()) };
        Ok(())
    })
}
