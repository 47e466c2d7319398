//! A packet's frames in lanes: every ray's local frame and start ([`prepare`]), computed
//! for a group of lanes at once in `f64`, with the scalar operations in the same order,
//! so that each lane gets exactly the scalar result. The few lanes that need one of the
//! scalar special cases (a frame out of range, a chord below the time resolution, times
//! that overflow) are prepared lane by lane by the scalar code.
//!
//! [`prepare`]: super::prepare

use super::{
    DirectionTerms, EVENT_TOLERANCE, GridFrame, LocalRay, Prepared, TIME_RESOLUTION, prepare_into,
};
use crate::ray::{Ray, WalkError};
use crate::simd::exact::{diff_of_products, pow2};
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

/// The prepared walks of a packet's lanes, field by field (lane `i` of each array): what
/// [`Prepared`] holds for one ray, kept in this form so that lanes load their fields as
/// vectors and only the lanes that need the scalar code build a [`Prepared`].
pub(crate) struct Frames {
    pub foot: [[f64; MAX_LANES]; 3],
    pub dir: [[f64; MAX_LANES]; 3],
    pub a: [f64; MAX_LANES],
    pub inv_len: [f64; MAX_LANES],
    pub b: [f64; MAX_LANES],
    pub h: [f64; MAX_LANES],
    pub s_closest: [f64; MAX_LANES],
    pub tau_closest: [f64; MAX_LANES],
    pub time_scale: [f64; MAX_LANES],
    pub s_start: [f64; MAX_LANES],
    pub s_end: [f64; MAX_LANES],
    pub tol: [f64; MAX_LANES],
    pub t_begin: [f64; MAX_LANES],
    pub t_end: [f64; MAX_LANES],
    /// The lanes whose walk starts at `t_begin` itself (rather than at the entry).
    pub starts_at_begin: u32,
    /// The lanes with a walk to do; the fields of the others mean nothing.
    pub live: u32,
    /// Number of lanes in the packet.
    pub count: usize,
}

impl Frames {
    /// No lane live yet, of a packet of `count` lanes.
    fn new(count: usize) -> Self {
        Frames {
            foot: [[0.0; MAX_LANES]; 3],
            dir: [[0.0; MAX_LANES]; 3],
            a: [1.0; MAX_LANES],
            inv_len: [1.0; MAX_LANES],
            b: [0.0; MAX_LANES],
            h: [0.0; MAX_LANES],
            s_closest: [0.0; MAX_LANES],
            tau_closest: [0.0; MAX_LANES],
            time_scale: [1.0; MAX_LANES],
            s_start: [0.0; MAX_LANES],
            s_end: [0.0; MAX_LANES],
            tol: [0.0; MAX_LANES],
            t_begin: [0.0; MAX_LANES],
            t_end: [0.0; MAX_LANES],
            starts_at_begin: 0,
            live: 0,
            count,
        }
    }

    /// Lane `i`'s fields from its prepared walk (and the lane made live).
    fn set(&mut self, i: usize, p: &Prepared) {
        let l = &p.local;
        for (k, (f, d)) in [
            (l.foot.x, l.dir.x),
            (l.foot.y, l.dir.y),
            (l.foot.z, l.dir.z),
        ]
        .into_iter()
        .enumerate()
        {
            self.foot[k][i] = f;
            self.dir[k][i] = d;
        }
        self.a[i] = l.a;
        self.inv_len[i] = l.inv_len;
        self.b[i] = l.b;
        self.h[i] = l.h;
        self.s_closest[i] = l.s_closest;
        self.tau_closest[i] = p.tau_closest;
        self.time_scale[i] = p.time_scale;
        self.s_start[i] = p.s_start;
        self.s_end[i] = p.s_end;
        self.tol[i] = p.tol;
        self.t_begin[i] = p.t_begin;
        self.t_end[i] = p.t_end;
        self.starts_at_begin |= u32::from(p.starts_at_begin) << i;
        self.live |= 1 << i;
    }

    /// Lane `i`'s local ray.
    pub fn local(&self, i: usize) -> LocalRay {
        let v = |x: &[[f64; MAX_LANES]; 3]| glam::DVec3::new(x[0][i], x[1][i], x[2][i]);
        LocalRay {
            foot: v(&self.foot),
            dir: v(&self.dir),
            a: self.a[i],
            inv_len: self.inv_len[i],
            b: self.b[i],
            s_closest: self.s_closest[i],
            h: self.h[i],
        }
    }

    /// Lane `i`'s prepared walk (meaningful for a live lane).
    pub fn prepared(&self, i: usize) -> Prepared {
        Prepared {
            local: self.local(i),
            tau_closest: self.tau_closest[i],
            time_scale: self.time_scale[i],
            s_start: self.s_start[i],
            starts_at_begin: self.starts_at_begin & (1 << i) != 0,
            s_end: self.s_end[i],
            tol: self.tol[i],
            t_begin: self.t_begin[i],
            t_end: self.t_end[i],
        }
    }
}

/// Validates each of `rays` and prepares its walk into lane `i` of the frames (not live if
/// it visits nothing), its result in `status[i]`: what [`prepare_into`] gives, for every
/// lane. The orthographic packet's rays (`shared`) have one direction's terms.
pub(crate) fn frames<G: Lanes>(
    grid: &GridFrame,
    rays: &[Ray],
    shared: Option<&DirectionTerms>,
    status: &mut [Result<(), WalkError>],
) -> Frames {
    let mut fr = Frames::new(rays.len());
    // The rays' fields, lane by lane: origins relative to the centre, the directions'
    // terms, and the power-of-two time scales.
    let mut rel = [[0.0; MAX_LANES]; 3];
    let mut to_local = [1.0; MAX_LANES];
    // Lanes to compute in groups; the others go the scalar way.
    let mut grouped = 0u32;
    let mut scalar = 0u32;
    let center = grid.center;
    let ks = grid.scale_exp;
    let scale_in_range = (-1000..=1000).contains(&ks);
    for (i, ray) in rays.iter().enumerate() {
        status[i] = ray.validate();
        if status[i].is_err() {
            continue;
        }
        let own;
        let terms = match shared {
            Some(t) => t,
            None => {
                own = DirectionTerms::new(grid, ray.direction);
                &own
            }
        };
        if !(scale_in_range && (-1000..=1000).contains(&terms.k_t)) {
            scalar |= 1 << i;
            continue;
        }
        let r = ray.origin - center;
        for (k, (o, d)) in [(r.x, terms.dir.x), (r.y, terms.dir.y), (r.z, terms.dir.z)]
            .into_iter()
            .enumerate()
        {
            rel[k][i] = o;
            fr.dir[k][i] = d;
        }
        fr.a[i] = terms.a;
        fr.inv_len[i] = terms.inv_len;
        // `scale_pow2(t, -exponent(time_scale))` is this one multiplication for an
        // exponent within +-1000.
        fr.time_scale[i] = pow2(terms.k_t);
        to_local[i] = pow2(-terms.k_t);
        fr.t_begin[i] = ray.t_begin;
        fr.t_end[i] = ray.t_end;
        grouped |= 1 << i;
    }
    let outer = grid.outer;
    for o in (0..rays.len()).step_by(G::WIDTH) {
        let at = |x: &[f64; MAX_LANES]| G::load(&x[o..]);
        let group_bits = (grouped >> o) & ((1u32 << G::WIDTH) - 1);
        if group_bits == 0 {
            continue;
        }
        let scale = G::splat(pow2(ks));
        let q = [
            at(&rel[0]) * scale,
            at(&rel[1]) * scale,
            at(&rel[2]) * scale,
        ];
        let d = [at(&fr.dir[0]), at(&fr.dir[1]), at(&fr.dir[2])];
        let (av, il) = (at(&fr.a), at(&fr.inv_len));
        let cross = |u: &[G; 3], v: &[G; 3]| {
            [
                diff_of_products(u[1], v[2], u[2], v[1]),
                diff_of_products(u[2], v[0], u[0], v[2]),
                diff_of_products(u[0], v[1], u[1], v[0]),
            ]
        };
        let dot = |u: &[G; 3], v: &[G; 3]| u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
        let w = cross(&d, &cross(&q, &d));
        let foot = [w[0] / av, w[1] / av, w[2] / av];
        let tau = -dot(&q, &d) / av;
        let finite = q[0].is_finite()
            & q[1].is_finite()
            & q[2].is_finite()
            & foot[0].is_finite()
            & foot[1].is_finite()
            & foot[2].is_finite()
            & tau.is_finite();
        let b = dot(&foot, &d);
        let s_closest = -b / av;
        let h = dot(&foot, &foot).sqrt();
        let tol = G::splat(EVENT_TOLERANCE * outer) * il + G::splat(TIME_RESOLUTION) * tau.abs();
        let r = G::splat(outer);
        let miss = r.le(h);
        let half = ((r - h) * (r + h)).sqrt() * il;
        let (s_in, s_out) = (s_closest - half, s_closest + half);
        let tau_begin = at(&fr.t_begin) * at(&to_local);
        let tau_end = at(&fr.t_end) * at(&to_local);
        let chord_unresolved = (s_out - s_in).le(G::splat(TIME_RESOLUTION) * tau.abs());
        let s_begin = tau_begin - tau;
        let s_end = tau_end - tau;
        let starts_at_begin = s_in.le(s_begin + tol);
        let s_start = G::select(s_begin.lt(s_in), s_in, s_begin);
        let empty = s_out.le(s_start + tol) | (s_end - tol).le(s_start);
        // Ray times that overflow (the scalar walker's error).
        let ts = at(&fr.time_scale);
        let overflow =
            !((tau + s_start) * ts).is_finite() | !((tau + s_out.min(s_end)) * ts).is_finite();
        // Out of range, the chord below the time resolution, or times that overflow (each
        // an error): the scalar way.
        let odd =
            G::bits(!finite | (!miss & (chord_unresolved | (!empty & overflow)))) & group_bits;
        scalar |= odd << o;
        let walks = group_bits & !odd & G::bits(!miss & !empty);
        if walks == 0 {
            continue;
        }
        // The walking lanes take the values; the others keep the defaults.
        let m = G::mask(walks);
        let [f0, f1, f2] = &mut fr.foot;
        for (dst, x) in [
            (f0, foot[0]),
            (f1, foot[1]),
            (f2, foot[2]),
            (&mut fr.b, b),
            (&mut fr.s_closest, s_closest),
            (&mut fr.h, h),
            (&mut fr.tau_closest, tau),
            (&mut fr.s_start, s_start),
            (&mut fr.s_end, s_end),
            (&mut fr.tol, tol),
        ] {
            x.store_where(m, &mut dst[o..]);
        }
        fr.starts_at_begin |= (G::bits(starts_at_begin) & walks) << o;
        fr.live |= walks << o;
    }
    for i in lanes_of(scalar) {
        let own;
        let terms = match shared {
            Some(t) => t,
            None => {
                own = DirectionTerms::new(grid, rays[i].direction);
                &own
            }
        };
        let mut prepared = None;
        status[i] = prepare_into(grid, &rays[i], terms, &mut prepared);
        if let Some(p) = &prepared {
            fr.set(i, p);
        }
    }
    fr
}
