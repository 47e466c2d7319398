//! The kernels a batch can run, by name.

use crate::simd::{Lanes, RegisterF32, RegisterF64};
use std::fmt;
use std::str::FromStr;
use wide::{f32x8, f32x16, f64x4, f64x8};

/// Which walker a batch runs.
///
/// # Precision
/// * The scalar walker is the reference. The `f64` packet kernels repeat its arithmetic
///   operation for operation and report exactly its visits, bit for bit.
/// * The `f32` packet kernels compute local times (grid units, re-based at the closest
///   approach, so their magnitude is about the grid's crossing time `r_max / |d|`) in
///   single precision and convert to ray time in `f64`. On the test suite's random rays
///   their times lie within `1.8e-6 (r_max / |d| + |t_closest|)` of the scalar walker's
///   (bound asserted: `4e-6`), and the voxel sequence is the same for every ray except:
///   - two crossings closer than about `7.6e-6 r_max / |d|` (64 f32 ulps), or, where one
///     of them meets its boundary at a grazing angle `a` (a shell passed just off
///     tangent), closer than about `eps_f32 / sin a` of that, which may swap or merge, or
///     split a crossing that `f64` sees as one into two;
///   - rays within `1e-6 r_max` of tangent to a shell, which f32 cannot tell from tangent;
///   - rays lying in an angular boundary that is not a coordinate plane
///     ([`BoundaryTie`](crate::BoundaryTie)): f32 places them only to its own rounding,
///     on either side of the boundary;
///   - rays within about `1e-6 r_max` of a fan's axis line, which takes in every ray
///     lying in one of its planes, or within rounding of one: f32 places the line only to
///     about `1e-7 r_max`, so it may pass the axis on the other side and sweep the bins
///     beside it, or walk a ray along a sector's edge plane as inside the sector where
///     `f64` has it just outside (or the reverse). Then even the time in the grid may
///     differ, by up to the whole chord. The scalar walker and the `f64` kernels classify
///     such rays exactly: use them where rays run along fan planes.
///
///   Other than on such rays, the time spent in the grid agrees to `1e-5 r_max / |d|` on
///   the suites' fixed and stiff rays and to `1e-4` on random ones, whose crossings at a
///   grazing angle `a` carry an error of about `eps_f32 / a`. Lanes that the hybrid switch
///   hands to the scalar walker continue in `f64` from their `f32` state.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Kernel {
    /// The scalar reference walker, one ray at a time.
    Scalar,
    /// Packets of 4 rays in `f64` lanes.
    F64x4,
    /// Packets of 8 rays in `f32` lanes.
    F32x8,
    /// Packets of 8 rays in `f64` lanes (one AVX-512 register, two halves elsewhere).
    F64x8,
    /// Packets of 16 rays in `f32` lanes (one AVX-512 register, two halves elsewhere).
    F32x16,
    /// Projections: each line's crossings in closed form, family by family, merged in `f64`
    /// lanes (8 with AVX-512, else 4) with the integrator's state in the lanes: for
    /// orthographic cameras, pinhole cameras outside the grid and the built-in
    /// integrators; images within `1e-12` of the largest pixel of the scalar walker's (not
    /// bit for bit). Pinhole cameras inside the grid, other integrators and batches take
    /// the `f64` packets of the same width.
    F64Runs,
    /// As [`Kernel::F64Runs`] in `f32` lanes (16 with AVX-512, else 8); images within
    /// `2e-5` of the largest pixel. The rest takes the `f32` packets of the same width.
    F32Runs,
    /// The fastest kernel of this build that reproduces the scalar walker bit for bit
    /// ([`Kernel::resolve`]): `f64x8` where it is one AVX-512 register, the scalar walker
    /// otherwise (in AVX2 halves the `f64` packets are about as fast as it; see
    /// docs/PERFORMANCE.md). Projections of a built-in integrator through an orthographic
    /// camera or a pinhole camera outside the grid take [`Kernel::F64Runs`] instead (within `1e-12` of the largest pixel,
    /// the same voxels). Choose an `f32` kernel explicitly to trade precision for speed.
    Auto,
}

impl Kernel {
    /// Every concrete kernel (all but [`Kernel::Auto`]), the scalar walker first, then by
    /// lane count and precision, then the runs kernels.
    pub const CONCRETE: &'static [Kernel] = &[
        Kernel::Scalar,
        Kernel::F64x4,
        Kernel::F32x8,
        Kernel::F64x8,
        Kernel::F32x16,
        Kernel::F64Runs,
        Kernel::F32Runs,
    ];

    /// Every kernel this build provides, by name.
    pub const ALL: &'static [Kernel] = &[
        Kernel::Scalar,
        Kernel::F64x4,
        Kernel::F32x8,
        Kernel::F64x8,
        Kernel::F32x16,
        Kernel::F64Runs,
        Kernel::F32Runs,
        Kernel::Auto,
    ];

    /// The kernel's name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Scalar => "scalar",
            Kernel::F64x4 => "f64x4",
            Kernel::F32x8 => "f32x8",
            Kernel::F64x8 => "f64x8",
            Kernel::F32x16 => "f32x16",
            Kernel::F64Runs => "f64-runs",
            Kernel::F32Runs => "f32-runs",
            Kernel::Auto => "auto",
        }
    }

    /// The concrete kernel `Auto` stands for in this build; others are themselves.
    pub fn resolve(self) -> Kernel {
        match self {
            Kernel::Auto if cfg!(target_feature = "avx512f") => Kernel::F64x8,
            Kernel::Auto => Kernel::Scalar,
            k => k,
        }
    }

    /// Whether the kernel computes in double precision: its walks are the scalar
    /// walker's bit for bit, and so are its images but for the runs kernels'
    /// ([`Kernel::is_runs`]).
    pub fn is_double(self) -> bool {
        !matches!(
            self.resolve(),
            Kernel::F32x8 | Kernel::F32x16 | Kernel::F32Runs
        )
    }

    /// Whether the kernel renders projections from closed-form runs
    /// ([`Kernel::F64Runs`], [`Kernel::F32Runs`]): images within their bound of the
    /// scalar walker's, not bit for bit.
    pub fn is_runs(self) -> bool {
        matches!(self.resolve(), Kernel::F64Runs | Kernel::F32Runs)
    }

    /// Whether the kernel's projections are the scalar walker's images bit for bit: the
    /// scalar walker and the `f64` packet kernels (not `auto`, which renders most images
    /// with [`Kernel::F64Runs`]).
    pub fn images_bit_for_bit(self) -> bool {
        self != Kernel::Auto && self.is_double() && !self.is_runs()
    }
}

/// What a walk does for each kind of kernel: the scalar walker, or packets in lanes of
/// `L` ([`Kernel::dispatch`], the one place that maps kernels to lane types).
pub(crate) trait ForKernel {
    /// What the walk returns.
    type Output;
    /// With the scalar walker.
    fn scalar(self) -> Self::Output;
    /// With packets of `L::WIDTH` rays in lanes of `L`.
    fn packets<L: Lanes>(self) -> Self::Output;
}

impl Kernel {
    /// Runs `walk` with this kernel (`Auto` resolved for the build).
    #[inline(always)]
    pub(crate) fn dispatch<F: ForKernel>(self, walk: F) -> F::Output {
        match self.resolve() {
            Kernel::F64x4 => walk.packets::<f64x4>(),
            Kernel::F32x8 => walk.packets::<f32x8>(),
            Kernel::F64x8 => walk.packets::<f64x8>(),
            Kernel::F32x16 => walk.packets::<f32x16>(),
            Kernel::F64Runs => walk.packets::<RegisterF64>(),
            Kernel::F32Runs => walk.packets::<RegisterF32>(),
            Kernel::Scalar | Kernel::Auto => walk.scalar(),
        }
    }
}

impl fmt::Display for Kernel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A kernel name that no kernel of this build has ([`Kernel`]'s `FromStr`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownKernel(pub String);

impl fmt::Display for UnknownKernel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names: Vec<&str> = Kernel::ALL.iter().map(|k| k.name()).collect();
        write!(
            f,
            "unknown kernel '{}' (expected one of: {})",
            self.0,
            names.join(", ")
        )
    }
}

impl std::error::Error for UnknownKernel {}

impl FromStr for Kernel {
    type Err = UnknownKernel;

    /// The kernel called `name` ([`Kernel::name`]).
    fn from_str(name: &str) -> Result<Self, UnknownKernel> {
        Kernel::ALL
            .iter()
            .copied()
            .find(|k| k.name() == name)
            .ok_or_else(|| UnknownKernel(name.to_string()))
    }
}
