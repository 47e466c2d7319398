//! Voxel indices and visits, in native and seed indexing.

/// A voxel in native indexing: radial shell `0` is the innermost, angular bins count from
/// the lowest edge, all 0-based, so `field[[radial, polar, azimuthal]]` addresses a data cube.
/// `#[repr(C)]`: three `u32`, for hosts that read the batch output directly.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(C)]
pub struct VoxelIndex {
    /// Radial shell, 0 = innermost.
    pub radial: u32,
    /// Polar bin (seed: x-y angle; physics: theta).
    pub polar: u32,
    /// Azimuthal bin (seed: x-z angle; physics: phi).
    pub azimuthal: u32,
}

impl VoxelIndex {
    /// A native index.
    pub fn new(radial: u32, polar: u32, azimuthal: u32) -> Self {
        VoxelIndex {
            radial,
            polar,
            azimuthal,
        }
    }

    /// The seed document's indexing `[N - radial, polar, azimuthal]` for a grid with
    /// `n_radial` shells (1 = outermost shell).
    pub fn to_seed(self, n_radial: u32) -> [u32; 3] {
        [n_radial - self.radial, self.polar, self.azimuthal]
    }

    /// The inverse of [`VoxelIndex::to_seed`].
    pub fn from_seed(seed: [u32; 3], n_radial: u32) -> Self {
        VoxelIndex::new(n_radial - seed[0], seed[1], seed[2])
    }

    /// As an array `[radial, polar, azimuthal]`.
    pub fn to_array(self) -> [u32; 3] {
        [self.radial, self.polar, self.azimuthal]
    }
}

/// How voxel indices are numbered in output.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Indexing {
    /// [`VoxelIndex`] as is.
    Native,
    /// The seed document's numbering, see [`VoxelIndex::to_seed`].
    Seed,
}

/// One maximal interval of the ray inside one voxel. `#[repr(C)]`: the index (12 bytes),
/// 4 bytes of padding, then `t_enter` and `t_exit` (32 bytes in all).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct Visit {
    /// The voxel (native indexing).
    pub index: VoxelIndex,
    /// Time the ray enters the voxel (or `t_begin`).
    pub t_enter: f64,
    /// Time the ray leaves the voxel (or `t_end`); strictly greater than `t_enter`.
    pub t_exit: f64,
}

// SAFETY: `Visit` is `repr(C)` and holds only `u32`s and `f64`s, for which every bit
// pattern is a value (its padding holds none), so any 32 bytes are a valid `Visit` and all
// zeros are one. The packet kernels write visits as 64-bit words and read them back as
// `Visit`s through these.
#[allow(unsafe_code)]
unsafe impl bytemuck::Zeroable for Visit {}
#[allow(unsafe_code)]
unsafe impl bytemuck::AnyBitPattern for Visit {}

impl Visit {
    /// Length of the interval in time units (`t_exit - t_enter`).
    pub fn dt(&self) -> f64 {
        self.t_exit - self.t_enter
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_indexing_round_trips() {
        let v = VoxelIndex::new(0, 3, 7);
        assert_eq!(v.to_seed(4), [4, 3, 7]);
        assert_eq!(VoxelIndex::new(3, 0, 0).to_seed(4), [1, 0, 0]);
        assert_eq!(VoxelIndex::from_seed(v.to_seed(4), 4), v);
    }
}
