//! Where a packet writes its visits: one region per lane in a flat buffer.
//!
//! The step loop writes a visit for every lane in every step that changes some lane's
//! voxel, and keeps only those that count ([`LaneVisits::put_step`] with `keep`), so it
//! needs no branch per lane; a single lane appends with [`LaneVisits::push`]. Each such step needs one free slot per lane: [`LaneVisits::make_room`] grows the
//! buffer when the lanes could be full. The buffer is reused from packet to packet.

use super::sink::{LaneSink, PacketStep};
use crate::simd::MAX_LANES;
use crate::voxel::Visit;

/// A visit as the four 64-bit words of its `repr(C)` layout: radial and polar index, the
/// azimuthal index (and padding), `t_enter`, `t_exit`. The buffer holds words so that a
/// step can write each lane's visit as one 32-byte vector; it is read back as `Visit`s
/// (any 32 bytes are a valid `Visit`).
type Words = [u64; 4];

/// The words of `v` (see [`Words`]).
#[inline(always)]
fn words(v: &Visit) -> Words {
    let [r, p, a] = v.index.to_array().map(u32::to_ne_bytes);
    let pair = |lo: [u8; 4], hi: [u8; 4]| {
        u64::from_ne_bytes([lo[0], lo[1], lo[2], lo[3], hi[0], hi[1], hi[2], hi[3]])
    };
    [
        pair(r, p),
        pair(a, [0; 4]),
        v.t_enter.to_bits(),
        v.t_exit.to_bits(),
    ]
}

/// The visits of the lanes of one packet.
#[derive(Debug)]
pub(crate) struct LaneVisits {
    /// Lane `i` owns `buf[i * stride..i * stride + cap]`.
    buf: Vec<Words>,
    cap: usize,
    /// `cap` plus two: an odd number of cache lines between lanes, so that the lanes'
    /// current slots do not compete for the same cache sets.
    stride: usize,
    /// Index in `buf` of each lane's next slot (`lane * stride` plus its visit count).
    next: [usize; MAX_LANES],
    /// Slots handed out per lane since the last `clear` (at least every lane's count).
    handed: usize,
}

impl Default for LaneVisits {
    fn default() -> Self {
        LaneVisits {
            buf: Vec::new(),
            cap: 0,
            stride: 0,
            next: [0; MAX_LANES],
            handed: 0,
        }
    }
}

impl LaneVisits {
    /// Empties every lane (keeping the memory).
    pub fn clear(&mut self) {
        self.next = std::array::from_fn(|lane| lane * self.stride);
        self.handed = 0;
    }

    /// Number of visits lane `lane` holds.
    #[inline(always)]
    pub fn count(&self, lane: usize) -> usize {
        self.next[lane] - lane * self.stride
    }

    /// Makes sure every lane has room for one more visit.
    #[inline(always)]
    pub fn make_room(&mut self) {
        if self.handed == self.cap {
            self.grow();
        }
        self.handed += 1;
    }

    #[cold]
    fn grow(&mut self) {
        let cap = (self.cap * 2).max(64);
        let stride = cap + 2;
        let mut buf = vec![[0; 4]; stride * MAX_LANES];
        for lane in 0..MAX_LANES {
            let (old, n) = (lane * self.stride, self.count(lane));
            buf[lane * stride..lane * stride + n].copy_from_slice(&self.buf[old..old + n]);
            self.next[lane] = lane * stride + n;
        }
        self.buf = buf;
        self.cap = cap;
        self.stride = stride;
    }

    /// Appends `visit` to lane `lane` alone (growing the buffer if that lane is full).
    #[inline]
    pub fn push(&mut self, lane: usize, visit: Visit) {
        if self.count(lane) == self.cap {
            self.grow();
        }
        let at = self.next[lane];
        self.buf[at] = words(&visit);
        self.next[lane] = at + 1;
        self.handed = self.handed.max(self.count(lane));
    }

    /// Writes one step of the first `width` lanes: lane `i` gets the visit of voxel
    /// `bins[..][i]` from `t_enter[i]` to `t_exit[i]`, kept where bit `i` of `keep` is set
    /// (a slot must have been made by [`LaneVisits::make_room`]).
    #[inline(always)]
    pub fn put_step(&mut self, step: &PacketStep<'_>) {
        let PacketStep {
            width,
            keep,
            bins,
            t_enter,
            t_exit,
        } = *step;
        debug_assert!(width.is_multiple_of(4) && width <= MAX_LANES);
        #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
        {
            // The lanes in groups of four.
            let quads = |b: &[i32; MAX_LANES]| -> [[i32; 4]; MAX_LANES / 4] { bytemuck::cast(*b) };
            let (r, p, a) = (quads(&bins[0]), quads(&bins[1]), quads(&bins[2]));
            let t0: [[f64; 4]; MAX_LANES / 4] = bytemuck::cast(*t_enter);
            let t1: [[f64; 4]; MAX_LANES / 4] = bytemuck::cast(*t_exit);
            // With AVX-512, eight lanes at a time (fewer shuffles per visit). The store loop
            // is written out for each group size: a shared helper taking the records by
            // value compiled far slower (docs/performance-notes.md).
            #[cfg(target_feature = "avx512f")]
            let first_quad = {
                let octs =
                    |b: &[i32; MAX_LANES]| -> [[i32; 8]; MAX_LANES / 8] { bytemuck::cast(*b) };
                let (r, p, a) = (octs(&bins[0]), octs(&bins[1]), octs(&bins[2]));
                let t0: [[f64; 8]; MAX_LANES / 8] = bytemuck::cast(*t_enter);
                let t1: [[f64; 8]; MAX_LANES / 8] = bytemuck::cast(*t_exit);
                for o in 0..(width / 8).min(MAX_LANES / 8) {
                    let records = records8(r[o], p[o], a[o], t0[o], t1[o]);
                    for (k, record) in records.into_iter().enumerate() {
                        let i = 8 * o + k;
                        let at = self.next[i];
                        self.buf[at] = record;
                        self.next[i] = at + ((keep >> i) & 1) as usize;
                    }
                }
                2 * (width / 8)
            };
            #[cfg(not(target_feature = "avx512f"))]
            let first_quad = 0;
            for q in first_quad..(width / 4).min(MAX_LANES / 4) {
                let records = records4(r[q], p[q], a[q], t0[q], t1[q]);
                for (k, record) in records.into_iter().enumerate() {
                    let i = 4 * q + k;
                    let at = self.next[i];
                    self.buf[at] = record;
                    self.next[i] = at + ((keep >> i) & 1) as usize;
                }
            }
        }
        #[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
        for i in 0..width {
            let at = self.next[i];
            self.buf[at] = words(&Visit {
                index: crate::voxel::VoxelIndex::new(
                    bins[0][i] as u32,
                    bins[1][i] as u32,
                    bins[2][i] as u32,
                ),
                t_enter: t_enter[i],
                t_exit: t_exit[i],
            });
            self.next[i] = at + ((keep >> i) & 1) as usize;
        }
    }

    /// The visits of lane `lane`, in order.
    pub fn lane(&self, lane: usize) -> &[Visit] {
        bytemuck::cast_slice(&self.buf[lane * self.stride..self.next[lane]])
    }

    /// Joins lane `lane`'s visit `k` to its visit `k - 1` if it continues it (the same
    /// voxel, entered when that one was left), so that the lane's visits stay maximal
    /// (SPEC section 2); returns whether it did (never where the lane has no visit `k`).
    pub fn join_at(&mut self, lane: usize, k: usize) -> bool {
        if k == 0 || k >= self.count(lane) {
            return false;
        }
        let at = lane * self.stride + k;
        let (a, b): (Visit, Visit) = (
            bytemuck::cast(self.buf[at - 1]),
            bytemuck::cast(self.buf[at]),
        );
        if a.index != b.index || a.t_exit != b.t_enter {
            return false;
        }
        self.buf[at - 1] = words(&Visit {
            t_exit: b.t_exit,
            ..a
        });
        let end = self.next[lane];
        self.buf.copy_within(at + 1..end, at);
        self.next[lane] = end - 1;
        true
    }
}

/// The packet walker stores every lane's visits here (the inherent methods, inlined).
impl LaneSink for LaneVisits {
    #[inline(always)]
    fn clear(&mut self) {
        LaneVisits::clear(self)
    }
    #[inline(always)]
    fn make_room(&mut self) {
        LaneVisits::make_room(self)
    }
    #[inline(always)]
    fn push(&mut self, lane: usize, visit: Visit) {
        LaneVisits::push(self, lane, visit)
    }
    #[inline(always)]
    fn put_step(&mut self, step: &PacketStep<'_>) {
        LaneVisits::put_step(self, step)
    }
    #[inline(always)]
    fn count(&self, lane: usize) -> usize {
        LaneVisits::count(self, lane)
    }
    #[inline(always)]
    fn join_at(&mut self, lane: usize, k: usize) -> bool {
        LaneVisits::join_at(self, lane, k)
    }
}

/// The visits of eight lanes of one step as their [`Words`], built in AVX-512 registers:
/// indices widened and paired, then the words of each pair of lanes gathered by two-source
/// permutations (two visits per register).
#[cfg(all(target_arch = "x86_64", target_feature = "avx512f"))]
#[inline(always)]
#[allow(unsafe_code)]
fn records8(
    r: [i32; 8],
    p: [i32; 8],
    a: [i32; 8],
    t_enter: [f64; 8],
    t_exit: [f64; 8],
) -> [Words; 8] {
    use bytemuck::cast;
    use std::arch::x86_64::*;
    // SAFETY: AVX-512F is enabled at compile time; these intrinsics only combine register
    // values (no memory is touched).
    let pairs: [__m512i; 4] = unsafe {
        let r = _mm512_cvtepu32_epi64(cast(r));
        let p = _mm512_cvtepu32_epi64(cast(p));
        let a = _mm512_cvtepu32_epi64(cast(a));
        let index = _mm512_or_si512(r, _mm512_slli_epi64::<32>(p));
        let (t0, t1): (__m512i, __m512i) = (cast(t_enter), cast(t_exit));
        // 128-bit chunk c holds lane 2c's words (even) or lane 2c + 1's (odd).
        let index_even = _mm512_unpacklo_epi64(index, a);
        let index_odd = _mm512_unpackhi_epi64(index, a);
        let times_even = _mm512_unpacklo_epi64(t0, t1);
        let times_odd = _mm512_unpackhi_epi64(t0, t1);
        // Chunks 0 and 1 (or 2 and 3) of the index words, each followed by the same chunk
        // of the time words: two whole visits.
        let low = _mm512_set_epi64(11, 10, 3, 2, 9, 8, 1, 0);
        let high = _mm512_set_epi64(15, 14, 7, 6, 13, 12, 5, 4);
        [
            _mm512_permutex2var_epi64(index_even, low, times_even),
            _mm512_permutex2var_epi64(index_odd, low, times_odd),
            _mm512_permutex2var_epi64(index_even, high, times_even),
            _mm512_permutex2var_epi64(index_odd, high, times_odd),
        ]
    };
    let [l02, l13, l46, l57]: [[Words; 2]; 4] = pairs.map(cast);
    [
        l02[0], l13[0], l02[1], l13[1], l46[0], l57[0], l46[1], l57[1],
    ]
}

/// The visits of four lanes of one step as their [`Words`], built in AVX2 registers:
/// indices widened and paired, then a 4 x 4 transposition of the four words.
#[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
#[inline(always)]
#[allow(unsafe_code)]
fn records4(
    r: [i32; 4],
    p: [i32; 4],
    a: [i32; 4],
    t_enter: [f64; 4],
    t_exit: [f64; 4],
) -> [Words; 4] {
    use bytemuck::cast;
    use std::arch::x86_64::*;
    // SAFETY: AVX2 is enabled at compile time; these intrinsics only combine register
    // values (no memory is touched).
    let records = unsafe {
        let r = _mm256_cvtepu32_epi64(cast(r));
        let p = _mm256_cvtepu32_epi64(cast(p));
        let a = _mm256_cvtepu32_epi64(cast(a));
        let index = _mm256_or_si256(r, _mm256_slli_epi64::<32>(p));
        let (t0, t1): (__m256i, __m256i) = (cast(t_enter), cast(t_exit));
        // Lanes 0 and 2 in the low words of each half, lanes 1 and 3 in the high ones.
        let index_even = _mm256_unpacklo_epi64(index, a);
        let index_odd = _mm256_unpackhi_epi64(index, a);
        let times_even = _mm256_unpacklo_epi64(t0, t1);
        let times_odd = _mm256_unpackhi_epi64(t0, t1);
        [
            _mm256_permute2x128_si256::<0x20>(index_even, times_even),
            _mm256_permute2x128_si256::<0x20>(index_odd, times_odd),
            _mm256_permute2x128_si256::<0x31>(index_even, times_even),
            _mm256_permute2x128_si256::<0x31>(index_odd, times_odd),
        ]
    };
    records.map(bytemuck::cast::<__m256i, Words>)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::voxel::VoxelIndex;

    fn visit(k: u32) -> Visit {
        Visit {
            index: VoxelIndex::new(k, 0, 0),
            t_enter: k as f64,
            t_exit: k as f64 + 1.0,
        }
    }

    #[test]
    fn a_visit_continuing_the_one_before_joins_it() {
        let v = |k: u32, t0: f64, t1: f64| Visit {
            index: VoxelIndex::new(k, 1, 2),
            t_enter: t0,
            t_exit: t1,
        };
        let mut out = LaneVisits::default();
        out.clear();
        // Voxel 5 in two touching parts, after a visit of 4 that 5 touches too; a gap;
        // 5 again; 6 touching it.
        let visits = [
            v(4, -1.0, 0.0),
            v(5, 0.0, 1.0),
            v(5, 1.0, 2.0),
            v(5, 3.0, 4.0),
            v(6, 4.0, 5.0),
        ];
        for visit in visits {
            out.push(1, visit);
        }
        for k in [0, 1, 3, 4, 5] {
            assert!(!out.join_at(1, k), "visit {k}");
        }
        assert!(!out.join_at(0, 1), "an empty lane");
        assert_eq!(out.lane(1), &visits, "nothing joined");
        assert!(out.join_at(1, 2));
        let joined = [
            v(4, -1.0, 0.0),
            v(5, 0.0, 2.0),
            v(5, 3.0, 4.0),
            v(6, 4.0, 5.0),
        ];
        assert_eq!(out.lane(1), &joined);
        // The lane goes on after the joined visit.
        out.push(1, v(7, 5.0, 6.0));
        assert_eq!(out.lane(1).last(), Some(&v(7, 5.0, 6.0)));
        assert_eq!(out.lane(1).len(), 5);
    }

    #[test]
    fn lanes_keep_their_visits_in_order_across_growth() {
        let mut out = LaneVisits::default();
        for round in 0..2 {
            out.clear();
            for k in 0..300u32 {
                // Lane `lane` keeps every visit whose number is a multiple of lane + 1.
                let keep = (0..MAX_LANES)
                    .filter(|&lane| k % (lane as u32 + 1) == 0)
                    .fold(0u32, |m, lane| m | 1 << lane);
                let bins = [[k as i32; MAX_LANES], [0; MAX_LANES], [0; MAX_LANES]];
                let enter = [k as f64; MAX_LANES];
                let exit = [k as f64 + 1.0; MAX_LANES];
                out.make_room();
                out.put_step(&PacketStep {
                    width: MAX_LANES,
                    keep,
                    bins: &bins,
                    t_enter: &enter,
                    t_exit: &exit,
                });
            }
            // One lane alone goes on past the capacity: the buffer grows for it.
            for k in 300..700u32 {
                out.push(3, visit(k));
            }
            for lane in 0..MAX_LANES {
                let mut want: Vec<Visit> = (0..300u32)
                    .filter(|k| k % (lane as u32 + 1) == 0)
                    .map(visit)
                    .collect();
                if lane == 3 {
                    want.extend((300..700u32).map(visit));
                }
                assert_eq!(out.lane(lane), &want[..], "round {round}, lane {lane}");
            }
        }
    }
}
