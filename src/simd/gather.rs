//! Table lookups for every lane at once: one hardware gather instruction where the build
//! has it (AVX2 for 4 x f64 and 8 x f32, AVX-512 for 8 x f64 and 16 x f32; without
//! AVX-512 the wide types gather in two AVX2 halves), a load per lane elsewhere.
//!
//! Indices are lanes holding whole numbers. Every lookup is clamped into the table, so a
//! lane holding anything else (an inactive lane, NaN, a negative or huge value) reads some
//! entry of the table: which one is unspecified, but never out of bounds.
//!
//! The gather intrinsics take a raw pointer (and `std::arch` intrinsics are `unsafe` to
//! call; the crate's other `unsafe` code builds visits in registers, `output.rs`, and lets
//! their buffer be read as `Visit`s, `voxel.rs`). Each block here is sound for the same two
//! reasons, written beside it: the instruction set is enabled at compile time (the block
//! is behind its `cfg`), and every index is clamped to `0..table.len()` before the gather,
//! so every element loaded lies inside `table`. Lane by lane, the same lookups cost a
//! conversion, a clamp, a load and an insert per lane, which made table lookups the most
//! expensive part of a fan's step.

use wide::{f32x8, f32x16, f64x4, f64x8};

#[cfg(target_arch = "x86_64")]
#[allow(unused_imports)]
use std::arch::x86_64::*;

/// Lane by lane: `table[idx[i]]`, with the index clamped into the table (float-to-integer
/// casts saturate, so negative and NaN lanes read entry 0).
#[inline(always)]
pub(crate) fn lane_by_lane<T: Copy, S: Copy + Default, const W: usize>(
    table: &[T],
    idx: [S; W],
    index: impl Fn(S) -> usize,
    convert: impl Fn(T) -> S,
) -> [S; W] {
    let last = table.len() - 1;
    let mut a = [S::default(); W];
    for (d, k) in a.iter_mut().zip(idx) {
        *d = convert(table[index(k).min(last)]);
    }
    a
}

/// Largest valid index of `table` as an `i32` (tables are far shorter than `i32::MAX`).
#[inline(always)]
#[allow(dead_code)]
fn last_index<T>(table: &[T]) -> i32 {
    debug_assert!(!table.is_empty() && table.len() <= i32::MAX as usize);
    (table.len() - 1) as i32
}

/// The indices of 8 `f32` lanes as `i32`, clamped into `table`'s range.
#[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
#[inline(always)]
fn indices_f32x8<T>(table: &[T], idx: f32x8) -> __m256i {
    let last = last_index(table);
    // SAFETY: AVX2 is enabled at compile time (this function's `cfg`); register
    // operations only.
    unsafe {
        let k = _mm256_cvttps_epi32(bytemuck::cast(idx));
        _mm256_min_epi32(
            _mm256_max_epi32(k, _mm256_setzero_si256()),
            _mm256_set1_epi32(last),
        )
    }
}

/// The indices of 16 `f32` lanes as `i32`, clamped into `table`'s range.
#[cfg(all(target_arch = "x86_64", target_feature = "avx512f"))]
#[inline(always)]
fn indices_f32x16<T>(table: &[T], idx: f32x16) -> __m512i {
    let last = last_index(table);
    // SAFETY: AVX-512F is enabled at compile time (this function's `cfg`); register
    // operations only.
    unsafe {
        let k = _mm512_cvttps_epi32(bytemuck::cast(idx));
        _mm512_min_epi32(
            _mm512_max_epi32(k, _mm512_setzero_si512()),
            _mm512_set1_epi32(last),
        )
    }
}

/// The indices of 4 `f64` lanes as `i32`, clamped into `table`'s range.
#[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
#[inline(always)]
fn indices_f64x4<T>(table: &[T], idx: f64x4) -> __m128i {
    let last = last_index(table);
    // SAFETY: AVX2 is enabled at compile time (this function's `cfg`); register
    // operations only.
    unsafe {
        let k = _mm256_cvttpd_epi32(bytemuck::cast(idx));
        _mm_min_epi32(_mm_max_epi32(k, _mm_setzero_si128()), _mm_set1_epi32(last))
    }
}

/// The indices of 8 `f64` lanes as `i32`, clamped into `table`'s range.
#[cfg(all(target_arch = "x86_64", target_feature = "avx512f"))]
#[inline(always)]
fn indices_f64x8<T>(table: &[T], idx: f64x8) -> __m256i {
    let last = last_index(table);
    // SAFETY: AVX-512F is enabled at compile time (this function's `cfg`); register
    // operations only.
    unsafe {
        let k = _mm512_cvttpd_epi32(bytemuck::cast(idx));
        _mm256_min_epi32(
            _mm256_max_epi32(k, _mm256_setzero_si256()),
            _mm256_set1_epi32(last),
        )
    }
}

/// `table[idx]` for 8 `f32` lanes.
#[inline(always)]
pub(crate) fn gather_f32x8(table: &[f32], idx: f32x8) -> f32x8 {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    {
        let k = indices_f32x8(table, idx);
        // SAFETY: AVX2 is enabled at compile time, and every index is clamped into the
        // table (`indices_f32x8`), so each load reads an element of `table`.
        bytemuck::cast(unsafe { _mm256_i32gather_ps::<4>(table.as_ptr(), k) })
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
    {
        f32x8::new(lane_by_lane(table, idx.to_array(), |k| k as usize, |v| v))
    }
}

/// `table[idx]` for 16 `f32` lanes.
#[inline(always)]
pub(crate) fn gather_f32x16(table: &[f32], idx: f32x16) -> f32x16 {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx512f"))]
    {
        let k = indices_f32x16(table, idx);
        // SAFETY: AVX-512F is enabled at compile time, and every index is clamped into
        // the table (`indices_f32x16`), so each load reads an element of `table`.
        bytemuck::cast(unsafe { _mm512_i32gather_ps::<4>(k, table.as_ptr()) })
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx512f")))]
    {
        let [a, b]: [wide::f32x8; 2] = bytemuck::cast(idx);
        bytemuck::cast([gather_f32x8(table, a), gather_f32x8(table, b)])
    }
}

/// `table[idx]` for 4 `f64` lanes.
#[inline(always)]
pub(crate) fn gather_f64x4(table: &[f64], idx: f64x4) -> f64x4 {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    {
        let k = indices_f64x4(table, idx);
        // SAFETY: AVX2 is enabled at compile time, and every index is clamped into the
        // table (`indices_f64x4`), so each load reads an element of `table`.
        bytemuck::cast(unsafe { _mm256_i32gather_pd::<8>(table.as_ptr(), k) })
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
    {
        f64x4::new(lane_by_lane(table, idx.to_array(), |k| k as usize, |v| v))
    }
}

/// `table[idx]` for 8 `f64` lanes.
#[inline(always)]
pub(crate) fn gather_f64x8(table: &[f64], idx: f64x8) -> f64x8 {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx512f"))]
    {
        let k = indices_f64x8(table, idx);
        // SAFETY: AVX-512F is enabled at compile time, and every index is clamped into
        // the table (`indices_f64x8`), so each load reads an element of `table`.
        bytemuck::cast(unsafe { _mm512_i32gather_pd::<8>(k, table.as_ptr()) })
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx512f")))]
    {
        let [a, b]: [wide::f64x4; 2] = bytemuck::cast(idx);
        bytemuck::cast([gather_f64x4(table, a), gather_f64x4(table, b)])
    }
}

/// `table[idx]` for 4 `f64` lanes from an `f32` table (each value converted exactly).
#[inline(always)]
pub(crate) fn gather_f32_as_f64x4(table: &[f32], idx: f64x4) -> f64x4 {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    {
        let k = indices_f64x4(table, idx);
        // SAFETY: AVX2 is enabled at compile time, and every index is clamped into the
        // table (`indices_f64x4`), so each load reads an element of `table`.
        bytemuck::cast(unsafe { _mm256_cvtps_pd(_mm_i32gather_ps::<4>(table.as_ptr(), k)) })
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
    {
        f64x4::new(lane_by_lane(
            table,
            idx.to_array(),
            |k| k as usize,
            f64::from,
        ))
    }
}

/// `table[idx]` for 8 `f64` lanes from an `f32` table (each value converted exactly).
#[inline(always)]
pub(crate) fn gather_f32_as_f64x8(table: &[f32], idx: f64x8) -> f64x8 {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx512f"))]
    {
        let k = indices_f64x8(table, idx);
        // SAFETY: AVX-512F is enabled at compile time, and every index is clamped into
        // the table (`indices_f64x8`), so each load reads an element of `table`.
        bytemuck::cast(unsafe { _mm512_cvtps_pd(_mm256_i32gather_ps::<4>(table.as_ptr(), k)) })
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx512f")))]
    {
        let [a, b]: [wide::f64x4; 2] = bytemuck::cast(idx);
        bytemuck::cast([gather_f32_as_f64x4(table, a), gather_f32_as_f64x4(table, b)])
    }
}

/// `table[idx]` for the 8 `f64` lanes set in `mask`, `src` in the others.
#[inline(always)]
pub(crate) fn gather_where_f64x8(table: &[f64], idx: f64x8, mask: f64x8, src: f64x8) -> f64x8 {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx512f"))]
    {
        let k = indices_f64x8(table, idx);
        // SAFETY: AVX-512F is enabled at compile time, and every index is clamped into
        // the table (`indices_f64x8`), so each load reads an element of `table`.
        bytemuck::cast(unsafe {
            let m = mask.to_bitmask() as u8;
            _mm512_mask_i32gather_pd::<8>(bytemuck::cast(src), m, k, table.as_ptr())
        })
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx512f")))]
    {
        wide::Select::select(mask, gather_f64x8(table, idx), src)
    }
}

/// `table[idx]` for the 16 `f32` lanes set in `mask`, `src` in the others.
#[inline(always)]
pub(crate) fn gather_where_f32x16(table: &[f32], idx: f32x16, mask: f32x16, src: f32x16) -> f32x16 {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx512f"))]
    {
        let k = indices_f32x16(table, idx);
        // SAFETY: AVX-512F is enabled at compile time, and every index is clamped into
        // the table (`indices_f32x16`), so each load reads an element of `table`.
        bytemuck::cast(unsafe {
            let m = mask.to_bitmask() as u16;
            _mm512_mask_i32gather_ps::<4>(bytemuck::cast(src), m, k, table.as_ptr())
        })
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx512f")))]
    {
        wide::Select::select(mask, gather_f32x16(table, idx), src)
    }
}
