//! One line's crossings of each boundary family in closed form, as sorted runs.
//!
//! A line is put at its closest approach to the grid's centre (`o . d = 0`, `b = |o|`, `d`
//! a unit vector), times `tau` counted from there:
//! - shells: `tau = -/+ sqrt(r_k^2 - b^2)`, inbound then outbound;
//! - a fan: the angle sweeps monotonically (by less than pi, in the sense of the sign of
//!   `o x d` about the fan's axis), so the boundaries crossed are those between the
//!   entry's and the exit's angles; boundary `g` is crossed at `(o . u_g^perp) / (d .
//!   n_g)` with `1 / (d . n_g)` fixed for an orthographic image (computed per crossing
//!   for a pinhole camera's lines);
//! - cones: `cos theta` along the line has one extremum, at `tau* = d_z b^2 / o_z`, so the
//!   cones crossed are those between the entry's and the extremum's bins, then between
//!   the extremum's and the exit's; each crossing is the root of the cone's quadratic on
//!   its side of `tau*`.
//!
//! Each run stores its events' times; the bin each enters follows from its position in
//! the run ([`Bins`]). A line these forms cannot place to the `f64` bound is left to the scalar walker ([`Line::Walk`]):
//! within `1e-12 r_max` of the centre or of a fan's axis, within `1e-8` (relative, in
//! `r^2`) of tangent to a shell, with the extremum of `cos theta` within `1e-8` of a
//! cone's, crossing a fan boundary whose plane is within `1e-4` rad of the view, or lying
//! in a boundary surface (the equatorial plane; a fan's plane, to `1e-12` relative, for a
//! line parallel to its axis), where the walkers' half-open rule decides.

use super::view::{ConeView, FanView, GRAZING_PLANE, TURN, View, project, pseudo_angle};
use crate::simd::exact::cross_accurate;
use crate::simd::{Lanes, MAX_LANES, Real, RegisterF64};
use glam::{DVec2, DVec3};

/// Lines closer than this (times `r_max`) to the centre or a fan's axis are walked.
const AXIS_GUARD: f64 = 1e-12;
/// Lines with `|r_k^2 - b^2|` below this times `r_k^2` are walked.
const TANGENT_SHELL: f64 = 1e-8;
/// Lines parallel to a fan's axis within this (relative) of a boundary's plane are walked.
const LYING: f64 = 1e-12;
/// Lines whose `cos theta` extremum lies within this of a cone's are walked.
const TANGENT_CONE: f64 = 1e-8;

/// One family's events for a packet's lines, in the lanes' precision: each line's times
/// in increasing order, followed by a sentinel (an infinite time). The bin each event
/// enters follows from its position ([`Bins`]).
#[derive(Debug, Default)]
pub(super) struct Run<T> {
    pub t: Vec<T>,
}

impl<T: Copy> Run<T> {
    fn clear(&mut self) {
        self.t.clear();
    }

    fn truncate(&mut self, len: usize) {
        self.t.truncate(len);
    }
}

/// Beyond every position of a run: a [`Bins`] of one segment.
const NEVER: f64 = (1u64 << 40) as f64;

/// How the bin a line's event enters follows from its position `p` in the family's run:
/// `c1 + d1 p` before position `mid`, `c2 + d2 p` from there on (`d1`, `d2` are 1 or
/// -1; for a fan the number is a gap over three turns of its boundaries, [`FanView`]).
/// Bins outside the family's range are outside the grid.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Bins {
    pub mid: f64,
    pub c1: f64,
    pub d1: f64,
    pub c2: f64,
    pub d2: f64,
}

impl Bins {
    /// One segment: `c + d p` everywhere.
    const fn affine(c: f64, d: f64) -> Self {
        Bins {
            mid: NEVER,
            c1: c,
            d1: d,
            c2: c,
            d2: d,
        }
    }
}

/// The three families' runs of a packet's lines.
#[derive(Debug, Default)]
pub(super) struct Runs<T> {
    pub shells: Run<T>,
    pub polar: Run<T>,
    pub azimuthal: Run<T>,
}

impl<T: Copy> Runs<T> {
    /// Empties every run (keeping the memory) but for a sentinel at the start of each, at
    /// which idle lanes wait ([`Start::IDLE`]).
    pub fn clear<L: Lanes<Scalar = T>>(&mut self) {
        self.shells.clear();
        self.polar.clear();
        self.azimuthal.clear();
        push_sentinels::<L>(self);
    }

    /// Each run's length.
    fn lens(&self) -> [usize; 3] {
        [
            self.shells.t.len(),
            self.polar.t.len(),
            self.azimuthal.t.len(),
        ]
    }

    fn truncate(&mut self, lens: [usize; 3]) {
        self.shells.truncate(lens[0]);
        self.polar.truncate(lens[1]);
        self.azimuthal.truncate(lens[2]);
    }
}

/// Where a line's merge starts: its first time, each family's first event, the bin it is
/// in before that event (a number out of the family's range: outside) and the bins its
/// events enter.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Start {
    pub t: f64,
    pub at: [usize; 3],
    pub bin: [f64; 3],
    pub bins: [Bins; 3],
}

impl Start {
    /// A lane with nothing to merge: at every run's first sentinel.
    pub const IDLE: Start = Start {
        t: 0.0,
        at: [0; 3],
        bin: [-1.0; 3],
        bins: [Bins::affine(0.0, 0.0); 3],
    };
}

/// What a line is for the merge.
#[derive(Clone, Copy, Debug)]
pub(super) enum Line {
    /// Its runs are in place: merge from here (a line that misses the grid starts at its
    /// sentinels).
    Runs(Start),
    /// Left to the scalar walker (nothing of it is in the runs).
    Walk,
}

impl<T: Copy + Default> Run<T> {
    /// Appends `count` events and returns their times' slots.
    #[inline(always)]
    fn grow(&mut self, count: usize) -> &mut [T] {
        let at = self.t.len();
        self.t.resize(at + count, T::default());
        &mut self.t[at..]
    }
}

/// How a packet's lines are aimed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Aim {
    /// Along the view, both ways from the image plane (orthographic): the direction's
    /// terms are the view's.
    View,
    /// From an eye outside the grid's outer sphere, each along its own direction
    /// (pinhole): the terms are computed per line, and a line sees what lies ahead of
    /// the eye.
    FromEye,
}

/// Appends the runs of the line through `origin` along the unit vector `d` (the view's,
/// for [`Aim::View`]) to `runs`, in the lanes' precision.
pub(super) fn build<L: Lanes>(
    view: &View,
    aim: Aim,
    origin: DVec3,
    d: DVec3,
    runs: &mut Runs<L::Scalar>,
) -> Line {
    let lens = runs.lens();
    match place::<L>(view, aim, origin, d, runs) {
        Some(start) => {
            push_sentinels::<L>(runs);
            Line::Runs(start)
        }
        None => {
            runs.truncate(lens);
            Line::Walk
        }
    }
}

/// A sentinel at the end of each family's run.
fn push_sentinels<L: Lanes>(runs: &mut Runs<L::Scalar>) {
    for run in [&mut runs.shells, &mut runs.polar, &mut runs.azimuthal] {
        run.t.push(L::scalar(f64::INFINITY));
    }
}

/// The line's events and start, or `None` where the scalar walker is to walk it.
fn place<L: Lanes>(
    view: &View,
    aim: Aim,
    origin: DVec3,
    d: DVec3,
    runs: &mut Runs<L::Scalar>,
) -> Option<Start> {
    let oc = origin - view.center;
    let o = match aim {
        Aim::View => oc - oc.dot(d) * d,
        // `d x (oc x d)` with each cross product free of cancellation: an eye far from the
        // grid would otherwise leave the closest point an ulp of the eye's distance off.
        Aim::FromEye => {
            let (q, u) = (oc.to_array(), d.to_array());
            DVec3::from_array(cross_accurate(u, cross_accurate(q, u)))
        }
    };
    let b2 = o.length_squared();
    if !b2.is_finite() {
        return None;
    }
    let r2 = &view.r2;
    let n = r2.len() - 1;
    let at = runs.lens();
    if b2 >= r2[n] {
        return Some(Start { at, ..Start::IDLE });
    }
    if b2 <= (AXIS_GUARD * view.r_max).powi(2) {
        return None;
    }
    let outer = (r2[n] - b2).sqrt();
    // From an eye outside the outer sphere the chord lies wholly ahead of the eye (at
    // `oc . d < -outer` from the closest approach) or wholly behind it.
    if aim == Aim::FromEye && oc.dot(d) > -outer {
        return Some(Start { at, ..Start::IDLE });
    }
    let kmin = view.r2_index.count(r2, b2);
    let tangent = |k: usize| (r2[k] - b2).abs() < TANGENT_SHELL * r2[k];
    if tangent(kmin) || (kmin > 0 && tangent(kmin - 1)) {
        return None;
    }
    // Inbound from the outer edge down to `kmin` (edge k into shell k - 1), then outbound
    // (edge k into shell k).
    let count = n + 1 - kmin;
    let shells = &mut runs.shells.t;
    let first = shells.len();
    shells.extend(
        r2[kmin..]
            .iter()
            .rev()
            .map(|&r2| -L::scalar((r2 - b2).sqrt())),
    );
    shells.extend_from_within(first..first + count);
    for t in &mut shells[first + count..] {
        *t = -*t;
    }
    shells[first + count..].reverse();
    let (first, mid) = (first as f64, (first + count) as f64);
    let shell_bins = Bins {
        mid,
        c1: (n - 1) as f64 + first,
        d1: -1.0,
        c2: kmin as f64 - mid,
        d2: 1.0,
    };
    let line = Chord {
        o,
        d,
        b2,
        t_in: -outer,
        t_out: outer,
        r_max: view.r_max,
        per_line: aim == Aim::FromEye,
    };
    let (polar, polar_bins) = match &view.polar {
        super::view::PolarView::Fan(fan) => line.fan::<L>(fan, &mut runs.polar)?,
        super::view::PolarView::Cone(cones) => line.cones::<L>(cones, &mut runs.polar)?,
    };
    let (azimuthal, azimuthal_bins) = line.fan::<L>(&view.azimuthal, &mut runs.azimuthal)?;
    Some(Start {
        t: -outer,
        at,
        bin: [-1.0, polar, azimuthal],
        bins: [shell_bins, polar_bins, azimuthal_bins],
    })
}

/// A line inside the grid's outer sphere, from `t_in` to `t_out`.
struct Chord {
    o: DVec3,
    d: DVec3,
    b2: f64,
    t_in: f64,
    t_out: f64,
    r_max: f64,
    /// Whether the direction's terms are computed for this line (else the view's).
    per_line: bool,
}

/// `a x b` in 2-D.
#[inline(always)]
fn cross(a: DVec2, b: DVec2) -> f64 {
    a.x * b.y - a.y * b.x
}

impl Chord {
    /// The point at time `t`.
    fn at(&self, t: f64) -> DVec3 {
        self.o + t * self.d
    }

    /// Appends the line's crossings of `fan` to `run`; the bin (gap) it starts in and the
    /// bins its crossings enter, or `None` where the scalar walker is to walk it.
    fn fan<L: Lanes>(&self, fan: &FanView, run: &mut Run<L::Scalar>) -> Option<(f64, Bins)> {
        let none = Bins::affine(0.0, 0.0);
        if fan.m == 0 {
            return Some((0.0, none)); // one bin over the whole circle
        }
        let o = project(fan.plane, self.o);
        // The line's direction in the fan's plane (the view's, for the view's lines).
        let fd = project(fan.plane, self.d);
        let guard = AXIS_GUARD * self.r_max;
        let angle = |p: DVec2| (pseudo_angle(p) - fan.pseudo_lo).rem_euclid(TURN);
        // The gap (over three turns) of a pseudo-angle in [0, 4): after boundary `g`.
        let gap = |a: f64| fan.rel_index.count(&fan.rel, a) - 1;
        let d_len = fd.length();
        if d_len == 0.0 {
            // Parallel to the axis: the angle is the same all along. A line lying in a
            // boundary's plane (to rounding) is left to the walker's exact rule.
            let g = gap(angle(o));
            let on = |g: usize| {
                let u = DVec2::new(fan.cos[g], fan.sin[g]);
                cross(u, o).abs() <= LYING * o.length()
            };
            if o.length() <= guard || on(g) || on(g + 1) {
                return None;
            }
            return Some((g as f64, none));
        }
        let lz = cross(o, fd);
        if lz.abs() <= guard * d_len {
            return None;
        }
        let (p_in, p_out) = (
            project(fan.plane, self.at(self.t_in)),
            project(fan.plane, self.at(self.t_out)),
        );
        let a_in = angle(p_in);
        let g_in = gap(a_in);
        // The sweep is less than half a turn, in the sense of `lz`: the exit's
        // pseudo-angle unwrapped from the entry's (rounding that reverses a tiny sweep
        // leaves none).
        let mut a_out = angle(p_out);
        if lz > 0.0 && a_out < a_in {
            a_out = if a_in - a_out < TURN / 2.0 {
                a_in
            } else {
                a_out + TURN
            };
        } else if lz < 0.0 && a_out > a_in {
            a_out = if a_out - a_in < TURN / 2.0 {
                a_in
            } else {
                a_out - TURN
            };
        }
        let end = fan.rel_index.count(&fan.rel, a_out);
        // The boundaries crossed, `lo..hi` over three turns, in the sweep's order:
        // counter-clockwise each into the gap after it, clockwise into the gap before.
        let (lo, hi) = if lz > 0.0 {
            (g_in + 1, end.max(g_in + 1))
        } else {
            (end.min(g_in + 1), g_in + 1)
        };
        if !self.per_line && fan.ill_before[hi] != fan.ill_before[lo] {
            return None;
        }
        let (sin, cos) = (&fan.sin[lo..hi], &fan.cos[lo..hi]);
        let first = run.t.len() as f64;
        let t = run.grow(hi - lo);
        for (g, t) in t.iter_mut().enumerate() {
            let inv = if self.per_line {
                // `1 / (d . n)` as the view's table has it; a grazing boundary leaves the
                // line to the walker (`build` drops what this line put in the runs).
                let dn = cos[g] * fd.y - sin[g] * fd.x;
                if dn.abs() < GRAZING_PLANE {
                    return None;
                }
                1.0 / dn
            } else {
                fan.inv_dn[lo + g]
            };
            *t = L::scalar((sin[g] * o.x - cos[g] * o.y) * inv);
        }
        let bins = if lz > 0.0 {
            Bins::affine(lo as f64 - first, 1.0)
        } else {
            t.reverse();
            Bins::affine(g_in as f64 - 1.0 + first, -1.0)
        };
        Some((g_in as f64, bins))
    }

    /// `cos theta` at time `t`.
    fn cos_theta(&self, t: f64) -> f64 {
        (self.o.z + t * self.d.z) / (self.b2 + t * t).sqrt()
    }

    /// Appends the line's crossings of the cones to `run`; the bin it starts in and the
    /// bins its crossings enter, or `None` where the scalar walker is to walk it.
    fn cones<L: Lanes>(&self, cones: &ConeView, run: &mut Run<L::Scalar>) -> Option<(f64, Bins)> {
        let o = self.o;
        let dz = self.d.z;
        if o.z == 0.0 && dz == 0.0 {
            return None; // lying in the equatorial plane: the walker's exact rule
        }
        let t_star = if o.z != 0.0 {
            dz * self.b2 / o.z
        } else {
            f64::INFINITY
        };
        let t_mid = t_star.clamp(self.t_in, self.t_out);
        let u_mid = self.cos_theta(t_mid);
        if t_star > self.t_in && t_star < self.t_out {
            let k = cones.edges_at_or_above(u_mid);
            let near = |j: usize| j < cones.edges && (cones.cos[j] - u_mid).abs() < TANGENT_CONE;
            if near(k) || (k > 0 && near(k - 1)) {
                return None;
            }
        }
        let j_in = cones.bin(self.cos_theta(self.t_in));
        let j_mid = cones.bin(u_mid);
        let j_out = cones.bin(self.cos_theta(self.t_out));
        // Each run's events enter the bins after `from`, one by one towards `to`.
        let first = run.t.len() as f64;
        self.cone_run::<L>(cones, j_in, j_mid, t_star, true, run)?;
        let mid = run.t.len() as f64;
        self.cone_run::<L>(cones, j_mid, j_out, t_star, false, run)?;
        let (d1, d2) = (
            (j_mid - j_in).signum() as f64,
            (j_out - j_mid).signum() as f64,
        );
        let bins = Bins {
            mid,
            c1: j_in as f64 + d1 * (1.0 - first),
            d1,
            c2: j_mid as f64 + d2 * (1.0 - mid),
            d2,
        };
        Some((j_in as f64, bins))
    }

    /// Appends the crossings of the cones between bins `from` and `to` (in that order),
    /// each on its side of `t_star` (before it or after); `None` where a time is not
    /// finite.
    #[inline]
    fn cone_run<L: Lanes>(
        &self,
        cones: &ConeView,
        from: i32,
        to: i32,
        t_star: f64,
        before: bool,
        run: &mut Run<L::Scalar>,
    ) -> Option<()> {
        // Edges lo..=hi; increasing theta crosses edge j into bin j, decreasing into j - 1.
        let up = to > from;
        let (lo, hi) = if up { (from + 1, to) } else { (to + 1, from) };
        if lo > hi {
            return Some(());
        }
        let (lo, hi) = (lo as usize, hi as usize + 1);
        let (o, dz) = (self.o, self.d.z);
        let (bh, oz2) = (o.z * dz, o.z * o.z);
        // In f64 lanes of one register, over whole vectors of the (padded) edge tables.
        type F = RegisterF64;
        let splat = |x: f64| F::splat(x);
        let (bh, oz2, b2, dz2, oz) = (
            splat(bh),
            splat(oz2),
            splat(self.b2),
            splat(dz * dz),
            splat(o.z),
        );
        let (dz, t_star, zero) = (splat(dz), splat(t_star), splat(0.0));
        let equator = -oz / dz;
        let at = run.t.len();
        let mut finite = F::all_lanes();
        let mut roots = [0.0; MAX_LANES];
        for base in (lo..hi).step_by(F::WIDTH) {
            let (c, c2) = (F::load(&cones.cos[base..]), F::load(&cones.cos2[base..]));
            let cc = oz2 - c2 * b2;
            let a = dz2 - c2;
            let inv_a = if self.per_line {
                F::splat(1.0) / a
            } else {
                F::load(&cones.inv_a[base..])
            };
            let disc = (bh * bh - a * cc).max(zero).sqrt();
            let q = -(bh + disc.copysign(bh));
            let (r1, r2) = (q * inv_a, cc / q);
            let side = if before {
                r1.lt(t_star)
            } else {
                !r1.lt(t_star)
            };
            let ok1 = r1.is_finite() & zero.lt((oz + r1 * dz) * c) & side;
            // The equator's cone is the plane z = 0.
            let root = F::select(c.eq(zero), equator, F::select(ok1, r1, r2));
            let valid = (hi - base).min(F::WIDTH);
            finite &= root.is_finite() | F::mask(!0 << valid);
            root.store(&mut roots);
            run.t.extend(roots[..valid].iter().map(|&r| L::scalar(r)));
        }
        let finite = F::all(finite);
        let t = &mut run.t[at..];
        if !up {
            t.reverse();
        }
        finite.then_some(())
    }
}
