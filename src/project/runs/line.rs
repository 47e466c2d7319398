//! One line's crossings of each boundary family in closed form, as sorted runs.
//!
//! A line of an orthographic image is put at its closest approach to the grid's centre
//! (`o . d = 0`, `b = |o|`, `d` a unit vector), times `tau` counted from there:
//! - shells: `tau = -/+ sqrt(r_k^2 - b^2)`, inbound then outbound;
//! - a fan: the angle sweeps monotonically (by less than pi, in the sense of the sign of
//!   `o x d` about the fan's axis), so the boundaries crossed are those between the
//!   entry's and the exit's angles; boundary `g` is crossed at `(o . u_g^perp) / (d .
//!   n_g)` with `1 / (d . n_g)` fixed for the image;
//! - cones: `cos theta` along the line has one extremum, at `tau* = d_z b^2 / o_z`, so the
//!   cones crossed are those between the entry's and the extremum's bins, then between
//!   the extremum's and the exit's; each crossing is the root of the cone's quadratic on
//!   its side of `tau*`.
//!
//! Each event is stored with the offset contribution of the bin it enters. A line these
//! forms cannot place to the `f64` bound is left to the scalar walker ([`Line::Walk`]):
//! within `1e-12 r_max` of the centre or of a fan's axis, within `1e-8` (relative, in
//! `r^2`) of tangent to a shell, with the extremum of `cos theta` within `1e-8` of a
//! cone's, or crossing a fan boundary whose plane is within `1e-4` rad of the view.

use super::view::{ConeView, FanView, OUT, TURN, View, project, pseudo_angle};
use crate::simd::Lanes;
use glam::{DVec2, DVec3};

/// Lines closer than this (times `r_max`) to the centre or a fan's axis are walked.
const AXIS_GUARD: f64 = 1e-12;
/// Lines with `|r_k^2 - b^2|` below this times `r_k^2` are walked.
const TANGENT_SHELL: f64 = 1e-8;
/// Lines whose `cos theta` extremum lies within this of a cone's are walked.
const TANGENT_CONE: f64 = 1e-8;

/// One family's events for a packet's lines, in the lanes' precision: each line's times
/// in increasing order and the offset contribution of the bin each enters, followed by a
/// sentinel (an infinite time).
#[derive(Debug, Default)]
pub(super) struct Run<T> {
    pub t: Vec<T>,
    pub c: Vec<T>,
}

impl<T: Copy> Run<T> {
    fn clear(&mut self) {
        self.t.clear();
        self.c.clear();
    }

    fn truncate(&mut self, len: usize) {
        self.t.truncate(len);
        self.c.truncate(len);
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

/// Where a line's merge starts: its first time, each family's first event and the offset
/// contribution of the bin it is in before that event.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Start {
    pub t: f64,
    pub at: [usize; 3],
    pub c: [f64; 3],
}

impl Start {
    /// A lane with nothing to merge: at every run's first sentinel.
    pub const IDLE: Start = Start {
        t: 0.0,
        at: [0; 3],
        c: [OUT; 3],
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
    /// Appends `count` events and returns their times' and contributions' slots.
    #[inline(always)]
    fn grow(&mut self, count: usize) -> (&mut [T], &mut [T]) {
        let at = self.t.len();
        self.t.resize(at + count, T::default());
        self.c.resize(at + count, T::default());
        (&mut self.t[at..], &mut self.c[at..])
    }
}

/// Appends the runs of the line through `origin` along the view to `runs`, in the
/// lanes' precision.
pub(super) fn build<L: Lanes>(view: &View, origin: DVec3, runs: &mut Runs<L::Scalar>) -> Line {
    let lens = runs.lens();
    match place::<L>(view, origin, runs) {
        Some(mut start) => {
            start.at = lens;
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
        run.c.push(L::scalar(OUT));
    }
}

/// The line's events and start (its `at` left for [`build`]), or `None` where the
/// scalar walker is to walk it.
fn place<L: Lanes>(view: &View, origin: DVec3, runs: &mut Runs<L::Scalar>) -> Option<Start> {
    let d = view.d;
    let oc = origin - view.center;
    let o = oc - oc.dot(d) * d;
    let b2 = o.length_squared();
    if !b2.is_finite() {
        return None;
    }
    let r2 = &view.r2;
    let n = r2.len() - 1;
    let miss = Start {
        t: 0.0,
        at: [0; 3],
        c: [OUT; 3],
    };
    if b2 >= r2[n] {
        return Some(miss);
    }
    if b2 <= (AXIS_GUARD * view.r_max).powi(2) {
        return None;
    }
    let kmin = view.r2_index.count(r2, b2);
    let tangent = |k: usize| (r2[k] - b2).abs() < TANGENT_SHELL * r2[k];
    if tangent(kmin) || (kmin > 0 && tangent(kmin - 1)) {
        return None;
    }
    // Inbound from the outer edge down to `kmin`, then outbound.
    let count = n + 1 - kmin;
    let shells = &mut runs.shells;
    let at = shells.t.len();
    shells.t.extend(
        r2[kmin..]
            .iter()
            .rev()
            .map(|&r2| -L::scalar((r2 - b2).sqrt())),
    );
    shells.t.extend_from_within(at..at + count);
    for t in &mut shells.t[at + count..] {
        *t = -*t;
    }
    shells.t[at + count..].reverse();
    let scalar = |&v: &f64| L::scalar(v);
    shells
        .c
        .extend(view.inward_reversed[..count].iter().map(scalar));
    shells.c.extend(view.outward[kmin..].iter().map(scalar));
    let outer = (r2[n] - b2).sqrt();
    let line = Chord {
        o,
        d,
        b2,
        t_in: -outer,
        t_out: outer,
        r_max: view.r_max,
    };
    let polar = match &view.polar {
        super::view::PolarView::Fan(fan) => line.fan::<L>(fan, &mut runs.polar)?,
        super::view::PolarView::Cone(cones) => line.cones::<L>(cones, &mut runs.polar)?,
    };
    let azimuthal = line.fan::<L>(&view.azimuthal, &mut runs.azimuthal)?;
    Some(Start {
        t: -outer,
        at: [0; 3],
        c: [OUT, polar, azimuthal],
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

    /// Appends the line's crossings of `fan` to `run`; the offset contribution of the bin
    /// it starts in, or `None` where the scalar walker is to walk it.
    fn fan<L: Lanes>(&self, fan: &FanView, run: &mut Run<L::Scalar>) -> Option<f64> {
        if fan.m == 0 {
            return Some(0.0); // one bin over the whole circle
        }
        let o = project(fan.plane, self.o);
        let guard = AXIS_GUARD * self.r_max;
        let angle = |p: DVec2| (pseudo_angle(p) - fan.pseudo_lo).rem_euclid(TURN);
        // The gap (over three turns) of a pseudo-angle in [0, 4): after boundary `g`.
        let gap = |a: f64| fan.rel_index.count(&fan.rel, a) - 1;
        let d_len = fan.d.length();
        if d_len == 0.0 {
            // Parallel to the axis: the angle is the same all along.
            if o.length() <= guard {
                return None;
            }
            return Some(fan.after[gap(angle(o))]);
        }
        let lz = cross(o, fan.d);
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
        // The boundaries crossed, `lo..hi` over three turns, in the sweep's order.
        let (lo, hi, after) = if lz > 0.0 {
            (g_in + 1, end.max(g_in + 1), &fan.after)
        } else {
            (end.min(g_in + 1), g_in + 1, &fan.before)
        };
        if fan.ill_before[hi] != fan.ill_before[lo] {
            return None;
        }
        let (t, c) = run.grow(hi - lo);
        let (sin, cos, inv) = (&fan.sin[lo..hi], &fan.cos[lo..hi], &fan.inv_dn[lo..hi]);
        for (g, t) in t.iter_mut().enumerate() {
            *t = L::scalar((sin[g] * o.x - cos[g] * o.y) * inv[g]);
        }
        for (c, &v) in c.iter_mut().zip(&after[lo..hi]) {
            *c = L::scalar(v);
        }
        if lz < 0.0 {
            t.reverse();
            c.reverse();
        }
        Some(fan.after[g_in])
    }

    /// `cos theta` at time `t`.
    fn cos_theta(&self, t: f64) -> f64 {
        (self.o.z + t * self.d.z) / (self.b2 + t * t).sqrt()
    }

    /// Appends the line's crossings of the cones to `run`; the offset contribution of the
    /// bin it starts in, or `None` where the scalar walker is to walk it.
    fn cones<L: Lanes>(&self, cones: &ConeView, run: &mut Run<L::Scalar>) -> Option<f64> {
        let o = self.o;
        let t_star = if o.z != 0.0 {
            cones.dz * self.b2 / o.z
        } else {
            f64::INFINITY
        };
        let t_mid = t_star.clamp(self.t_in, self.t_out);
        let u_mid = self.cos_theta(t_mid);
        if t_star > self.t_in && t_star < self.t_out {
            let k = cones.edges_at_or_above(u_mid);
            let near = |j: usize| {
                cones
                    .cos
                    .get(j)
                    .is_some_and(|c| (c - u_mid).abs() < TANGENT_CONE)
            };
            if near(k) || (k > 0 && near(k - 1)) {
                return None;
            }
        }
        let j_in = cones.bin(self.cos_theta(self.t_in));
        let j_mid = cones.bin(u_mid);
        let j_out = cones.bin(self.cos_theta(self.t_out));
        for (from, to, before) in [(j_in, j_mid, true), (j_mid, j_out, false)] {
            self.cone_run::<L>(cones, from, to, t_star, before, run)?;
        }
        Some(cones.contribution(j_in))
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
        let (o, dz) = (self.o, cones.dz);
        let (bh, oz2) = (o.z * dz, o.z * o.z);
        let (cos, cos2, inv_a) = (
            &cones.cos[lo..hi],
            &cones.cos2[lo..hi],
            &cones.inv_a[lo..hi],
        );
        let (t, c) = run.grow(hi - lo);
        let mut finite = true;
        for (m, t) in t.iter_mut().enumerate() {
            let cc = oz2 - cos2[m] * self.b2;
            let a = dz * dz - cos2[m];
            let disc = (bh * bh - a * cc).max(0.0).sqrt();
            let q = -(bh + disc.copysign(bh));
            let (r1, r2) = (q * inv_a[m], cc / q);
            let ok1 = r1.is_finite() && (o.z + r1 * dz) * cos[m] > 0.0 && ((r1 < t_star) == before);
            // The equator's cone is the plane z = 0.
            let root = if cos[m] == 0.0 {
                -o.z / dz
            } else if ok1 {
                r1
            } else {
                r2
            };
            finite &= root.is_finite();
            *t = L::scalar(root);
        }
        let bins = if up {
            &cones.bins[lo + 1..hi + 1]
        } else {
            &cones.bins[lo..hi]
        };
        for (c, &v) in c.iter_mut().zip(bins) {
            *c = L::scalar(v);
        }
        if !up {
            t.reverse();
            c.reverse();
        }
        finite.then_some(())
    }
}
