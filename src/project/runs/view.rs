//! What every line of an image shares: per boundary family, the edges' terms of the
//! closed-form crossings and, for an orthographic image, the terms that depend on its
//! direction alone.

use crate::grid::cone_axis::ConeAxis;
use crate::grid::fan_axis::{FanAxis, FanPlane};
use crate::grid::{PolarAxis, SphericalGrid};
use crate::simd::Lanes;
use glam::{DVec2, DVec3};

/// Contribution to a voxel's field offset of a bin outside the grid: the sum of the three
/// families' contributions is negative exactly where one of them is outside (every offset
/// is below `2^30`; the sums are exact in `f32` and `f64` lanes).
pub(super) const OUT: f64 = -1073741824.0; // -2^30

/// A fan's crossing of a boundary whose plane makes an angle below this (its sine) with
/// the view is ill-conditioned (a crossing time's error grows as its inverse): lines
/// crossing one are walked by the scalar walker.
pub(super) const GRAZING_PLANE: f64 = 1e-4;

/// The image's terms of a fan family (half-planes through an axis).
#[derive(Clone, Debug)]
pub(super) struct FanView {
    /// Which two coordinates span the fan's plane.
    pub plane: FanPlane,
    /// Boundaries (edges that change the bin) per turn.
    pub m: usize,
    /// Over three turns (entry `g + m` is boundary `g` of the first turn): each boundary's
    /// pseudo-angle ([`pseudo_angle`]) from `lo`'s (plus the turn, 4), its unit vector,
    /// `1 / (d . n)` with `n` its normal, and the number of ill-conditioned boundaries
    /// before it; in tests, the offset contribution of the gap after it from the axis's
    /// ring, against which [`Family::contribution`] is checked.
    pub rel: Vec<f64>,
    pub cos: Vec<f64>,
    pub sin: Vec<f64>,
    pub inv_dn: Vec<f64>,
    #[cfg(test)]
    pub after: Vec<f64>,
    pub ill_before: Vec<u32>,
    /// The bins' merge constants.
    pub family: Family,
    /// The index of `rel`.
    pub rel_index: Index,
    /// The pseudo-angle of `lo`'s unit vector.
    pub pseudo_lo: f64,
}

impl FanView {
    /// The terms of `axis` for view `d`, its bins' offset contribution `stride`.
    fn new(axis: &FanAxis, d: DVec3, stride: f64) -> Self {
        let len = axis.len as usize;
        let turn = |g: usize| g + len; // ring tables are three turns long
        #[cfg(test)]
        let gap_bin: &[f64] = axis.gap_bin.reals();
        let changes: &[f64] = axis.changes.reals();
        let ring: &[f64] = &axis.ring;
        #[cfg(test)]
        let contribution = |bin: f64| if bin < 0.0 { OUT } else { bin * stride };
        let d2 = project(axis.plane, d);
        let boundaries: Vec<usize> = (0..len).filter(|&g| changes[turn(g)] != 0.0).collect();
        let m = boundaries.len();
        let mut view = FanView {
            plane: axis.plane,
            m,
            rel: Vec::with_capacity(3 * m),
            cos: Vec::with_capacity(3 * m),
            sin: Vec::with_capacity(3 * m),
            inv_dn: Vec::with_capacity(3 * m),
            #[cfg(test)]
            after: Vec::with_capacity(3 * m),
            family: Family {
                bins: axis.n as f64,
                stride,
                turn: m as f64,
                mirror: None,
            },
            ill_before: Vec::with_capacity(3 * m + 1),
            rel_index: Index::new(&[0.0]),
            pseudo_lo: pseudo_angle(DVec2::new(ring[2 * len], ring[2 * len + 1])),
        };
        let mut ill = 0;
        for t in 0..3 {
            for &g in &boundaries {
                let unit = DVec2::new(ring[2 * turn(g)], ring[2 * turn(g) + 1]);
                let dn = unit.x * d2.y - unit.y * d2.x;
                let rel = pseudo_angle(unit) - view.pseudo_lo;
                view.rel
                    .push(rel.rem_euclid(TURN) + (t as f64 - 1.0) * TURN);
                view.cos.push(unit.x);
                view.sin.push(unit.y);
                view.inv_dn.push(1.0 / dn);
                #[cfg(test)]
                view.after.push(contribution(gap_bin[turn(g)]));
                view.ill_before.push(ill);
                ill += (dn.abs() < GRAZING_PLANE) as u32;
            }
        }
        view.ill_before.push(ill);
        view.family.mirror = if m == 0 {
            Some(Mirror::Same)
        } else if m == axis.n as usize
            && m.is_multiple_of(2)
            && (0..m).all(|g| (view.cos[g] + view.cos[g + m / 2]).abs() <= SYMMETRIC)
            && (0..m).all(|g| (view.sin[g] + view.sin[g + m / 2]).abs() <= SYMMETRIC)
        {
            Some(Mirror::HalfTurn)
        } else {
            None
        };
        if m > 0 {
            view.rel_index = Index::new(&view.rel);
        }
        view
    }
}

/// A pseudo-angle's full turn.
pub(super) const TURN: f64 = 4.0;

/// A number in `[-1, 3)` that increases with `p`'s angle `atan2(p.y, p.x)` in `(-pi / 2,
/// 3 pi / 2]` (the "diamond angle": one division where `atan2` takes tens of
/// operations), 0 exactly on the positive x axis and 1, 2 on the others; `p` non-zero.
#[inline(always)]
pub(super) fn pseudo_angle(p: DVec2) -> f64 {
    let a = p.y / (p.x.abs() + p.y.abs());
    if p.x >= 0.0 { a } else { 2.0 - a }
}

/// `p`'s two coordinates in a fan's plane.
#[inline(always)]
pub(super) fn project(plane: FanPlane, p: DVec3) -> DVec2 {
    match plane {
        FanPlane::Xy => DVec2::new(p.x, p.y),
        FanPlane::Xz => DVec2::new(p.x, p.z),
    }
}

/// Entries past the end of the cones' tables, so that a run of crossings is computed in
/// whole vectors of lanes (the roots past its end are dropped).
pub(super) const PAD: usize = crate::simd::MAX_LANES;

/// The image's terms of the physics polar family (cones around the z axis).
#[derive(Clone, Debug)]
pub(super) struct ConeView {
    /// `cos theta_j` of every edge (decreasing), exact at 0, pi/2 and pi, and its square,
    /// and `1 / (d_z^2 - cos^2 theta_j)`, each followed by [`PAD`] copies of its last
    /// value (so that runs are computed in whole vectors).
    pub cos: Vec<f64>,
    /// `-cos theta_j` (increasing) and its index.
    neg_cos: Vec<f64>,
    neg_cos_index: Index,
    pub cos2: Vec<f64>,
    pub inv_a: Vec<f64>,
    /// Number of edges.
    pub edges: usize,
    /// The bins' merge constants.
    pub family: Family,
}

impl ConeView {
    fn new(axis: &ConeAxis, d: DVec3, stride: f64) -> Self {
        let n = axis.cos.len() - 1;
        let padded = |v: &[f64]| {
            let mut v = v.to_vec();
            v.extend([v[n]; PAD]);
            v
        };
        let neg_cos: Vec<f64> = axis.cos.iter().map(|c| -c).collect();
        let inv_a: Vec<f64> = axis.cos2.iter().map(|c2| 1.0 / (d.z * d.z - c2)).collect();
        ConeView {
            neg_cos_index: Index::new(&neg_cos),
            neg_cos,
            inv_a: padded(&inv_a),
            cos: padded(&axis.cos),
            cos2: padded(&axis.cos2),
            edges: n + 1,
            family: Family {
                bins: n as f64,
                stride,
                turn: NO_TURN,
                mirror: (0..=n)
                    .all(|j| (axis.cos[j] + axis.cos[n - j]).abs() <= SYMMETRIC)
                    .then_some(Mirror::Reverse),
            },
        }
    }

    /// The bin of a point with `cos theta = u` (`-1` below the first edge, `n` past the
    /// last: outside).
    #[inline]
    pub fn bin(&self, u: f64) -> i32 {
        self.edges_at_or_above(u) as i32 - 1
    }

    /// The number of edges with `cos theta_j >= u`.
    #[inline]
    pub fn edges_at_or_above(&self, u: f64) -> usize {
        self.neg_cos_index.count(&self.neg_cos, -u)
    }
}

/// The polar family's terms.
#[derive(Clone, Debug)]
pub(super) enum PolarView {
    Fan(FanView),
    Cone(ConeView),
}

/// What the merge needs of a family to turn a bin into its offset contribution.
#[derive(Clone, Copy, Debug)]
pub(super) struct Family {
    /// Number of bins: bins outside `0..bins` are outside the grid.
    pub bins: f64,
    /// The bins' offset stride.
    pub stride: f64,
    /// A fan's boundaries per turn (its bins are gaps over three turns); [`NO_TURN`] for
    /// the other families.
    pub turn: f64,
    /// Where point inversion through the centre takes the family's bins, if onto
    /// themselves.
    pub mirror: Option<Mirror>,
}

/// How point inversion through the grid's centre maps a family's bins onto themselves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Mirror {
    /// Shells, and an angular axis of one bin.
    Same,
    /// Cones whose edges are symmetric about the equator: bin `j` to `n - 1 - j`.
    Reverse,
    /// A full circle of fans whose edges are invariant under a half turn: bin `k` to
    /// `k + n / 2` (mod `n`).
    HalfTurn,
}

/// Edges within this (in their cosines or unit vectors) of their mirror images are taken
/// as symmetric.
const SYMMETRIC: f64 = 8.0 * f64::EPSILON;

/// [`Family::turn`] of a family whose bins do not wrap.
const NO_TURN: f64 = (1u64 << 30) as f64;

impl Family {
    /// A fan's gap over three turns as a gap of one turn (whole turns subtracted).
    #[inline(always)]
    fn in_one_turn<L: Lanes>(&self, bin: L) -> L {
        let (zero, turn) = (L::splat(0.0), L::splat(self.turn));
        bin - (L::select(turn.le(bin), turn, zero) + L::select((turn + turn).le(bin), turn, zero))
    }

    /// `value`'s offset contribution where `bin` is one of the family's bins, `OUT`
    /// elsewhere.
    #[inline(always)]
    fn offset_where_inside<L: Lanes>(&self, bin: L, value: L) -> L {
        let inside = L::splat(0.0).le(bin) & bin.lt(L::splat(self.bins));
        L::select(inside, value * L::splat(self.stride), L::splat(OUT))
    }

    /// The offset contribution of bin `bin` (`OUT` outside), in every lane; `wraps`:
    /// whether the bins may be a fan's gaps over three turns (false for shells).
    #[inline(always)]
    pub fn contribution<L: Lanes>(&self, bin: L, wraps: bool) -> L {
        let bin = if wraps { self.in_one_turn(bin) } else { bin };
        self.offset_where_inside(bin, bin)
    }

    /// The offset contribution of the mirror image ([`Family::mirror`], which must be
    /// set) of bin `bin`, in every lane.
    #[inline(always)]
    pub fn mirrored_contribution<L: Lanes>(&self, bin: L) -> L {
        let bin = self.in_one_turn(bin);
        let n = L::splat(self.bins);
        let image = match self.mirror {
            Some(Mirror::Reverse) => n - L::splat(1.0) - bin,
            Some(Mirror::HalfTurn) => {
                let half = bin + L::splat((self.bins as usize / 2) as f64);
                L::select(n.le(half), half - n, half)
            }
            _ => bin,
        };
        self.offset_where_inside(bin, image)
    }
}

/// Everything an orthographic image's lines share.
#[derive(Clone, Debug)]
pub(super) struct View {
    /// The grid's centre.
    pub center: DVec3,
    /// `r_max`.
    pub r_max: f64,
    /// `r_k^2` of every radial edge, and its index.
    pub r2: Vec<f64>,
    pub r2_index: Index,
    /// The shells' merge constants.
    pub shells: Family,
    pub polar: PolarView,
    pub azimuthal: FanView,
}

impl View {
    /// Whether point inversion through the centre maps every family's bins onto
    /// themselves ([`Family::mirror`]).
    pub fn symmetric(&self) -> bool {
        self.families().iter().all(|f| f.mirror.is_some())
    }

    /// The merge constants of the three families.
    pub fn families(&self) -> [Family; 3] {
        let polar = match &self.polar {
            PolarView::Fan(fan) => fan.family,
            PolarView::Cone(cones) => cones.family,
        };
        [self.shells, polar, self.azimuthal.family]
    }

    /// The terms of `grid` seen along the unit vector `d`.
    pub fn new(grid: &SphericalGrid, d: DVec3) -> Self {
        let [_, np, na] = grid.shape();
        let (s0, s1) = ((np * na) as f64, na as f64);
        let radii = grid.radial_edges();
        let r2: Vec<f64> = radii.iter().map(|r| r * r).collect();
        View {
            center: grid.center(),
            r_max: grid.r_max(),
            r2_index: Index::new(&r2),
            r2,
            shells: Family {
                bins: (radii.len() - 1) as f64,
                stride: s0,
                turn: NO_TURN,
                mirror: Some(Mirror::Same),
            },
            polar: match &grid.polar {
                PolarAxis::Fan(axis) => PolarView::Fan(FanView::new(axis, d, s1)),
                PolarAxis::Cone(axis) => PolarView::Cone(ConeView::new(axis, d, s1)),
            },
            azimuthal: FanView::new(&grid.azimuthal, d, 1.0),
        }
    }
}

/// Counts the entries of an increasing table that are at most `x`, in about one step:
/// the count at the start of `x`'s bucket (of `4 len` uniform buckets over the table's
/// range), then a scan forward. For the per-line searches of shells, cones and fans.
#[derive(Clone, Debug)]
pub(super) struct Index {
    lo: f64,
    /// Buckets per unit of `x`.
    scale: f64,
    /// Entries at most each bucket's start.
    first: Vec<u32>,
}

impl Index {
    /// The index of `table` (increasing, finite).
    pub fn new(table: &[f64]) -> Self {
        let (lo, hi) = (table[0], table[table.len() - 1]);
        let buckets = 4 * table.len();
        let scale = if hi > lo {
            buckets as f64 / (hi - lo)
        } else {
            0.0
        };
        let first = (0..=buckets)
            .map(|b| {
                // Entries that map below bucket `b` lie below every `x` that maps into it
                // (rounding is monotone), so a bucket's count never passes one above `x`.
                table.partition_point(|&v| (v - lo) * scale < b as f64) as u32
            })
            .collect();
        Index { lo, scale, first }
    }

    /// The number of entries of `table` (the one indexed) at most `x`.
    #[inline]
    pub fn count(&self, table: &[f64], x: f64) -> usize {
        let b = ((x - self.lo) * self.scale).clamp(0.0, (self.first.len() - 1) as f64) as usize;
        let mut i = self.first[b] as usize;
        while i < table.len() && table[i] <= x {
            i += 1;
        }
        i
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, TAU};

    #[test]
    fn an_index_counts_the_entries_at_most_x() {
        let tables: [&[f64]; 4] = [
            &[0.0, 1e-300, 0.1, 0.1 + 1e-17, 0.5, 0.5000000000000001, 3.0],
            &[-2.0, -1.0, 7.0],
            &[4.0],
            &[1e-3, 1e-2, 1e-1, 1.0, 10.0, 100.0],
        ];
        for table in tables {
            let index = Index::new(table);
            let mut xs: Vec<f64> = table
                .iter()
                .flat_map(|&v| [v, v.next_down(), v.next_up()])
                .collect();
            xs.extend([-1e300, 1e300, f64::NEG_INFINITY, f64::INFINITY, 0.25, 2.0]);
            for x in xs {
                let want = table.partition_point(|&v| v <= x);
                assert_eq!(index.count(table, x), want, "{table:?} at {x}");
            }
        }
    }

    #[test]
    fn a_fans_gaps_enter_the_bins_of_its_ring() {
        use crate::grid::{Convention, Edges};
        let fans = [
            Edges::uniform(0.0, TAU, 7),
            Edges::uniform(-1.0, 2.5, 6),
            Edges::explicit(vec![0.5, 1.0, 2.0, 4.5, 5.0]),
            Edges::uniform(1.0, 1.0 + TAU, 2),
        ];
        for edges in fans {
            let grid = SphericalGrid::builder(Convention::Physics)
                .radial(Edges::uniform(0.0, 1.0, 2))
                .polar(Edges::uniform(0.3, 2.0, 3))
                .azimuthal(edges.clone())
                .build()
                .unwrap();
            let view = View::new(&grid, DVec3::new(0.3, -0.2, 0.9).normalize());
            let fan = &view.azimuthal;
            assert!(fan.m >= 2, "{edges:?}");
            for g in 0..3 * fan.m {
                let got = fan.family.contribution(wide::f64x4::splat(g as f64), true);
                assert_eq!(got.lane(0), fan.after[g], "{edges:?}: gap {g}");
            }
        }
    }

    #[test]
    fn pseudo_angles_increase_with_the_angle_and_are_exact_on_the_axes() {
        let mut last = f64::NEG_INFINITY;
        for i in 0..4000 {
            let a = -FRAC_PI_2 + 1e-9 + i as f64 * (TAU - 2e-9) / 4000.0;
            let p = pseudo_angle(DVec2::new(a.cos(), a.sin()));
            assert!(p > last, "{a}: {p} after {last}");
            last = p;
        }
        assert_eq!(pseudo_angle(DVec2::new(2.0, 0.0)), 0.0);
        assert_eq!(pseudo_angle(DVec2::new(0.0, 3.0)), 1.0);
        assert_eq!(pseudo_angle(DVec2::new(-1.0, 0.0)), 2.0);
        assert_eq!(pseudo_angle(DVec2::new(0.0, -1.0)), -1.0);
        // The exact sign of a coordinate decides the side of an axis.
        assert!(pseudo_angle(DVec2::new(1.0, 1e-300)) > 0.0);
        assert!(pseudo_angle(DVec2::new(1.0, -1e-300)) < 0.0);
    }
}
