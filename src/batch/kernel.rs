//! The kernels a batch can run, by name.

use crate::grid::SphericalGrid;
use std::fmt;
use std::str::FromStr;

/// Which walker a batch runs.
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
    /// The fastest kernel of this build that reproduces the scalar walker bit for bit
    /// ([`Kernel::resolve`]): `f64x8` where it is one AVX-512 register (about 1.8 times
    /// the scalar walker on the seed benchmark and on the physics grid, 1.3 times on
    /// incoherent rays in the README's measurements), the scalar walker otherwise (in
    /// AVX2 halves the `f64` packets are no faster than it). Choose an `f32` kernel
    /// explicitly to trade precision for speed.
    Auto,
}

impl Kernel {
    /// Every kernel this build provides, by name.
    pub const ALL: &'static [Kernel] = &[
        Kernel::Scalar,
        Kernel::F64x4,
        Kernel::F32x8,
        Kernel::F64x8,
        Kernel::F32x16,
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

    /// The concrete kernel `Auto` stands for in this build on `grid` (the same for every
    /// grid at present: [`Kernel::resolve`]); others are themselves.
    pub fn resolve_for(self, grid: &SphericalGrid) -> Kernel {
        let _ = grid;
        self.resolve()
    }

    /// Whether the kernel computes in double precision (and so reproduces the scalar
    /// walker bit for bit).
    pub fn is_double(self) -> bool {
        !matches!(self.resolve(), Kernel::F32x8 | Kernel::F32x16)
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
