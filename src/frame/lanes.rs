//! A packet's frames in lanes: every ray's local frame and start ([`prepare`]), computed
//! for a group of lanes at once in `f64` by the same code as one ray's, so that each lane
//! gets exactly the scalar result. The few lanes that need one of the scalar special cases
//! (a frame out of range, a chord below the time resolution, times that overflow) are
//! prepared lane by lane by the scalar code.

use super::{Clip, DirectionTerms, GridFrame, LocalRay, Prepared, prepare_with, tolerance};
use crate::lanewise::{Lanewise, no_index_pairs, no_indices};
use crate::ray::{Ray, WalkError};
use crate::simd::exact::{PLAIN_POW2, pow2};
use crate::simd::{Lanes, MAX_LANES, lanes_of};

/// The widest lanes for the set-up of packets of eight lanes or more: `f64x8` where
/// AVX-512 is compiled in (`f64x4` elsewhere, whose halves are as fast). Packets of four
/// lanes use `f64x4`.
#[cfg(target_feature = "avx512f")]
pub(crate) type Wide = wide::f64x8;
/// The widest lanes for the set-up of packets of eight lanes or more: `f64x8` where
/// AVX-512 is compiled in (`f64x4` elsewhere, whose halves are as fast). Packets of four
/// lanes use `f64x4`.
#[cfg(not(target_feature = "avx512f"))]
pub(crate) type Wide = wide::f64x4;

/// One value per lane of a packet.
pub(crate) type Column = [f64; MAX_LANES];

/// The prepared walks of a packet's lanes, a column per field (lane `i` of each): what
/// [`Prepared`] holds for one ray, kept in this form so that lanes load their fields as
/// vectors and only the lanes that need the scalar code build a [`Prepared`].
pub(crate) struct Frames {
    /// The walks (masks as bits: bit `i` for lane `i`).
    pub walk: Prepared<Column, u32>,
    /// The lanes with a walk to do; the fields of the others mean nothing.
    pub live: u32,
    /// Number of lanes in the packet.
    pub count: usize,
}

impl Frames {
    /// No lane live yet, of a packet of `count` lanes.
    fn new(count: usize) -> Self {
        let zero = LocalRay {
            foot: [0.0; 3],
            dir: [0.0; 3],
            a: 1.0,
            inv_len: 1.0,
            b: 0.0,
            s_closest: 0.0,
            h: 0.0,
        };
        let none = Prepared {
            local: zero,
            tau_closest: 0.0,
            time_scale: 1.0,
            s_start: 0.0,
            starts_at_begin: false,
            s_end: 0.0,
            tol: 0.0,
            t_begin: 0.0,
            t_end: 0.0,
        };
        Frames {
            walk: none.map(|&x| [x; MAX_LANES], no_indices, |_| 0),
            live: 0,
            count,
        }
    }

    /// Lane `i`'s prepared walk (meaningful for a live lane).
    pub fn prepared(&self, i: usize) -> Prepared<f64> {
        self.walk
            .map(|c| c[i], no_indices, |bits| bits & (1 << i) != 0)
    }

    /// The walks of the `G::WIDTH` lanes from lane `o` on, as lanes of `G`.
    #[inline(always)]
    pub fn group<G: Lanes>(&self, o: usize) -> Prepared<G, G> {
        self.walk
            .map(|c| G::load(&c[o..]), no_indices, |bits| G::mask(bits >> o))
    }

    /// The live lanes among the `G::WIDTH` lanes from lane `o` on (bit 0: lane `o`).
    #[inline(always)]
    pub fn live_in<G: Lanes>(&self, o: usize) -> u32 {
        (self.live >> o) & ((1u32 << G::WIDTH) - 1)
    }

    /// Lane `i` takes the walk `p` (and is made live).
    fn set(&mut self, i: usize, p: &Prepared<f64>) {
        self.walk.zip_with(
            p,
            |c, &x| c[i] = x,
            no_index_pairs,
            |bits, &b| *bits |= u32::from(b) << i,
        );
        self.live |= 1 << i;
    }

    /// The lanes of `walks` (bits from lane `o` on) take the walks `p` of a group.
    #[inline(always)]
    fn set_group<G: Lanes>(&mut self, o: usize, walks: u32, p: &Prepared<G, G>) {
        let m = G::mask(walks);
        self.walk.zip_with(
            p,
            |c, &x| x.store_where(m, &mut c[o..]),
            no_index_pairs,
            |bits, &b| *bits |= (G::bits(b) & walks) << o,
        );
        self.live |= walks << o;
    }
}

/// Validates each of `rays` and prepares its walk into lane `i` of the frames (not live if
/// it visits nothing), its result in `status[i]`: what [`prepare`] gives, for every lane.
/// The orthographic packet's rays (`shared`) have one direction's terms.
///
/// [`prepare`]: super::prepare
pub(crate) fn frames<G: Lanes>(
    grid: &GridFrame,
    rays: &[Ray],
    shared: Option<&DirectionTerms>,
    status: &mut [Result<(), WalkError>],
) -> Frames {
    let mut fr = Frames::new(rays.len());
    // The rays' fields, lane by lane: origins relative to the centre, the directions'
    // terms, the time range and the power-of-two time scales.
    let mut rel = [[0.0; MAX_LANES]; 3];
    let mut dir = [[0.0; MAX_LANES]; 3];
    let (mut a, mut inv_len) = ([1.0; MAX_LANES], [1.0; MAX_LANES]);
    let (mut time_scale, mut to_local) = ([1.0; MAX_LANES], [1.0; MAX_LANES]);
    let (mut t_begin, mut t_end) = ([0.0; MAX_LANES], [0.0; MAX_LANES]);
    // Lanes to compute in groups; the others go the scalar way.
    let mut grouped = 0u32;
    let mut scalar = 0u32;
    let scale_in_range = PLAIN_POW2.contains(&grid.scale_exp);
    let terms_of = |ray: &Ray| match shared {
        Some(t) => *t,
        None => DirectionTerms::new(grid, ray.direction),
    };
    for (i, ray) in rays.iter().enumerate() {
        status[i] = ray.validate();
        if status[i].is_err() {
            continue;
        }
        let terms = terms_of(ray);
        if !(scale_in_range && terms.in_range()) {
            scalar |= 1 << i;
            continue;
        }
        let r = (ray.origin - grid.center).to_array();
        let d = terms.dir.to_array();
        for k in 0..3 {
            rel[k][i] = r[k];
            dir[k][i] = d[k];
        }
        (a[i], inv_len[i]) = (terms.a, terms.inv_len);
        (time_scale[i], to_local[i]) = (terms.time_scale, terms.to_local);
        (t_begin[i], t_end[i]) = (ray.t_begin, ray.t_end);
        grouped |= 1 << i;
    }
    for o in (0..rays.len()).step_by(G::WIDTH) {
        let at = |x: &Column| G::load(&x[o..]);
        let group_bits = (grouped >> o) & ((1u32 << G::WIDTH) - 1);
        if group_bits == 0 {
            continue;
        }
        // `scale_pow2(x, ks)` is this one multiplication for an exponent within +-1000.
        let scale = G::splat(pow2(grid.scale_exp));
        let q = [
            at(&rel[0]) * scale,
            at(&rel[1]) * scale,
            at(&rel[2]) * scale,
        ];
        let d = [at(&dir[0]), at(&dir[1]), at(&dir[2])];
        let (local, tau_closest) = LocalRay::new(q, d, at(&a), at(&inv_len));
        let finite = q[0].is_finite()
            & q[1].is_finite()
            & q[2].is_finite()
            & local.foot[0].is_finite()
            & local.foot[1].is_finite()
            & local.foot[2].is_finite()
            & tau_closest.is_finite();
        let tol = tolerance(grid, local.inv_len, tau_closest);
        let (ts, to) = (at(&time_scale), at(&to_local));
        let (begin, end) = (at(&t_begin), at(&t_end));
        let clip = Clip::new(grid, &local, [tau_closest, tol, ts], [begin * to, end * to]);
        // Out of range, the chord below the time resolution, or times that overflow (each
        // an error): the scalar way.
        let error = !finite | (!clip.miss & (clip.unresolved | (!clip.empty & clip.overflow)));
        let odd = G::bits(error) & group_bits;
        scalar |= odd << o;
        let walks = group_bits & !odd & G::bits(!clip.miss & !clip.empty);
        if walks == 0 {
            continue;
        }
        let walk = Prepared {
            local,
            tau_closest,
            time_scale: ts,
            s_start: clip.s_start,
            starts_at_begin: clip.starts_at_begin,
            s_end: clip.s_end,
            tol,
            t_begin: begin,
            t_end: end,
        };
        fr.set_group(o, walks, &walk);
    }
    for i in lanes_of(scalar) {
        let ray = &rays[i];
        status[i] = prepare_with(grid, ray, &terms_of(ray)).map(|p| {
            if let Some(p) = &p {
                fr.set(i, p);
            }
        });
    }
    fr
}
