//! The kernels the comparisons run, taken from `Kernel::CONCRETE`, and walks compared bit
//! for bit.

use spherical_traversal::{Csr, Kernel, Visit};

/// The packet kernels in `f64` lanes: the scalar walker's visits bit for bit.
pub fn f64_packet_kernels() -> Vec<Kernel> {
    Kernel::CONCRETE
        .iter()
        .copied()
        .filter(|k| *k != Kernel::Scalar && k.is_double() && !k.is_runs())
        .collect()
}

/// The packet kernels in `f32` lanes: the scalar walker's voxels, times within their bound.
pub fn f32_packet_kernels() -> Vec<Kernel> {
    Kernel::CONCRETE
        .iter()
        .copied()
        .filter(|k| !k.is_double() && !k.is_runs())
        .collect()
}

/// Every visit's index and the bits of its times: walks compared with `assert_eq!` show
/// where they differ.
pub fn bits(visits: &[Visit]) -> Vec<([u32; 3], u64, u64)> {
    visits
        .iter()
        .map(|v| (v.index.to_array(), v.t_enter.to_bits(), v.t_exit.to_bits()))
        .collect()
}

/// Whether two walks are the same, bit for bit.
pub fn same_bits(a: &[Visit], b: &[Visit]) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|(x, y)| {
            x.index == y.index
                && x.t_enter.to_bits() == y.t_enter.to_bits()
                && x.t_exit.to_bits() == y.t_exit.to_bits()
        })
}

/// Whether two batch results are the same, bit for bit.
pub fn same_csr_bits(a: &Csr, b: &Csr) -> bool {
    a.offsets == b.offsets && a.errors == b.errors && same_bits(&a.visits, &b.visits)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_lists_hold_the_packet_kernels_of_each_precision() {
        assert_eq!(f64_packet_kernels(), [Kernel::F64x4, Kernel::F64x8]);
        assert_eq!(f32_packet_kernels(), [Kernel::F32x8, Kernel::F32x16]);
    }
}
