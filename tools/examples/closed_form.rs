//! A probe of a traversal built for images, on the disc workload (`disc-512x128` of the
//! benchmark; one thread): each line's crossings of every family in closed form, computed
//! in bulk as sorted runs (shells `-/+ sqrt(r_k^2 - b^2)`, fans `-(o . n_k) / (d . n_k)`
//! with `1 / (d . n_k)` fixed for the image, cones by their quadratic on either side of
//! theta's extremum), then merged in `f64x8` lanes, eight lines at a time (two packets
//! stepped together), each lane its own line, with the `sum` integrator in the lanes.
//! Physics grids with uniform angular bins over the whole sphere (hollow core allowed),
//! orthographic cameras; no tolerance merging of near-simultaneous crossings and no
//! special cases (lines through an axis are counted, not walked). Prints the largest
//! difference from `Projection::render`'s image and both times (best of REPEATS).
//!
//!     cargo run --release -p spherical-traversal-tools --example closed_form -- [REPEATS]
//!
//! `KERNEL=name` renders with that kernel (default `scalar`); `NO_MERGE=1` builds the runs
//! alone; `W=8` merges one packet at a time; `F32=1` merges sixteen lines at a time in
//! `f32x16` lanes (times rounded to f32, the sum in f32).

use glam::DVec3;
use spherical_traversal::{Kernel, SphericalGrid, Sum};
use spherical_traversal_tools::{disc_camera, disc_grid, random_field};
use std::f64::consts::{PI, TAU};
use std::time::Instant;
use wide::{f32x16, f64x8};

macro_rules! packet {
    ($name:ident, $shared:ident, $t:ty, $s:ty, $tt:ident, $gather:ident, $gather_field:ident) => {
        /// Lines being merged in lanes of `$t`, one each.
        struct $name {
            i: $t,
            j: $t,
            k: $t,
            end: $t,
            t: $t,
            br: $t,
            bt: $t,
            bp: $t,
            total: $t,
            sh: [$t; 3],
            fa: [$t; 3],
            co: [$t; 6],
        }

        /// What every packet of an image shares.
        struct $shared {
            n_r: $t,
            n_p: $t,
            s0: $t,
            s1: $t,
        }

        impl $name {
            fn new(starts: &[Start]) -> Self {
                let lane = |f: &dyn Fn(&Start) -> f64| {
                    <$t>::new(std::array::from_fn(|l| f(&starts[l]) as $s))
                };
                $name {
                    i: lane(&|s| s.at[0] as f64),
                    j: lane(&|s| s.at[1] as f64),
                    k: lane(&|s| s.at[2] as f64),
                    end: lane(&|s| s.end as f64),
                    t: lane(&|s| s.t),
                    br: lane(&|s| s.bins[0] as f64),
                    bt: lane(&|s| s.bins[1] as f64),
                    bp: lane(&|s| s.bins[2] as f64),
                    total: <$t>::ZERO,
                    sh: [
                        lane(&|s| s.shell[0]),
                        lane(&|s| s.shell[1]),
                        lane(&|s| s.shell[2]),
                    ],
                    fa: [
                        lane(&|s| s.fan[0]),
                        lane(&|s| s.fan[1]),
                        lane(&|s| s.bins[2] as f64),
                    ],
                    co: [
                        lane(&|s| s.cone[0]),
                        lane(&|s| s.cone[1]),
                        lane(&|s| s.cone[2]),
                        lane(&|s| s.cone[3]),
                        lane(&|s| s.cone[4]),
                        lane(&|s| s.bins[1] as f64),
                    ],
                }
            }

            /// One step of every lane; false once no lane walks.
            #[inline(always)]
            fn step(&mut self, c: &$shared, field: &[f32], s: &Scratch) -> bool {
                let one = <$t>::ONE;
                let zero = <$t>::ZERO;
                let live = self.i.simd_lt(self.end);
                if !live.any() {
                    return false;
                }
                let (tr, tc, tf) = (
                    $gather(&s.shells.$tt, self.i),
                    $gather(&s.cones.$tt, self.j),
                    $gather(&s.fans.$tt, self.k),
                );
                let next = tr.min(tc).min(tf);
                let inside = live & self.br.simd_ge(zero) & self.br.simd_lt(c.n_r);
                let off = self.br.mul_add(c.s0, self.bt.mul_add(c.s1, self.bp));
                let len = inside.select((next - self.t).max(zero), zero);
                self.total = $gather_field(field, off).mul_add(len, self.total);
                self.t = next.max(self.t);
                let (cr, cc, cf) = (
                    tr.simd_eq(next) & live,
                    tc.simd_eq(next) & live,
                    tf.simd_eq(next) & live,
                );
                let [sh_first, sh_mid, sh_kmin] = self.sh;
                let (i, j, k) = (self.i, self.j, self.k);
                let shell_bin = i
                    .simd_lt(sh_mid)
                    .select(c.n_r - one - (i - sh_first), sh_kmin + (i - sh_mid));
                self.br = cr.select(shell_bin, self.br);
                let [co_first, co_mid, co_midbin, co_dir1, co_dir2, co_in] = self.co;
                let cone_bin = j.simd_lt(co_mid).select(
                    co_in + co_dir1 * (j - co_first + one),
                    co_midbin + co_dir2 * (j - co_mid + one),
                );
                self.bt = cc.select(cone_bin, self.bt);
                let [fa_first, fa_dir, fa_in] = self.fa;
                let fan_bin = fa_in + fa_dir * (k - fa_first + one);
                let fan_bin = fan_bin.simd_lt(zero).select(fan_bin + c.n_p, fan_bin);
                let fan_bin = fan_bin.simd_ge(c.n_p).select(fan_bin - c.n_p, fan_bin);
                self.bp = cf.select(fan_bin, self.bp);
                self.i = cr.select(i + one, i);
                self.j = cc.select(j + one, j);
                self.k = cf.select(k + one, k);
                true
            }
        }
    };
}

packet!(Packet, Shared, f64x8, f64, t, gather, gather_field);
packet!(
    Packet16,
    Shared16,
    f32x16,
    f32,
    t32,
    gather32,
    gather_field32
);

/// The columns of the lines whose runs `build` put in `s`, 8 or 16 (two packets stepped
/// together), merged in f64x8 lanes.
fn merge(g: &Grid, field: &[f32], s: &Scratch, starts: &[Start]) -> Vec<f64> {
    let c = Shared {
        n_r: f64x8::splat((g.radii.len() - 1) as f64),
        n_p: f64x8::splat(g.n_phi as f64),
        s0: f64x8::splat((g.n_theta * g.n_phi) as f64),
        s1: f64x8::splat(g.n_phi as f64),
    };
    if starts.len() == 8 {
        let mut a = Packet::new(starts);
        while a.step(&c, field, s) {}
        return a.total.to_array().to_vec();
    }
    let mut a = Packet::new(&starts[..8]);
    let mut b = Packet::new(&starts[8..]);
    loop {
        let more_a = a.step(&c, field, s);
        let more_b = b.step(&c, field, s);
        if !(more_a | more_b) {
            break;
        }
    }
    let mut out = a.total.to_array().to_vec();
    out.extend(b.total.to_array());
    out
}

/// The columns of 16 lines whose runs `build` put in `s`, merged in f32x16 lanes (times
/// rounded to f32, summed in f32).
fn merge16(g: &Grid, field: &[f32], s: &mut Scratch, starts: &[Start]) -> Vec<f64> {
    s.shells.round();
    s.cones.round();
    s.fans.round();
    let c = Shared16 {
        n_r: f32x16::splat((g.radii.len() - 1) as f32),
        n_p: f32x16::splat(g.n_phi as f32),
        s0: f32x16::splat((g.n_theta * g.n_phi) as f32),
        s1: f32x16::splat(g.n_phi as f32),
    };
    let mut a = Packet16::new(starts);
    while a.step(&c, field, s) {}
    a.total.to_array().iter().map(|&x| x as f64).collect()
}

/// A physics grid over the whole sphere with uniform angular bins.
struct Grid {
    radii: Vec<f64>,
    n_theta: usize,
    n_phi: usize,
    /// cos of every polar edge.
    cos_theta: Vec<f64>,
    /// sin and cos of every azimuthal edge.
    sin_phi: Vec<f64>,
    cos_phi: Vec<f64>,
}

impl Grid {
    fn of(grid: &SphericalGrid) -> Self {
        let radii = grid.radial_edges().to_vec();
        let [_, n_theta, n_phi] = grid.shape();
        let cos_theta = (0..=n_theta)
            .map(|j| (j as f64 * PI / n_theta as f64).cos())
            .collect();
        let (sin_phi, cos_phi) = (0..=n_phi)
            .map(|k| (k as f64 * TAU / n_phi as f64).sin_cos())
            .unzip();
        Grid {
            radii,
            n_theta,
            n_phi,
            cos_theta,
            sin_phi,
            cos_phi,
        }
    }
}

/// The events of one family along a line: times in increasing order and the bin each
/// enters (`-1` or past the last: outside).
#[derive(Default)]
struct Run {
    t: Vec<f64>,
    /// `t` rounded to f32 (the f32x16 merge's).
    t32: Vec<f32>,
}

impl Run {
    fn clear(&mut self) {
        self.t.clear();
        self.t32.clear();
    }

    fn round(&mut self) {
        self.t32.clear();
        self.t32.extend(self.t.iter().map(|&t| t as f32));
    }
}

/// `table[idx]`, 8 lanes (the index clamped into the table): one hardware gather with
/// AVX-512F (lane by lane the probe's merge takes half as long again).
#[inline(always)]
fn gather(table: &[f64], idx: f64x8) -> f64x8 {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx512f"))]
    {
        let last = table.len() as i32 - 1;
        // SAFETY: AVX-512F is enabled at compile time (this block's `cfg`); every index is
        // clamped to 0..table.len() before the gather, so each load reads an element of
        // `table`; `f64x8` and `__m512d` are both eight f64 lanes in 64 bytes.
        unsafe {
            use std::arch::x86_64::*;
            let k = _mm512_cvttpd_epi32(std::mem::transmute::<f64x8, __m512d>(idx));
            let k = _mm256_min_epi32(
                _mm256_max_epi32(k, _mm256_setzero_si256()),
                _mm256_set1_epi32(last),
            );
            std::mem::transmute::<__m512d, f64x8>(_mm512_i32gather_pd::<8>(k, table.as_ptr()))
        }
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx512f")))]
    {
        let last = table.len() - 1;
        let idx = idx.to_array();
        f64x8::new(std::array::from_fn(|l| table[(idx[l] as usize).min(last)]))
    }
}

/// `field[idx]` as f64, 8 lanes (the index clamped into the field), as [`gather`].
#[inline(always)]
fn gather_field(field: &[f32], idx: f64x8) -> f64x8 {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx512f"))]
    {
        let last = field.len() as i32 - 1;
        // SAFETY: as in `gather`.
        unsafe {
            use std::arch::x86_64::*;
            let k = _mm512_cvttpd_epi32(std::mem::transmute::<f64x8, __m512d>(idx));
            let k = _mm256_min_epi32(
                _mm256_max_epi32(k, _mm256_setzero_si256()),
                _mm256_set1_epi32(last),
            );
            let f = _mm256_i32gather_ps::<4>(field.as_ptr(), k);
            std::mem::transmute::<__m512d, f64x8>(_mm512_cvtps_pd(f))
        }
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx512f")))]
    {
        let last = field.len() - 1;
        let idx = idx.to_array();
        f64x8::new(std::array::from_fn(|l| {
            field[(idx[l] as usize).min(last)] as f64
        }))
    }
}

/// `table[idx]`, 16 lanes (the index clamped into the table), as [`gather`].
#[inline(always)]
fn gather32(table: &[f32], idx: f32x16) -> f32x16 {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx512f"))]
    {
        let last = table.len() as i32 - 1;
        // SAFETY: as in `gather` (`f32x16` and `__m512` are both sixteen f32 lanes in 64
        // bytes).
        unsafe {
            use std::arch::x86_64::*;
            let k = _mm512_cvttps_epi32(std::mem::transmute::<f32x16, __m512>(idx));
            let k = _mm512_min_epi32(
                _mm512_max_epi32(k, _mm512_setzero_si512()),
                _mm512_set1_epi32(last),
            );
            std::mem::transmute::<__m512, f32x16>(_mm512_i32gather_ps::<4>(k, table.as_ptr()))
        }
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx512f")))]
    {
        let last = table.len() - 1;
        let idx = idx.to_array();
        f32x16::new(std::array::from_fn(|l| table[(idx[l] as usize).min(last)]))
    }
}

/// `field[idx]`, 16 lanes.
#[inline(always)]
fn gather_field32(field: &[f32], idx: f32x16) -> f32x16 {
    gather32(field, idx)
}

#[derive(Default)]
struct Scratch {
    shells: Run,
    cones: Run,
    fans: Run,
    s: Vec<f64>,
}

/// theta bin of cos theta `u` (uniform bins over [0, pi]).
fn theta_bin(g: &Grid, u: f64) -> i32 {
    let theta = u.clamp(-1.0, 1.0).acos();
    ((theta / PI * g.n_theta as f64) as i32).min(g.n_theta as i32 - 1)
}

fn phi_bin(g: &Grid, x: f64, y: f64) -> i32 {
    let mut phi = y.atan2(x);
    if phi < 0.0 {
        phi += TAU;
    }
    ((phi / TAU * g.n_phi as f64) as i32).min(g.n_phi as i32 - 1)
}

/// Where a lane's line starts: its first time and bins, and where its runs begin.
#[derive(Clone, Copy, Default)]
struct Start {
    t: f64,
    bins: [i32; 3],
    at: [usize; 3],
    end: usize,
    /// Closed forms of the bins: the shells' first entry, first outbound entry and kmin;
    /// the fans' first entry and direction; the cones' first entry, second run's first
    /// entry, middle bin and the two runs' directions.
    shell: [f64; 3],
    fan: [f64; 2],
    cone: [f64; 5],
}

/// What every line of an orthographic image shares: its direction and the families'
/// coefficients that depend on it alone.
struct View {
    d: DVec3,
    r2: Vec<f64>,
    /// sin and cos of the azimuthal edges over two turns, and 1 / (d . n_e).
    sin2: Vec<f64>,
    cos2: Vec<f64>,
    inv_dn2: Vec<f64>,
    /// cos theta_e, cos^2 theta_e, and 1 / (d_z^2 - cos^2 theta_e).
    c: Vec<f64>,
    c2: Vec<f64>,
    inv_a: Vec<f64>,
}

impl View {
    fn new(g: &Grid, d: DVec3) -> Self {
        let n = g.n_phi;
        let idx = |e: usize| e % n;
        let sin2: Vec<f64> = (0..2 * n + 1).map(|e| g.sin_phi[idx(e)]).collect();
        let cos2: Vec<f64> = (0..2 * n + 1).map(|e| g.cos_phi[idx(e)]).collect();
        let inv_dn2 = sin2
            .iter()
            .zip(&cos2)
            .map(|(s, c)| 1.0 / (-d.x * s + d.y * c))
            .collect();
        let c = g.cos_theta.clone();
        let c2: Vec<f64> = c.iter().map(|c| c * c).collect();
        let inv_a = c2.iter().map(|c2| 1.0 / (d.z * d.z - c2)).collect();
        View {
            d,
            r2: g.radii.iter().map(|r| r * r).collect(),
            sin2,
            cos2,
            inv_dn2,
            c,
            c2,
            inv_a,
        }
    }
}

#[inline(never)]
fn shells(v: &View, b2: f64, kmin: usize, s: &mut Scratch) -> f64 {
    s.s.clear();
    s.s.extend(v.r2[kmin..].iter().map(|&r2| (r2 - b2).sqrt()));
    s.shells.t.extend(s.s.iter().rev().map(|&x| -x));
    s.shells.t.extend(s.s.iter().copied());
    *s.s.last().unwrap()
}

#[inline(never)]
fn fans(g: &Grid, v: &View, o: DVec3, from: i32, count: i32, up: bool, s: &mut Scratch) {
    let n = g.n_phi as i32;
    let (lo, hi) = if up {
        (from + 1, from + count)
    } else {
        (from - count + 1 + n, from + n)
    };
    let (lo, hi) = (lo as usize, hi as usize);
    let at = s.fans.t.len();
    s.fans.t.resize(at + (hi + 1 - lo), 0.0);
    let out = &mut s.fans.t[at..];
    let (sin, cos, inv) = (&v.sin2[lo..=hi], &v.cos2[lo..=hi], &v.inv_dn2[lo..=hi]);
    for m in 0..out.len() {
        out[m] = (o.x * sin[m] - o.y * cos[m]) * inv[m];
    }
    if !up {
        out.reverse();
    }
}

#[inline(never)]
#[allow(clippy::too_many_arguments)]
fn cones(
    g: &Grid,
    v: &View,
    o: DVec3,
    b2: f64,
    t_star: f64,
    from: i32,
    to: i32,
    before: bool,
    s: &mut Scratch,
) {
    let up = to > from;
    let (lo, hi) = if up { (from + 1, to) } else { (to + 1, from) };
    let dz = v.d.z;
    let bh = o.z * dz;
    let equator = g.n_theta / 2;
    let (lo, hi) = (lo as usize, hi as usize);
    let at = s.cones.t.len();
    s.cones.t.resize(at + (hi + 1 - lo), 0.0);
    let out = &mut s.cones.t[at..];
    let (c, c2, inv_a) = (&v.c[lo..=hi], &v.c2[lo..=hi], &v.inv_a[lo..=hi]);
    for m in 0..out.len() {
        let (c, a_inv) = (c[m], inv_a[m]);
        let cc = o.z * o.z - c2[m] * b2;
        let a = dz * dz - c2[m];
        let disc = (bh * bh - a * cc).max(0.0).sqrt();
        let q = -(bh + disc.copysign(bh));
        let (r1, r2) = (q * a_inv, cc / q);
        let ok1 = ((o.z + r1 * dz) * c > 0.0) & ((r1 < t_star) == before);
        out[m] = if ok1 { r1 } else { r2 };
    }
    if (lo..=hi).contains(&equator) {
        out[equator - lo] = -o.z / dz;
    }
    if !up {
        out.reverse();
    }
}

/// Appends the runs of the line through `o` (its closest approach to the centre, `o . d =
/// 0`) to `s`, each followed by a sentinel; None where the line is not handled here, and a
/// start with no shell crossings where it misses.
fn build(g: &Grid, v: &View, o: DVec3, s: &mut Scratch) -> Option<Start> {
    let d = v.d;
    let n = g.radii.len() - 1;
    let b2 = o.length_squared();
    let at = [s.shells.t.len(), s.cones.t.len(), s.fans.t.len()];
    if b2 >= v.r2[n] {
        s.shells.t.push(f64::INFINITY);
        s.cones.t.push(f64::INFINITY);
        s.fans.t.push(f64::INFINITY);
        return Some(Start {
            t: 0.0,
            bins: [-1, 0, 0],
            at,
            end: at[0],
            ..Start::default()
        });
    }
    let kmin = v.r2.partition_point(|&r2| r2 <= b2);
    let s_out = shells(v, b2, kmin, s);
    let (t_in, t_out) = (-s_out, s_out);
    let shell = [at[0] as f64, (at[0] + n + 1 - kmin) as f64, kmin as f64];

    // Fans: phi is monotone along the line.
    let mut fan = [at[2] as f64, 0.0];
    let lz = o.x * d.y - o.y * d.x;
    let p_in = o + t_in * d;
    let p_out = o + t_out * d;
    let phi_in = phi_bin(g, p_in.x, p_in.y);
    if d.x * d.x + d.y * d.y > 1e-24 {
        if lz.abs() < 1e-12 {
            return None; // through the z axis
        }
        let phi_out = phi_bin(g, p_out.x, p_out.y);
        let nphi = g.n_phi as i32;
        fan[1] = lz.signum();
        let up = lz > 0.0;
        let count = if up {
            phi_out - phi_in
        } else {
            phi_in - phi_out
        }
        .rem_euclid(nphi);
        fans(g, v, o, phi_in, count, up, s);
    }

    // Cones: cos theta has one extremum, at t* = d_z b^2 / o_z.
    let u = |t: f64| (o.z + t * d.z) / (b2 + t * t).sqrt();
    let th_in = theta_bin(g, u(t_in));
    let th_out = theta_bin(g, u(t_out));
    let t_star = if o.z != 0.0 {
        d.z * b2 / o.z
    } else {
        f64::INFINITY
    };
    let th_mid = theta_bin(g, u(t_star.clamp(t_in, t_out)));
    cones(g, v, o, b2, t_star, th_in, th_mid, true, s);
    let j_mid = at[1] + (th_mid - th_in).unsigned_abs() as usize;
    cones(g, v, o, b2, t_star, th_mid, th_out, false, s);
    let cone = [
        at[1] as f64,
        j_mid as f64,
        th_mid as f64,
        (th_mid - th_in).signum() as f64,
        (th_out - th_mid).signum() as f64,
    ];

    let end = s.shells.t.len();
    s.shells.t.push(f64::INFINITY);
    s.cones.t.push(f64::INFINITY);
    s.fans.t.push(f64::INFINITY);
    Some(Start {
        t: t_in,
        bins: [n as i32 - 1, th_in, phi_in],
        at: [at[0] + 1, at[1], at[2]],
        end,
        shell,
        fan,
        cone,
    })
}

fn main() {
    let repeats: usize = std::env::args()
        .nth(1)
        .map(|a| a.parse().expect("REPEATS"))
        .unwrap_or(3);
    let grid = disc_grid();
    let field = random_field(&grid, 1, 0.0);
    let per_side = 512;
    let camera = disc_camera(per_side);
    let g = Grid::of(&grid);
    let view = View::new(
        &g,
        camera
            .ray(&grid, 0, 0)
            .expect("camera ray")
            .direction
            .normalize(),
    );

    let mut lines = Vec::with_capacity(per_side * per_side);
    for row in 0..per_side {
        for col in 0..per_side {
            let ray = camera.ray(&grid, row, col).expect("camera ray");
            let d = ray.direction.normalize();
            let o = ray.origin - ray.origin.dot(d) * d;
            lines.push((o, d));
        }
    }

    let reference_kernel: Kernel = std::env::var("KERNEL")
        .map(|k| k.parse().expect("kernel"))
        .unwrap_or(Kernel::Scalar);
    let mut reference = None;
    let mut best_ref = f64::INFINITY;
    let mut best_new = f64::INFINITY;
    let mut image = vec![0.0; lines.len()];
    let mut scratch = Scratch::default();
    let no_merge = std::env::var_os("NO_MERGE").is_some();
    let f32_lanes = std::env::var_os("F32").is_some();
    for _ in 0..repeats {
        let start = Instant::now();
        let r = grid
            .projection(camera)
            .kernel(reference_kernel)
            .threads(1)
            .render(&Sum(&field[..]))
            .expect("render");
        best_ref = best_ref.min(start.elapsed().as_secs_f64());
        reference = Some(r);

        let start = Instant::now();
        let mut handed = 0;
        let w: usize = std::env::var("W").map(|w| w.parse().unwrap()).unwrap_or(16);
        for (pixels, chunk) in image.chunks_mut(w).zip(lines.chunks(w)) {
            scratch.shells.clear();
            scratch.cones.clear();
            scratch.fans.clear();
            let mut starts = vec![Start::default(); w];
            for (start, &(o, _)) in starts.iter_mut().zip(chunk) {
                match build(&g, &view, o, &mut scratch) {
                    Some(s) => *start = s,
                    None => handed += 1,
                }
            }
            if no_merge {
                continue;
            }
            let totals = if f32_lanes {
                merge16(&g, &field, &mut scratch, &starts)
            } else {
                merge(&g, &field, &scratch, &starts)
            };
            pixels.copy_from_slice(&totals[..pixels.len()]);
        }
        best_new = best_new.min(start.elapsed().as_secs_f64());
        if handed > 0 {
            println!("{handed} lines not handled");
        }
    }
    let reference = reference.expect("one repeat");
    let max = reference.pixels().iter().cloned().fold(0.0, f64::max);
    let mut worst = 0.0f64;
    for (a, b) in image.iter().zip(reference.pixels()) {
        worst = worst.max((a - b).abs());
    }
    println!(
        "largest pixel {max:.6}, largest difference {:.3e} of it",
        worst / max
    );
    println!(
        "Projection::render with {reference_kernel} {:.1} ms, closed form {:.1} ms: {:.2}x",
        best_ref * 1e3,
        best_new * 1e3,
        best_ref / best_new
    );
}
