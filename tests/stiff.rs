//! Stiff and extreme cases of the walk (SPEC section 2): through the centre, tangent and
//! nearly tangent rays, far origins, extreme direction magnitudes, extreme grid sizes and
//! positions, rays starting or ending on boundaries, rays along the axes, in boundary
//! planes and grazing them, the physics convention's special lines, and sectors.
//!
//! Expected voxel sequences are written out where they are known analytically (the bins
//! from `atan2` of the direction or of points, the half-open rule), with crossing times
//! from the double-double closest approach (`common::LineDD`). Where a sequence is not
//! written out, the walk is checked against the invariants, the analytic chord, the
//! brute-force reference (`common::reference_walk`) and the same line expressed
//! differently (origin moved along the line, direction scaled, grid moved or scaled).

mod common;

use common::*;
use glam::DVec3;
use spherical_traversal::{Convention, Edges, Ray, SphericalGrid, Visit, VoxelIndex};
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI, TAU};

fn vi(r: u32, p: u32, a: u32) -> VoxelIndex {
    VoxelIndex::new(r, p, a)
}

fn indices(visits: &[Visit]) -> Vec<[u32; 3]> {
    visits.iter().map(|v| v.index.to_array()).collect()
}

/// Bound for a time the walker computes from a shell or plane crossing of a
/// well-conditioned ray: 8 ulps of `|t|` and of the grid's crossing time `r_max / |d|`
/// (the closest-approach time, the half-chord or plane offset and the final sum each
/// round once or twice).
fn time_bound(t: f64, r_max: f64, speed: f64) -> f64 {
    8.0 * EPS * (t.abs() + r_max / speed)
}

/// Asserts the walk of `ray` has exactly the voxels `want` (with their times, each to
/// within `time_bound`) and passes the invariants.
#[track_caller]
fn assert_walk(grid: &SphericalGrid, ray: &Ray, want: &[(VoxelIndex, f64, f64)], ctx: &str) {
    let got = grid.walk_vec(ray).unwrap();
    let speed = ray.direction.length();
    let r = grid.r_max();
    let want_idx: Vec<[u32; 3]> = want.iter().map(|w| w.0.to_array()).collect();
    assert_eq!(indices(&got), want_idx, "{ctx}: voxels; got {got:?}");
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        assert_close(
            g.t_enter,
            w.1,
            time_bound(w.1, r, speed),
            &format!("{ctx}: visit {k} t_enter"),
        );
        assert_close(
            g.t_exit,
            w.2,
            time_bound(w.2, r, speed),
            &format!("{ctx}: visit {k} t_exit"),
        );
    }
    check_invariants(grid, ray, &got, ctx);
}

/// The 4 x 4 x 4 seed grid of radius 4: shells at 0,1,2,3,4, planes at multiples of pi/2.
fn grid444(convention: Convention) -> SphericalGrid {
    let polar = match convention {
        Convention::Seed => Edges::uniform(0.0, TAU, 4),
        Convention::Physics => Edges::uniform(0.0, PI, 4),
    };
    SphericalGrid::builder(convention)
        .radial(Edges::uniform(0.0, 4.0, 4))
        .polar(polar)
        .azimuthal(Edges::uniform(0.0, TAU, 4))
        .build()
        .unwrap()
}

/// Times `t0 -/+ sqrt(r^2 - h2)` for unit speed along an axis (h2 exact).
fn axis_crossing(t0: f64, r: f64, h2: f64, sign: f64) -> f64 {
    let half = (DD::new(r) * DD::new(r) - DD::new(h2)).sqrt();
    (DD::new(t0) + DD::new(sign) * half).f()
}

/// The expected walk of a unit-speed axis-aligned ray whose closest approach (impact
/// distance `sqrt(h2)` < 1) is at `t0`, in the 4-shell grid, with the angular bins
/// `before` / `after` the closest approach (which is also where the planes are crossed).
fn axis_walk(
    t0: f64,
    h2: f64,
    before: (u32, u32),
    after: (u32, u32),
) -> Vec<(VoxelIndex, f64, f64)> {
    let t = |r: f64, s: f64| {
        if r == 0.0 {
            t0
        } else {
            axis_crossing(t0, r, h2, s)
        }
    };
    let mut w = Vec::new();
    for i in (0..4u32).rev() {
        let (a, b) = (
            t(f64::from(i + 1), -1.0),
            if i == 0 { t0 } else { t(f64::from(i), -1.0) },
        );
        w.push((vi(i, before.0, before.1), a, b));
    }
    for i in 0..4u32 {
        let (a, b) = (
            if i == 0 { t0 } else { t(f64::from(i), 1.0) },
            t(f64::from(i + 1), 1.0),
        );
        w.push((vi(i, after.0, after.1), a, b));
    }
    w
}

// ---------------------------------------------------------------------------------------
// Through the centre.

/// The expected walk of `o = -k d` (exactly through the centre at `t = k`) in a grid of
/// radial edges `r`: shells N-1..0 with the angles of `-d`, then 0..N-1 with those of `d`.
fn through_centre_expected(
    grid: &SphericalGrid,
    d: DVec3,
    k: f64,
    before: (u32, u32),
    after: (u32, u32),
) -> Vec<(VoxelIndex, f64, f64)> {
    let r = grid.radial_edges();
    let n = r.len() - 1;
    let len = line_dd(&Ray::new(-d * k, d), DVec3::ZERO).len;
    let t = |ri: f64, s: f64| (DD::new(k) + DD::new(s) * DD::new(ri) / len).f();
    let mut w = Vec::new();
    for i in (0..n).rev() {
        w.push((
            vi(i as u32, before.0, before.1),
            t(r[i + 1], -1.0),
            t(r[i], -1.0),
        ));
    }
    for i in 0..n {
        w.push((
            vi(i as u32, after.0, after.1),
            t(r[i], 1.0),
            t(r[i + 1], 1.0),
        ));
    }
    if before == after {
        let merged = (w[n - 1].0, w[n - 1].1, w[n].2);
        w.splice(n - 1..=n, [merged]);
    }
    w
}

/// `k = 2^m` with `k |d| >= 2 r_max`, so `-k d` is exact and outside the grid.
fn start_factor(d: DVec3, r_max: f64) -> f64 {
    2f64.powi((2.0 * r_max / d.length()).log2().ceil() as i32)
}

/// A direction and the (polar, azimuthal) bins of `-d` and of `d`.
type BinsRow = (DVec3, (u32, u32), (u32, u32));

fn bins_of(cl: &Classifier, p: DVec3) -> (u32, u32) {
    (cl.polar_bin(p).unwrap(), cl.azimuthal_bin(p).unwrap())
}

#[test]
fn through_centre_seed_special_directions() {
    // Polar edges at multiples of pi/4 (those at multiples of pi/2 exact), azimuthal at
    // multiples of pi/2. Table: direction, (polar, azimuthal) bins of -d, of d, worked out
    // by hand from atan2(y, x) and atan2(z, x) in [0, 2 pi) (undefined angle = 0).
    let grid = SphericalGrid::builder(Convention::Seed)
        .radial(Edges::uniform(0.0, 10.0, 5))
        .polar(Edges::uniform(0.0, TAU, 8))
        .azimuthal(Edges::uniform(0.0, TAU, 4))
        .build()
        .unwrap();
    assert_eq!(grid.radial_edges(), [0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
    let cl = Classifier::new(&grid);
    let table: &[BinsRow] = &[
        // -d = -x: polar pi (bin 4), az pi (bin 2); d: both 0.
        (DVec3::X, (4, 2), (0, 0)),
        (DVec3::new(1.0, -0.0, -0.0), (4, 2), (0, 0)),
        (-DVec3::X, (0, 0), (4, 2)),
        // -y: polar 3pi/2 (bin 6); on the y axis the azimuthal angle is undefined: 0.
        (DVec3::Y, (6, 0), (2, 0)),
        (-DVec3::Y, (2, 0), (6, 0)),
        // On the z axis the polar angle is undefined: 0; az of -z is 3pi/2 (bin 3).
        (DVec3::Z, (0, 3), (0, 1)),
        (-DVec3::Z, (0, 1), (0, 3)),
        // -d = (-1,0,-1): polar pi, az 5pi/4 (bin 2); d: polar 0, az pi/4 (bin 0).
        (DVec3::new(1.0, 0.0, 1.0), (4, 2), (0, 0)),
        // -d = (0.5,-0.25,0): polar 2pi - 0.4636 (bin 7), az 0; d: polar 2.678 (bin 3), az pi.
        (DVec3::new(-0.5, 0.25, 0.0), (7, 0), (3, 2)),
        // -d = (0,-0.2,-0.9): polar 3pi/2 (bin 6), az 3pi/2 (bin 3); d: pi/2, pi/2.
        (DVec3::new(0.0, 0.2, 0.9), (6, 3), (2, 1)),
        // -d = (-0.3,0,0.7): polar pi, az 1.975 (bin 1); d: polar 0, az 5.117 (bin 3).
        (DVec3::new(0.3, 0.0, -0.7), (4, 1), (0, 3)),
        // Tiny and huge magnitudes do not change the angles.
        (DVec3::new(0.0, 3e-30, 0.0), (6, 0), (2, 0)),
        (DVec3::new(-1e30, 0.0, 0.0), (0, 0), (4, 2)),
    ];
    for &(d, before, after) in table {
        // The table agrees with the atan2 classification of the direction.
        assert_eq!(bins_of(&cl, -d), before, "{d:?}");
        assert_eq!(bins_of(&cl, d), after, "{d:?}");
        let k = start_factor(d, 10.0);
        let ray = Ray::new(-d * k, d);
        let want = through_centre_expected(&grid, d, k, before, after);
        assert_eq!(want.len(), 10);
        assert_walk(&grid, &ray, &want, &format!("{ray:?}"));
        let got = grid.walk_vec(&ray).unwrap();
        // Native indexing: radial N-1..0, 0..N-1; seed indexing: 1..N, N..1.
        let radial: Vec<u32> = got.iter().map(|v| v.index.radial).collect();
        assert_eq!(radial, [4, 3, 2, 1, 0, 0, 1, 2, 3, 4]);
        let seed: Vec<u32> = got.iter().map(|v| v.index.to_seed(5)[0]).collect();
        assert_eq!(seed, [1, 2, 3, 4, 5, 5, 4, 3, 2, 1]);
        assert_chord(&grid, &ray, &got, &format!("{ray:?}"));
        assert_contiguous(&got, &format!("{ray:?}"));
    }
}

#[test]
fn through_centre_seed_random_directions() {
    let mut rng = Rng(0xce47e);
    for (np, na) in [(8, 4), (6, 10), (3, 7)] {
        let grid = SphericalGrid::builder(Convention::Seed)
            .radial(Edges::uniform(0.0, 10.0, 5))
            .polar(Edges::uniform(0.0, TAU, np))
            .azimuthal(Edges::uniform(0.0, TAU, na))
            .build()
            .unwrap();
        let cl = Classifier::new(&grid);
        let mut tested = 0;
        while tested < 60 {
            let d = rng.direction() * 2f64.powi(rng.below(21) as i32 - 10);
            if cl.angular_margin(d) < 1e-9 || cl.angular_margin(-d) < 1e-9 {
                continue; // angle within rounding of an edge: no analytic bin
            }
            tested += 1;
            let (before, after) = (bins_of(&cl, -d), bins_of(&cl, d));
            // Opposite directions: the polar angle jumps by exactly pi.
            let pa = (cl.polar_angle(d) - cl.polar_angle(-d)).rem_euclid(TAU);
            assert!((pa - PI).abs() < 1e-12);
            let k = start_factor(d, 10.0);
            let ray = Ray::new(-d * k, d);
            let want = through_centre_expected(&grid, d, k, before, after);
            assert_walk(&grid, &ray, &want, &format!("np {np} na {na} {ray:?}"));
        }
    }
}

#[test]
fn through_centre_physics() {
    // Theta edges at multiples of pi/4, phi at multiples of pi/4. Table worked out by hand
    // from theta = acos(z / r) and phi = atan2(y, x) (phi on the z axis undefined: 0).
    let grid = SphericalGrid::builder(Convention::Physics)
        .radial(Edges::uniform(0.0, 10.0, 5))
        .polar(Edges::uniform(0.0, PI, 4))
        .azimuthal(Edges::uniform(0.0, TAU, 8))
        .build()
        .unwrap();
    let cl = Classifier::new(&grid);
    let table: &[BinsRow] = &[
        // -z: theta pi closes the last bin (3); +z: theta 0 (bin 0); phi 0 on the axis.
        (DVec3::Z, (3, 0), (0, 0)),
        (-DVec3::Z, (0, 0), (3, 0)),
        // In the plane z = 0 theta is pi/2 exactly: the bin starting at pi/2 (2).
        (DVec3::X, (2, 4), (2, 0)),
        (DVec3::Y, (2, 6), (2, 2)),
        (DVec3::new(0.3, -0.4, 0.0), (2, 2), (2, 6)),
        // d = (1,0,2): theta 0.4636 (bin 0), phi 0; -d: theta pi - 0.4636 (bin 3), phi pi.
        (DVec3::new(1.0, 0.0, 2.0), (3, 4), (0, 0)),
        // d = (-1,-0.5,-3): theta 2.78 (bin 3), phi 3.605 (bin 4); -d: theta 0.357,
        // phi 0.4636 (bins 0, 0).
        (DVec3::new(-1.0, -0.5, -3.0), (0, 0), (3, 4)),
    ];
    for &(d, before, after) in table {
        assert_eq!(bins_of(&cl, -d), before, "{d:?}");
        assert_eq!(bins_of(&cl, d), after, "{d:?}");
        let k = start_factor(d, 10.0);
        let ray = Ray::new(-d * k, d);
        let want = through_centre_expected(&grid, d, k, before, after);
        assert_walk(&grid, &ray, &want, &format!("{ray:?}"));
    }
    // Random directions, on grids with other bin counts.
    let mut rng = Rng(0xf1c5);
    for (nt, np) in [(6, 8), (7, 5)] {
        let grid = physics_grid(Edges::uniform(0.0, 10.0, 5), nt, np);
        let cl = Classifier::new(&grid);
        let mut tested = 0;
        while tested < 60 {
            let d = rng.direction() * rng.range(0.01, 100.0);
            if cl.angular_margin(d) < 1e-9 || cl.angular_margin(-d) < 1e-9 {
                continue;
            }
            tested += 1;
            // theta(-d) = pi - theta(d).
            assert!((cl.polar_angle(-d) - (PI - cl.polar_angle(d))).abs() < 1e-12);
            let k = start_factor(d, 10.0);
            let ray = Ray::new(-d * k, d);
            let want = through_centre_expected(&grid, d, k, bins_of(&cl, -d), bins_of(&cl, d));
            assert_walk(&grid, &ray, &want, &format!("nt {nt} np {np} {ray:?}"));
        }
    }
}

// ---------------------------------------------------------------------------------------
// Tangent and nearly tangent rays.

/// Expected walk in a grid with one angular bin: inward through the shells whose inner
/// radius exceeds `h`, the innermost shell reached (`r_m <= h`) in one piece (a tangent
/// touch is no crossing), outward again; or two runs around the hollow core if `h < r_0`.
fn radial_only_expected(radii: &[f64], line: &LineDD) -> Vec<(VoxelIndex, f64, f64)> {
    let n = radii.len() - 1;
    let sq = |r: f64| DD::new(r) * DD::new(r);
    if line.h2 >= sq(radii[n]) {
        return Vec::new();
    }
    // m: innermost shell reached, -1 for the core.
    let m = (0..=n)
        .rev()
        .find(|&k| sq(radii[k]) <= line.h2)
        .map_or(-1, |k| k as i64);
    let tm = |k: usize| line.crossings(radii[k]).unwrap().0;
    let tp = |k: usize| line.crossings(radii[k]).unwrap().1;
    let mut w = Vec::new();
    for i in ((m + 1) as usize..n).rev() {
        w.push((vi(i as u32, 0, 0), tm(i + 1), tm(i)));
    }
    if m >= 0 {
        let m = m as usize;
        w.push((vi(m as u32, 0, 0), tm(m + 1), tp(m + 1)));
    }
    for i in (m + 1) as usize..n {
        w.push((vi(i as u32, 0, 0), tp(i), tp(i + 1)));
    }
    w
}

/// Compares with the expected walk, each time to within its crossing bound.
#[track_caller]
fn assert_radial_walk(grid: &SphericalGrid, ray: &Ray, h_exact: bool, ctx: &str) -> Vec<Visit> {
    let line = line_dd(ray, grid.center());
    let want = radial_only_expected(grid.radial_edges(), &line);
    let got = grid.walk_vec(ray).unwrap();
    let want_idx: Vec<[u32; 3]> = want.iter().map(|w| w.0.to_array()).collect();
    assert_eq!(indices(&got), want_idx, "{ctx}: got {got:?}");
    // Each expected time is a crossing of a known shell.
    let bound = |t: f64| {
        grid.radial_edges()
            .iter()
            .filter_map(|&r| {
                let (a, b) = line.crossings(r)?;
                (a == t || b == t).then(|| line.crossing_bound(t, r, h_exact))
            })
            .fold(0.0, f64::max)
    };
    for (k, (g, w)) in got.iter().zip(&want).enumerate() {
        assert_close(
            g.t_enter,
            w.1,
            bound(w.1),
            &format!("{ctx}: visit {k} t_enter"),
        );
        assert_close(
            g.t_exit,
            w.2,
            bound(w.2),
            &format!("{ctx}: visit {k} t_exit"),
        );
    }
    check_invariants(grid, ray, &got, ctx);
    assert_chord(grid, ray, &got, ctx);
    got
}

const DELTAS: [f64; 5] = [1e-6, 1e-8, 1e-10, 1e-12, 1e-14];

#[test]
fn tangent_and_nearly_tangent_axis_aligned() {
    // Hollow core r < 1, shells [1,2), [2,3), [3,4); one angular bin. Along +-x at
    // offset y0 the walker's impact distance is y0 exactly, so the side is exact even one
    // ulp away from the shell.
    let grid = SphericalGrid::builder(Convention::Seed)
        .radial(Edges::explicit([1.0, 2.0, 3.0, 4.0]))
        .build()
        .unwrap();
    for (k, r) in [1.0f64, 2.0, 3.0, 4.0].into_iter().enumerate() {
        let mut offsets = vec![
            (r, "exact"),
            (r.next_down(), "1 ulp inside"),
            (r.next_up(), "1 ulp outside"),
        ];
        for d in DELTAS {
            offsets.push((r * (1.0 - d), "inside"));
            offsets.push((r * (1.0 + d), "outside"));
        }
        for (y0, what) in offsets {
            for (o, d) in [
                (DVec3::new(-8.0, y0, 0.0), DVec3::X),
                (DVec3::new(8.0, -y0, 0.0), -DVec3::X),
                (DVec3::new(0.0, y0, -8.0), DVec3::Z),
            ] {
                let ray = Ray::new(o, d);
                let ctx = format!("shell {k} ({what}) {ray:?}");
                let got = assert_radial_walk(&grid, &ray, true, &ctx);
                // The derived expectation, stated directly: inside a shell, the ray visits
                // the shell below it (the core is outside the grid); on or outside it, not.
                let below = got.iter().any(|v| (v.index.radial as usize) < k);
                let gap = got.windows(2).any(|w| w[0].t_exit < w[1].t_enter);
                let inside = y0 < r;
                match k {
                    0 => assert_eq!(gap, inside, "{ctx}"),
                    3 => assert_eq!(got.is_empty(), !inside, "{ctx}"),
                    _ => assert_eq!(below, inside, "{ctx}"),
                }
                if k == 3 && inside {
                    // Just inside the outer sphere: one short visit of the outer shell.
                    assert_eq!(got.len(), 1, "{ctx}");
                }
            }
        }
    }
}

#[test]
fn nearly_tangent_tilted() {
    // Direction (3,4,12) (|d| = 13) with the offset along (4,-3,0)/5, perpendicular to it:
    // the walker's impact distance is good to an ulp or two, far below 1e-14 relative, so
    // the side is still certain; times get the conditioning term of the bound.
    let grid = SphericalGrid::builder(Convention::Seed)
        .radial(Edges::explicit([1.0, 2.0, 3.0, 4.0]))
        .build()
        .unwrap();
    let d = DVec3::new(3.0, 4.0, 12.0);
    let u = DVec3::new(0.8, -0.6, 0.0);
    for (k, r) in [1.0f64, 2.0, 3.0, 4.0].into_iter().enumerate() {
        for delta in DELTAS {
            for sign in [-1.0, 1.0] {
                let h = r * (1.0 + sign * delta);
                let ray = Ray::new(u * h - d, d);
                let ctx = format!("shell {k}, offset {sign:+} {delta:e}: {ray:?}");
                let line = line_dd(&ray, DVec3::ZERO);
                // The constructed line is on the intended side (rounding of the
                // construction is ~1e-16 relative).
                let rr = DD::new(r) * DD::new(r);
                assert_eq!(line.h2 < rr, sign < 0.0, "{ctx}");
                let got = assert_radial_walk(&grid, &ray, false, &ctx);
                let below = got.iter().any(|v| (v.index.radial as usize) < k);
                let gap = got.windows(2).any(|w| w[0].t_exit < w[1].t_enter);
                match k {
                    0 => assert_eq!(gap, sign < 0.0, "{ctx}"),
                    3 => assert_eq!(got.is_empty(), sign > 0.0, "{ctx}"),
                    _ => assert_eq!(below, sign < 0.0, "{ctx}"),
                }
            }
        }
    }
}

#[test]
fn tangent_touch_at_a_plane_crossing() {
    // Seed, shells [1,2),[2,3),[3,4) (hollow), polar edges at multiples of pi/2. The ray
    // (-8,2,0) + t x touches r = 2 at t = 8, exactly where it crosses the polar edge pi/2
    // (the half-plane x = 0, y > 0): one transition, shell 1 throughout, no sliver.
    let grid = SphericalGrid::builder(Convention::Seed)
        .radial(Edges::explicit([1.0, 2.0, 3.0, 4.0]))
        .polar(Edges::uniform(0.0, TAU, 4))
        .build()
        .unwrap();
    let ray = Ray::new(DVec3::new(-8.0, 2.0, 0.0), DVec3::X);
    let (s5, s12) = (5f64.sqrt(), 12f64.sqrt());
    let want = [
        (vi(2, 1, 0), 8.0 - s12, 8.0 - s5),
        (vi(1, 1, 0), 8.0 - s5, 8.0),
        (vi(1, 0, 0), 8.0, 8.0 + s5),
        (vi(2, 0, 0), 8.0 + s5, 8.0 + s12),
    ];
    assert_walk(&grid, &ray, &want, "touch at plane");
    // Starting at the touching point itself: it moves into shell 1 (radius grows).
    let ray = Ray::new(DVec3::new(0.0, 2.0, 0.0), DVec3::X);
    let want = [(vi(1, 0, 0), 0.0, s5), (vi(2, 0, 0), s5, s12)];
    assert_walk(&grid, &ray, &want, "start at touch");
    let got = grid.walk_vec(&ray).unwrap();
    assert_eq!(got[0].t_enter, 0.0);
}

// ---------------------------------------------------------------------------------------
// Far origins and extreme direction magnitudes.

/// Near rays with dyadic coordinates, chosen so that `o - 2^m d` is exact for m <= 42 and
/// their crossings are well separated.
fn near_rays() -> Vec<Ray> {
    [
        (
            DVec3::new(-6.0, 0.40625, 0.15625),
            DVec3::new(1.0, 0.0625, -0.03125),
        ),
        (
            DVec3::new(5.5, -1.25, 0.75),
            DVec3::new(-1.0, 0.125, 0.0625),
        ),
        (
            DVec3::new(0.375, -7.0, 1.125),
            DVec3::new(0.0625, 1.0, -0.125),
        ),
        (DVec3::new(1.5, 0.5, 6.0), DVec3::new(-0.25, -0.1875, -1.0)),
        (DVec3::new(-5.0, -3.0, -4.0), DVec3::new(0.75, 0.5, 0.625)),
    ]
    .into_iter()
    .map(|(o, d)| Ray::new(o, d))
    .collect()
}

fn exact_shift(o: DVec3, d: DVec3, k: f64) -> DVec3 {
    let f = o - d * k;
    for (a, b) in [(o.x, d.x), (o.y, d.y), (o.z, d.z)] {
        assert_eq!(
            two_sum(a, -(b * k)).1,
            0.0,
            "shift of {o:?} by {k} not exact"
        );
    }
    f
}

#[test]
fn far_origins_match_the_near_ray() {
    for grid in [grid444(Convention::Seed), grid444(Convention::Physics)] {
        for near in near_rays() {
            let vn = grid.walk_vec(&near).unwrap();
            assert!(vn.len() >= 4, "{near:?}");
            check_invariants(&grid, &near, &vn, "near");
            assert_chord(&grid, &near, &vn, "near");
            let speed = near.direction.length();
            for m in [14, 20, 27, 34, 42] {
                let k = 2f64.powi(m); // 1.6e4 .. 4.4e12 in units of |d|, r_max = 4
                // Origin moved back along the line by k: times shift by +k.
                let far = Ray::new(exact_shift(near.origin, near.direction, k), near.direction);
                // Origin moved forward by k, walked from -k - 16: times shift by -k.
                let ahead = Ray::with_range(
                    exact_shift(near.origin, near.direction, -k),
                    near.direction,
                    -k - 16.0,
                    f64::INFINITY,
                );
                for (ray, shift) in [(far, k), (ahead, -k)] {
                    let ctx = format!("m {m}, {ray:?}");
                    let tol_far = grid.time_tolerance(&ray).unwrap();
                    // Precondition: the near ray's crossings are much farther apart than
                    // the far ray's (larger) event tolerance, so no merge differs.
                    assert!(vn.iter().all(|v| v.dt() > 2.0 * tol_far), "{ctx}");
                    let vf = grid.walk_vec(&ray).unwrap();
                    assert_eq!(indices(&vf), indices(&vn), "{ctx}");
                    // The far ray's times are f64 near k: rounded to ulps of k (twice:
                    // closest-approach time and final sum), plus the near ray's own error.
                    for (f, n) in vf.iter().zip(&vn) {
                        for (tf, tn) in [(f.t_enter, n.t_enter), (f.t_exit, n.t_exit)] {
                            let tol = 8.0 * EPS * tf.abs() + time_bound(tn, 4.0, speed);
                            assert_close(tf, tn + shift, tol, &ctx);
                        }
                    }
                    check_invariants(&grid, &ray, &vf, &ctx);
                    assert_chord(&grid, &ray, &vf, &ctx);
                    assert_contiguous(&vf, &ctx);
                }
            }
        }
    }
}

#[test]
fn direction_magnitudes_from_1e_minus_30_to_1e30() {
    for grid in [grid444(Convention::Seed), grid444(Convention::Physics)] {
        for near in near_rays() {
            let v1 = grid.walk_vec(&near).unwrap();
            let speed = near.direction.length();
            // Powers of two: the walk is exactly the same, times scaled exactly.
            for e in [-100, -64, -30, -1, 1, 30, 64, 100] {
                let s = 2f64.powi(e); // 7.9e-31 .. 1.3e30
                let ray = Ray::new(near.origin, near.direction * s);
                let ctx = format!("scale 2^{e}: {ray:?}");
                let vs = grid.walk_vec(&ray).unwrap();
                assert_eq!(indices(&vs), indices(&v1), "{ctx}");
                for (a, b) in vs.iter().zip(&v1) {
                    assert_eq!(a.t_enter, b.t_enter / s, "{ctx}");
                    assert_eq!(a.t_exit, b.t_exit / s, "{ctx}");
                }
                check_invariants(&grid, &ray, &vs, &ctx);
                assert_chord(&grid, &ray, &vs, &ctx);
            }
            // Other factors: the rounded direction d*s is a slightly different line (by
            // half an ulp per component), moving each crossing by about eps |t| / sin of
            // the incidence (at least 1/32 for these rays), plus both walks' own errors.
            for s in [1e-30, 3.3e-17, 1e-5, 7.0, 1.7e11, 1e30] {
                let ray = Ray::new(near.origin, near.direction * s);
                let ctx = format!("scale {s:e}: {ray:?}");
                let vs = grid.walk_vec(&ray).unwrap();
                assert_eq!(indices(&vs), indices(&v1), "{ctx}");
                for (a, b) in vs.iter().zip(&v1) {
                    let tol = 64.0 * EPS * (b.t_exit.abs() + 4.0 / speed);
                    assert_close(a.t_enter * s, b.t_enter, tol, &ctx);
                    assert_close(a.t_exit * s, b.t_exit, tol, &ctx);
                }
                check_invariants(&grid, &ray, &vs, &ctx);
                assert_chord(&grid, &ray, &vs, &ctx);
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// Extreme grids.

#[test]
fn unit_sphere_centred_at_1e7() {
    let c = DVec3::new(1e7, -1e7, 1e7);
    for conv in [Convention::Seed, Convention::Physics] {
        let polar = if conv == Convention::Seed {
            Edges::uniform(0.0, TAU, 8)
        } else {
            Edges::uniform(0.0, PI, 6)
        };
        let build = |centre: DVec3| {
            SphericalGrid::builder(conv)
                .center(centre)
                .radial(Edges::uniform(0.0, 1.0, 4))
                .polar(polar.clone())
                .azimuthal(Edges::uniform(0.0, TAU, 8))
                .build()
                .unwrap()
        };
        let far = build(c);
        let home = build(DVec3::ZERO);
        // Dyadic offsets: o = c + rel exactly (ulp of 1e7 is 2^-29), so the walk relative
        // to the centre is the same problem: identical voxels and times, bit for bit.
        for near in near_rays() {
            let rel = near.origin / 4.0;
            let o = c + rel;
            assert_eq!(o - c, rel);
            let ray = Ray::new(o, near.direction);
            let ray0 = Ray::new(rel, near.direction);
            let v = far.walk_vec(&ray).unwrap();
            assert_eq!(v, home.walk_vec(&ray0).unwrap(), "{ray:?}");
            assert!(v.len() >= 3, "{ray:?}");
            check_invariants(&far, &ray, &v, "1e7");
            assert_chord(&far, &ray, &v, "1e7");
        }
        // Arbitrary rays near that centre: invariants, chord and reference.
        let mut rng = Rng(0x1e7);
        for k in 0..100 {
            let ray = rng.ray_through_ball(c, 1.0);
            let ctx = format!("1e7 ray {k} {ray:?}");
            let v = far.walk_vec(&ray).unwrap();
            check_invariants(&far, &ray, &v, &ctx);
            assert_chord(&far, &ray, &v, &ctx);
            assert_contiguous(&v, &ctx);
            let line = line_dd(&ray, c);
            let tol =
                1e-11 * (1.0 / line.speed() + line.tc.f().abs()) + 2.0 * shell_slack(&far, &line);
            assert_same_walk(&v, &reference_walk(&far, &ray), tol, &ctx);
        }
    }
}

#[test]
fn sphere_of_radius_1e_minus_9() {
    let tiny = seed_grid(Edges::uniform(0.0, 1e-9, 4), 8, 8);
    // The same grid scaled by 2^30 (exactly: uniform edges scale with their bounds).
    let s = 2f64.powi(30);
    let big = seed_grid(Edges::uniform(0.0, 1e-9 * s, 4), 8, 8);
    for (a, b) in tiny.radial_edges().iter().zip(big.radial_edges()) {
        assert_eq!(a * s, *b);
    }
    for near in near_rays() {
        // Rays scaled with the grid: origin by 2^-30, same direction: times scale by 2^-30.
        let rb = Ray::new(near.origin * (1e-9 * s / 4.0), near.direction);
        let rt = Ray::new(rb.origin / s, rb.direction);
        let vb = big.walk_vec(&rb).unwrap();
        let vt = tiny.walk_vec(&rt).unwrap();
        assert!(vb.len() >= 3);
        assert_eq!(indices(&vt), indices(&vb), "{rt:?}");
        for (t, b) in vt.iter().zip(&vb) {
            assert_eq!(t.t_enter, b.t_enter / s);
            assert_eq!(t.t_exit, b.t_exit / s);
        }
        check_invariants(&tiny, &rt, &vt, "tiny");
        assert_chord(&tiny, &rt, &vt, "tiny");
    }
    let mut rng = Rng(0x1e9);
    for k in 0..100 {
        let ray = rng.ray_through_ball(DVec3::ZERO, 1e-9);
        let ctx = format!("tiny ray {k} {ray:?}");
        let v = tiny.walk_vec(&ray).unwrap();
        check_invariants(&tiny, &ray, &v, &ctx);
        assert_chord(&tiny, &ray, &v, &ctx);
        assert_contiguous(&v, &ctx);
        let line = line_dd(&ray, DVec3::ZERO);
        let tol =
            1e-11 * (1e-9 / line.speed() + line.tc.f().abs()) + 2.0 * shell_slack(&tiny, &line);
        assert_same_walk(&v, &reference_walk(&tiny, &ray), tol, &ctx);
    }
}

/// Edges strictly inside the arc swept from angle `a` to angle `b` (radians, the sweep
/// shorter than pi, in the sense of `sense`), for a periodic fan.
fn edges_swept(edges: &[f64], a: f64, b: f64, sense: f64) -> usize {
    let span = ((b - a) * sense).rem_euclid(TAU);
    assert!(span < PI);
    edges[..edges.len() - 1]
        .iter()
        .filter(|&&e| {
            let x = ((e - a) * sense).rem_euclid(TAU);
            x > 0.0 && x < span
        })
        .count()
}

#[test]
fn bins_1024_axis_aligned_crossing_counts() {
    // With 1024 bins per axis, a ray along an axis at an offset crosses: each interior
    // shell it reaches twice; each fan edge inside the arc its projected angle sweeps
    // once; each cone edge between its extreme thetas twice (X, Y) or once (Z). The
    // visits are one more than the crossings (no two coincide at these offsets).
    let seed = seed_grid(Edges::uniform(0.0, 1.0, 1024), 1024, 1024);
    let phys = physics_grid(Edges::uniform(0.0, 1.0, 1024), 1024, 1024);
    let offsets = [
        (0.1, 0.05),
        (-0.3, 0.2),
        (0.5, -0.7),
        (-0.01, -0.02),
        (0.123, 0.456),
    ];
    for grid in [&seed, &phys] {
        let radial = grid.radial_edges();
        let fan_p = grid.polar_edges();
        let fan_a = grid.azimuthal_edges();
        for &(p, q) in &offsets {
            for axis in 0..3 {
                // Direction e_axis; the offset in the two other coordinates (cyclic).
                let mut o = [0.0; 3];
                o[axis] = -2.0;
                o[(axis + 1) % 3] = p;
                o[(axis + 2) % 3] = q;
                let mut d = [0.0; 3];
                d[axis] = 1.0;
                let (o, d) = (DVec3::from_array(o), DVec3::from_array(d));
                let ray = Ray::new(o, d);
                let h = (p * p + q * q).sqrt();
                let w = (1.0 - h * h).sqrt();
                let (p_in, p_out) = (o + d * (2.0 - w), o + d * (2.0 + w));
                let shells = 2 * radial[1..1024].iter().filter(|&&r| r > h).count();
                // A fan in the plane (u, v): crossings of the arc from P_in to P_out.
                let fan = |edges: &[f64], u: usize, v: usize| -> usize {
                    let (du, dv) = (d[u], d[v]);
                    if du == 0.0 && dv == 0.0 {
                        return 0; // parallel to the fan's axis: constant angle
                    }
                    let sense = (o[u] * dv - o[v] * du).signum();
                    let a = fan_angle(p_in[u], p_in[v]);
                    let b = fan_angle(p_out[u], p_out[v]);
                    edges_swept(edges, a, b, sense)
                };
                let angular = if grid.convention() == Convention::Seed {
                    fan(fan_p, 0, 1) + fan(fan_a, 0, 2)
                } else {
                    let th = ThetaBins::new(grid.polar_edges());
                    let strictly = |lo: f64, hi: f64| {
                        th.edges
                            .iter()
                            .filter(|&&e| e > lo.min(hi) && e < lo.max(hi))
                            .count()
                    };
                    let cones = if axis == 2 {
                        strictly(theta_of(p_in), theta_of(p_out))
                    } else {
                        // Extreme theta at the closest point to the z axis (x or y = 0).
                        let mut c = o;
                        c[axis] = 0.0;
                        2 * strictly(theta_of(c), theta_of(p_in))
                    };
                    cones + fan(fan_a, 0, 1)
                };
                // Seed, along x: the polar edge pi/2 or 3pi/2 (x = 0, y >< 0) and the
                // azimuthal one (x = 0, z >< 0) are crossed at the same point, x = 0: one
                // transition. No other crossings coincide at these offsets.
                let coincident = usize::from(grid.convention() == Convention::Seed && axis == 0);
                let visits = grid.walk_vec(&ray).unwrap();
                let ctx = format!("{:?} {ray:?}", grid.convention());
                assert_eq!(visits.len(), 1 + shells + angular - coincident, "{ctx}");
                assert!(visits.len() > 100, "{ctx}");
                check_invariants(grid, &ray, &visits, &ctx);
                assert_chord(grid, &ray, &visits, &ctx);
                assert_contiguous(&visits, &ctx);
            }
        }
        // Along the x axis through the centre: 1024 shells in, 1024 out; polar and
        // azimuthal pi (bin 512) before, 0 after (seed); theta pi/2 (bin 512) throughout
        // with phi pi then 0 (physics).
        let ray = Ray::new(DVec3::new(-2.0, 0.0, 0.0), DVec3::X);
        let v = grid.walk_vec(&ray).unwrap();
        assert_eq!(v.len(), 2048);
        for (k, x) in v.iter().enumerate() {
            let r = if k < 1024 { 1023 - k } else { k - 1024 } as u32;
            let want = if grid.convention() == Convention::Seed {
                if k < 1024 {
                    vi(r, 512, 512)
                } else {
                    vi(r, 0, 0)
                }
            } else if k < 1024 {
                vi(r, 512, 512)
            } else {
                vi(r, 512, 0)
            };
            assert_eq!(x.index, want, "visit {k}");
        }
        for (k, x) in v.iter().enumerate().take(1024) {
            // Shell edges j / 1024 are exact: crossings at 2 - r and 2 + r.
            assert_close(x.t_enter, 2.0 - radial[1024 - k], 4.0 * EPS, "entry");
        }
        assert_chord(grid, &ray, &v, "x axis");
        assert_contiguous(&v, "x axis");
    }
}

// ---------------------------------------------------------------------------------------
// Rays starting or ending on boundaries.

#[test]
fn start_on_a_shell() {
    let grid = grid444(Convention::Seed);
    let s11 = 11f64.sqrt();
    // (2,2,1) has r = 3 exactly. Moving in -x the radius falls (r^2 = (2-t)^2 + 5): the
    // ray belongs to shell 2 from t = 0. At t = 2 (x = 0) it crosses the polar edge pi/2
    // and the azimuthal edge pi/2 at once; back at r = 3 at t = 4; out at 2 + sqrt(11).
    let ray = Ray::new(DVec3::new(2.0, 2.0, 1.0), -DVec3::X);
    let want = [
        (vi(2, 0, 0), 0.0, 2.0),
        (vi(2, 1, 1), 2.0, 4.0),
        (vi(3, 1, 1), 4.0, 2.0 + s11),
    ];
    assert_walk(&grid, &ray, &want, "inward from r = 3");
    assert_eq!(grid.walk_vec(&ray).unwrap()[0].t_enter, 0.0);
    // (-2,2,1), r = 3, moving in -x: the radius grows, shell 3 from t = 0.
    let ray = Ray::new(DVec3::new(-2.0, 2.0, 1.0), -DVec3::X);
    assert_walk(
        &grid,
        &ray,
        &[(vi(3, 1, 1), 0.0, s11 - 2.0)],
        "outward from r = 3",
    );
    // Starting on the outer sphere (4,0,0)... moving out: nothing; moving in: the inside.
    let ray = Ray::new(DVec3::new(0.0, 4.0, 0.0), DVec3::Y);
    assert!(grid.walk_vec(&ray).unwrap().is_empty());
    let ray = Ray::new(DVec3::new(0.0, 0.0, 4.0), DVec3::new(1.0, 0.0, -1.0));
    let v = grid.walk_vec(&ray).unwrap();
    // Exactly t_begin: see `start_on_the_outer_sphere_enters_at_t_begin`.
    assert_eq!(v[0].t_enter, 0.0);
    assert_eq!(v[0].index.radial, 3);
    check_invariants(&grid, &ray, &v, "in from the outer sphere");
    assert_chord(&grid, &ray, &v, "in from the outer sphere");
}

/// Crossings within the event tolerance after `t_begin` count as at `t_begin` (a ray
/// starting on a boundary belongs to the voxel it moves into), for the outer sphere as for
/// interior shells and planes (`start_on_a_shell`): starting exactly on it, moving in, the
/// first visit begins at `t_begin` itself, with no gap `[t_begin, t_enter)` in the chord
/// (a rounded entry time once came out an ulp late here). At `t_end` on the outer sphere
/// the last visit ends at `t_end` exactly.
#[test]
fn start_on_the_outer_sphere_enters_at_t_begin() {
    let grid = grid444(Convention::Seed);
    // (0,0,4) and (-4,0,0) are on the outer sphere r = 4; both rays move inward.
    for (o, d) in [
        (DVec3::new(0.0, 0.0, 4.0), DVec3::new(1.0, 0.0, -1.0)),
        (DVec3::new(-4.0, 0.0, 0.0), DVec3::new(1.0, 0.0, 1.0)),
    ] {
        let ray = Ray::new(o, d);
        let v = grid.walk_vec(&ray).unwrap();
        // Got 4.440892098500626e-16 for both.
        assert_eq!(v[0].t_enter, 0.0, "{ray:?}: {:?}", v[0]);
    }
    // The mirror case is exact: ending on the outer sphere at t_end = 4.
    let ray = Ray::with_range(
        DVec3::new(-4.0, 0.0, 0.0),
        DVec3::new(1.0, 0.0, 1.0),
        0.0,
        4.0,
    );
    assert_eq!(grid.walk_vec(&ray).unwrap().last().unwrap().t_exit, 4.0);
}

#[test]
fn start_and_end_at_crossing_times() {
    // (-8,2,1) + t x: h^2 = 5; r = 3 at x = -+2 (t = 6, 10), r = 4 at t = 8 -+ sqrt(11);
    // the planes x = 0 (polar pi/2 and azimuthal pi/2) at t = 8.
    let grid = grid444(Convention::Seed);
    let o = DVec3::new(-8.0, 2.0, 1.0);
    let s11 = 11f64.sqrt();
    let full = [
        (vi(3, 1, 1), 8.0 - s11, 6.0),
        (vi(2, 1, 1), 6.0, 8.0),
        (vi(2, 0, 0), 8.0, 10.0),
        (vi(3, 0, 0), 10.0, 8.0 + s11),
    ];
    let range = |a: f64, b: f64| Ray::with_range(o, DVec3::X, a, b);
    assert_walk(&grid, &range(0.0, f64::INFINITY), &full, "full");
    let clip = |a: f64, b: f64| -> Vec<(VoxelIndex, f64, f64)> {
        full.iter()
            .filter(|w| w.2 > a && w.1 < b)
            .map(|w| (w.0, w.1.max(a), w.2.min(b)))
            .collect()
    };
    for (a, b) in [
        (6.0, f64::INFINITY),
        (0.0, 6.0),
        (8.0, 30.0),
        (0.0, 8.0),
        (6.0, 8.0),
        (6.0, 10.0),
    ] {
        let ray = range(a, b);
        let want = clip(a, b);
        assert_walk(&grid, &ray, &want, &format!("[{a}, {b}]"));
        let v = grid.walk_vec(&ray).unwrap();
        // Start / end times are t_begin / t_end themselves where they are inside.
        if a > 0.0 {
            assert_eq!(v[0].t_enter, a);
        }
        if b < 8.0 + s11 {
            assert_eq!(v.last().unwrap().t_exit, b);
        }
    }
    // Empty ranges inside the grid and at a crossing: no visit of zero length.
    for t in [6.0, 7.0, 8.0] {
        assert!(grid.walk_vec(&range(t, t)).unwrap().is_empty());
    }
    // One ulp off a crossing: within the event tolerance it counts as at the crossing,
    // and no sliver (shorter than the tolerance) is reported.
    let tol = grid.time_tolerance(&range(0.0, 1.0)).unwrap();
    assert!(tol > 4.0 * EPS * 8.0 && tol < 1e-12);
    for (a, b, first, last) in [
        (6f64.next_down(), 30.0, vi(2, 1, 1), vi(3, 0, 0)),
        (6f64.next_up(), 30.0, vi(2, 1, 1), vi(3, 0, 0)),
        (8f64.next_down(), 30.0, vi(2, 0, 0), vi(3, 0, 0)),
        (0.0, 8f64.next_up(), vi(3, 1, 1), vi(2, 1, 1)),
        (0.0, 8f64.next_down(), vi(3, 1, 1), vi(2, 1, 1)),
        (0.0, 10f64.next_up(), vi(3, 1, 1), vi(2, 0, 0)),
    ] {
        let ray = range(a, b);
        let v = grid.walk_vec(&ray).unwrap();
        let ctx = format!("[{a:?}, {b:?}] {v:?}");
        assert_eq!(v[0].index, first, "{ctx}");
        assert_eq!(v.last().unwrap().index, last, "{ctx}");
        assert!(v.iter().all(|x| x.dt() > tol), "{ctx}");
        if a > 0.0 {
            assert_eq!(v[0].t_enter, a, "{ctx}");
        }
        if b < 8.0 + s11 {
            assert_eq!(v.last().unwrap().t_exit, b, "{ctx}");
        }
        check_invariants(&grid, &ray, &v, &ctx);
        assert_chord(&grid, &ray, &v, &ctx);
    }
}

#[test]
fn start_on_a_plane() {
    let grid = grid444(Convention::Seed);
    // (-2,0,0.5) is on the polar edge pi (the half-plane y = 0, x < 0). Moving into y > 0
    // the polar angle drops below pi: bin 1; into y < 0 it exceeds pi: bin 2. r = 2.06:
    // shell 2; azimuthal atan2(0.5, -2) in (pi/2, pi): bin 1.
    for (d, polar) in [
        (DVec3::new(1.0, 1.0, 0.0), 1),
        (DVec3::new(1.0, -1.0, 0.0), 2),
    ] {
        let ray = Ray::new(DVec3::new(-2.0, 0.0, 0.5), d);
        let v = grid.walk_vec(&ray).unwrap();
        let ctx = format!("{ray:?}");
        assert_eq!(v[0].index, vi(2, polar, 1), "{ctx}");
        assert_eq!(v[0].t_enter, 0.0, "{ctx}");
        // r = 2 is crossed at 2t^2 - 4t + 0.25 = 0, t = 1 - sqrt(14)/4.
        let t1 = 1.0 - 14f64.sqrt() / 4.0;
        assert_close(v[0].t_exit, t1, time_bound(t1, 4.0, d.length()), &ctx);
        check_invariants(&grid, &ray, &v, &ctx);
        assert_chord(&grid, &ray, &v, &ctx);
        let want = reference_walk(&grid, &ray);
        assert_same_walk(&v, &want, 1e-14, &ctx);
    }
}

#[test]
fn start_and_end_at_the_centre() {
    let grid = grid444(Convention::Seed);
    let cl = Classifier::new(&grid);
    let d = DVec3::new(0.3, 0.5, 0.7);
    let len = d.length();
    // From the centre: the voxels of direction d, shells 0..3, crossing r at r / |d|.
    let (p, a) = bins_of(&cl, d);
    let want: Vec<_> = (0..4u32)
        .map(|i| (vi(i, p, a), f64::from(i) / len, f64::from(i + 1) / len))
        .collect();
    let ray = Ray::new(DVec3::ZERO, d);
    assert_walk(&grid, &ray, &want, "from centre");
    assert_eq!(grid.walk_vec(&ray).unwrap()[0].t_enter, 0.0);
    // To the centre: o = -8 d, t_end = 8: shells 3..0 with the voxels of -d.
    let (p, a) = bins_of(&cl, -d);
    let want: Vec<_> = (0..4u32)
        .rev()
        .map(|i| {
            (
                vi(i, p, a),
                8.0 - f64::from(i + 1) / len,
                8.0 - f64::from(i) / len,
            )
        })
        .collect();
    let ray = Ray::with_range(-d * 8.0, d, 0.0, 8.0);
    assert_walk(&grid, &ray, &want, "to centre");
    assert_eq!(grid.walk_vec(&ray).unwrap().last().unwrap().t_exit, 8.0);
    // From the centre by the time range: t_begin = 8 on o = -8 d, the voxels of d.
    let (p, a) = bins_of(&cl, d);
    let want: Vec<_> = (0..4u32)
        .map(|i| {
            (
                vi(i, p, a),
                8.0 + f64::from(i) / len,
                8.0 + f64::from(i + 1) / len,
            )
        })
        .collect();
    let ray = Ray::with_range(-d * 8.0, d, 8.0, f64::INFINITY);
    assert_walk(&grid, &ray, &want, "from centre by range");
    assert_eq!(grid.walk_vec(&ray).unwrap()[0].t_enter, 8.0);
}

// ---------------------------------------------------------------------------------------
// Axis-parallel rays, rays in boundary planes, grazing rays.

#[test]
fn rays_parallel_to_each_axis_seed() {
    // Offsets (0.5, 0.25): h^2 = 0.3125, shells 1..3 crossed twice, closest approach at
    // t = 8 where the ray crosses the fan edges in its way. Bins from atan2 of points
    // before / after (polar atan2(y,x), azimuthal atan2(z,x), edges at multiples of pi/2).
    let grid = grid444(Convention::Seed);
    let h2 = 0.3125;
    let cases = [
        // x axis at y = 0.5, z = 0.25: polar and azimuthal both pi/2-crossed at x = 0.
        (DVec3::new(-8.0, 0.5, 0.25), DVec3::X, (1, 1), (0, 0)),
        (DVec3::new(8.0, 0.5, 0.25), -DVec3::X, (0, 0), (1, 1)),
        // y axis at x = 0.5, z = 0.25: polar from 2pi- (bin 3) to 0+ (bin 0); az constant.
        (DVec3::new(0.5, -8.0, 0.25), DVec3::Y, (3, 0), (0, 0)),
        // z axis at x = 0.5, y = 0.25: polar constant; az bin 3 then 0.
        (DVec3::new(0.5, 0.25, -8.0), DVec3::Z, (0, 3), (0, 0)),
        // z axis at x = -0.5, y = -0.25: polar 5pi/4-ish (bin 2); az (pi, 3pi/2) then
        // (pi/2, pi) across the edge pi (z = 0, x < 0).
        (DVec3::new(-0.5, -0.25, -8.0), DVec3::Z, (2, 2), (2, 1)),
        (DVec3::new(-0.25, 8.0, -0.5), -DVec3::Y, (1, 2), (2, 2)),
    ];
    for (o, d, before, after) in cases {
        let ray = Ray::new(o, d);
        assert_walk(
            &grid,
            &ray,
            &axis_walk(8.0, h2, before, after),
            &format!("{ray:?}"),
        );
    }
}

#[test]
fn rays_parallel_to_each_axis_physics() {
    let grid = grid444(Convention::Physics);
    let h2 = 0.3125;
    // x axis at (y, z) = (0.5, 0.25): theta in [1.107, 1.51] (bin 1) throughout; phi bin 1
    // (x < 0) then 0. y axis at (x, z) = (0.5, 0.25): theta bin 1; phi bin 3 then 0.
    for (o, d, before, after) in [
        (DVec3::new(-8.0, 0.5, 0.25), DVec3::X, (1, 1), (1, 0)),
        (DVec3::new(0.5, -8.0, 0.25), DVec3::Y, (1, 3), (1, 0)),
    ] {
        let ray = Ray::new(o, d);
        assert_walk(
            &grid,
            &ray,
            &axis_walk(8.0, h2, before, after),
            &format!("{ray:?}"),
        );
    }
    // z axis at (x, y) = (0.5, 0.25), rho = sqrt(0.3125): theta falls from near pi to near
    // 0, crossing the cones 3pi/4, pi/2, pi/4 at z = -rho, 0, rho (t = 8 - rho, 8, 8 + rho),
    // all inside shell 0 (|z| < sqrt(1 - rho^2)); phi constant (bin 0).
    let rho = h2.sqrt();
    let t = |r: f64, s: f64| axis_crossing(8.0, r, h2, s);
    let mut want = vec![
        (vi(3, 3, 0), t(4.0, -1.0), t(3.0, -1.0)),
        (vi(2, 3, 0), t(3.0, -1.0), t(2.0, -1.0)),
        (vi(1, 3, 0), t(2.0, -1.0), t(1.0, -1.0)),
        (vi(0, 3, 0), t(1.0, -1.0), 8.0 - rho),
        (vi(0, 2, 0), 8.0 - rho, 8.0),
        (vi(0, 1, 0), 8.0, 8.0 + rho),
        (vi(0, 0, 0), 8.0 + rho, t(1.0, 1.0)),
        (vi(1, 0, 0), t(1.0, 1.0), t(2.0, 1.0)),
        (vi(2, 0, 0), t(2.0, 1.0), t(3.0, 1.0)),
        (vi(3, 0, 0), t(3.0, 1.0), t(4.0, 1.0)),
    ];
    let ray = Ray::new(DVec3::new(0.5, 0.25, -8.0), DVec3::Z);
    assert_walk(&grid, &ray, &want, "physics z axis");
    // The same line walked backwards: reversed order, times mirrored about 8.
    want.reverse();
    for w in &mut want {
        *w = (w.0, 16.0 - w.2, 16.0 - w.1);
    }
    let ray = Ray::new(DVec3::new(0.5, 0.25, 8.0), -DVec3::Z);
    assert_walk(&grid, &ray, &want, "physics -z axis");
}

#[test]
fn rays_in_boundary_planes_seed() {
    let grid = grid444(Convention::Seed);
    // In the plane y = 0 (polar edges 0: y = 0, x > 0; pi: y = 0, x < 0): polar pi (bin 2)
    // for x < 0, 0 (bin 0) for x > 0; the line meets the z axis at x = 0, t = 8, where
    // the azimuthal angle atan2(0.5, x) also crosses pi/2. h^2 = 0.25.
    for y in [0.0, -0.0] {
        let ray = Ray::new(DVec3::new(-8.0, y, 0.5), DVec3::X);
        assert_walk(
            &grid,
            &ray,
            &axis_walk(8.0, 0.25, (2, 1), (0, 0)),
            &format!("{ray:?}"),
        );
    }
    // In the plane z = 0 (azimuthal edges 0 and pi): azimuthal pi (bin 2) for x < 0, 0
    // after; polar atan2(0.5, x) bin 1 then 0.
    let ray = Ray::new(DVec3::new(-8.0, 0.5, 0.0), DVec3::X);
    assert_walk(&grid, &ray, &axis_walk(8.0, 0.25, (1, 2), (0, 0)), "z = 0");
    // In the plane x = 0 along y: polar 3pi/2 (bin 3) for y < 0, pi/2 (bin 1) for y > 0;
    // azimuthal atan2(0.5, 0) = pi/2 exactly: the bin starting at pi/2 (1).
    for x in [0.0, -0.0] {
        let ray = Ray::new(DVec3::new(x, -8.0, 0.5), DVec3::Y);
        assert_walk(
            &grid,
            &ray,
            &axis_walk(8.0, 0.25, (3, 1), (1, 1)),
            &format!("{ray:?}"),
        );
    }
    // In y = 0 along z at x = -0.5: polar pi (bin 2) throughout; azimuthal (pi, 3pi/2)
    // (bin 2) for z < 0, then [pi/2, pi) (bin 1).
    let ray = Ray::new(DVec3::new(-0.5, 0.0, -8.0), DVec3::Z);
    assert_walk(
        &grid,
        &ray,
        &axis_walk(8.0, 0.25, (2, 2), (2, 1)),
        "y = 0 along z",
    );
    // Three polar bins (edges 0, 2pi/3, 4pi/3): y = 0, x < 0 is polar pi, in bin 1.
    let grid3 = seed_grid(Edges::uniform(0.0, 4.0, 4), 3, 4);
    let ray = Ray::new(DVec3::new(-8.0, 0.0, 0.5), DVec3::X);
    assert_walk(
        &grid3,
        &ray,
        &axis_walk(8.0, 0.25, (1, 1), (0, 0)),
        "3 polar bins",
    );
    // Along the y axis itself (the azimuthal fan's axis): the azimuthal angle is
    // undefined everywhere, taken as 0 (bin 0); the polar angle is 3pi/2 then pi/2.
    let ray = Ray::new(DVec3::new(0.0, -8.0, 0.0), DVec3::Y);
    let want = through_centre_expected(&grid, DVec3::Y, 8.0, (3, 0), (1, 0));
    assert_walk(&grid, &ray, &want, "y axis");
}

#[test]
fn sectors_closed_at_the_top_edge() {
    // A seed polar range [0, pi]: the half-plane y = 0, x < 0 is its top edge, which is
    // closed (last bin); y = 0, x > 0 its lower edge (bin 0). The ray in y = 0 is inside
    // the grid all along.
    let grid = SphericalGrid::builder(Convention::Seed)
        .radial(Edges::uniform(0.0, 4.0, 4))
        .polar(Edges::uniform(0.0, PI, 2))
        .azimuthal(Edges::uniform(0.0, TAU, 4))
        .build()
        .unwrap();
    let ray = Ray::new(DVec3::new(-8.0, 0.0, 0.5), DVec3::X);
    assert_walk(
        &grid,
        &ray,
        &axis_walk(8.0, 0.25, (1, 1), (0, 0)),
        "seed [0, pi]",
    );
    // Physics hemispheres: z = 0 (theta pi/2) is the closed top edge of [0, pi/2] and the
    // lower edge of [pi/2, pi].
    for (lo, hi, bin) in [(0.0, FRAC_PI_2, 2), (FRAC_PI_2, PI, 0)] {
        let grid = SphericalGrid::builder(Convention::Physics)
            .radial(Edges::uniform(0.0, 4.0, 4))
            .polar(Edges::uniform(lo, hi, 3))
            .azimuthal(Edges::uniform(0.0, TAU, 4))
            .build()
            .unwrap();
        let ray = Ray::new(DVec3::new(-8.0, 0.5, 0.0), DVec3::X);
        let want = axis_walk(8.0, 0.25, (bin, 1), (bin, 0));
        assert_walk(&grid, &ray, &want, &format!("theta [{lo}, {hi}]"));
    }
}

#[test]
fn physics_equator_and_planes() {
    let grid = grid444(Convention::Physics);
    // Equatorial plane z = 0: theta = pi/2 exactly, the bin starting at pi/2 (2); phi
    // atan2(0.5, x) bin 1 then 0 at x = 0.
    let ray = Ray::new(DVec3::new(-8.0, 0.5, 0.0), DVec3::X);
    assert_walk(
        &grid,
        &ray,
        &axis_walk(8.0, 0.25, (2, 1), (2, 0)),
        "equator",
    );
    // Three theta bins (edges pi/3, 2pi/3): the equator is in bin 1.
    let grid3 = physics_grid(Edges::uniform(0.0, 4.0, 4), 3, 4);
    assert_walk(
        &grid3,
        &ray,
        &axis_walk(8.0, 0.25, (1, 1), (1, 0)),
        "equator, 3 bins",
    );
    // In the plane y = 0 (phi edges 0 and pi) at z = 0.5: phi pi (bin 2) for x < 0, 0
    // after (the line meets the z axis at x = 0, t = 8); theta = atan2(|x|, 0.5) crosses
    // the cone pi/4 at |x| = 0.5 (t = 7.5 and 8.5), inside shell 0.
    let ray = Ray::new(DVec3::new(-8.0, 0.0, 0.5), DVec3::X);
    let t = |r: f64, s: f64| axis_crossing(8.0, r, 0.25, s);
    let want = [
        (vi(3, 1, 2), t(4.0, -1.0), t(3.0, -1.0)),
        (vi(2, 1, 2), t(3.0, -1.0), t(2.0, -1.0)),
        (vi(1, 1, 2), t(2.0, -1.0), t(1.0, -1.0)),
        (vi(0, 1, 2), t(1.0, -1.0), 7.5),
        (vi(0, 0, 2), 7.5, 8.0),
        (vi(0, 0, 0), 8.0, 8.5),
        (vi(0, 1, 0), 8.5, t(1.0, 1.0)),
        (vi(1, 1, 0), t(1.0, 1.0), t(2.0, 1.0)),
        (vi(2, 1, 0), t(2.0, 1.0), t(3.0, 1.0)),
        (vi(3, 1, 0), t(3.0, 1.0), t(4.0, 1.0)),
    ];
    assert_walk(&grid, &ray, &want, "plane y = 0");
}

#[test]
fn physics_on_and_near_the_z_axis() {
    let grid = grid444(Convention::Physics);
    // On the z axis: theta pi (closing the last bin, 3) below the centre, 0 above; phi is
    // undefined on the axis: 0 (bin 0).
    let ray = Ray::new(DVec3::new(0.0, 0.0, -8.0), DVec3::Z);
    let want = through_centre_expected(&grid, DVec3::Z, 8.0, (3, 0), (0, 0));
    assert_walk(&grid, &ray, &want, "z axis");
    // On the axis, with a phi range excluding 0: the whole line is outside the grid.
    let sector = SphericalGrid::builder(Convention::Physics)
        .radial(Edges::uniform(0.0, 4.0, 4))
        .azimuthal(Edges::uniform(FRAC_PI_2, PI, 2))
        .build()
        .unwrap();
    assert!(sector.walk_vec(&ray).unwrap().is_empty());
    // Parallel to the axis at x = 1e-10: theta crosses 3pi/4, pi/2, pi/4 at z = -x0, 0,
    // x0 (cot theta = z / x0), i.e. t = 8 - 1e-10, 8, 8 + 1e-10; phi 0.
    for x0 in [1e-10, 1e-30] {
        let ray = Ray::new(DVec3::new(x0, 0.0, -8.0), DVec3::Z);
        let t = |r: f64, s: f64| axis_crossing(8.0, r, x0 * x0, s);
        let want = [
            (vi(3, 3, 0), t(4.0, -1.0), t(3.0, -1.0)),
            (vi(2, 3, 0), t(3.0, -1.0), t(2.0, -1.0)),
            (vi(1, 3, 0), t(2.0, -1.0), t(1.0, -1.0)),
            (vi(0, 3, 0), t(1.0, -1.0), 8.0 - x0),
            (vi(0, 2, 0), 8.0 - x0, 8.0),
            (vi(0, 1, 0), 8.0, 8.0 + x0),
            (vi(0, 0, 0), 8.0 + x0, t(1.0, 1.0)),
            (vi(1, 0, 0), t(1.0, 1.0), t(2.0, 1.0)),
            (vi(2, 0, 0), t(2.0, 1.0), t(3.0, 1.0)),
            (vi(3, 0, 0), t(3.0, 1.0), t(4.0, 1.0)),
        ];
        let tol = grid.time_tolerance(&ray).unwrap();
        if 2.0 * x0 > 4.0 * tol {
            assert_walk(&grid, &ray, &want, &format!("x0 = {x0:e}"));
        } else {
            // The cone crossings are closer than the event tolerance: one transition
            // at the centre from theta ~ pi to theta ~ 0, as for the axis itself.
            let v = grid.walk_vec(&ray).unwrap();
            check_invariants(&grid, &ray, &v, "x0 tiny");
            assert_eq!(v.len(), 8, "{v:?}");
            assert_eq!(v[3].index, vi(0, 3, 0));
            assert_eq!(v[4].index, vi(0, 0, 0));
            assert_close(v[3].t_exit, 8.0, 2.0 * tol, "x0 tiny");
        }
    }
}

#[test]
fn physics_along_a_cone_generator() {
    // The line through the centre with direction at theta_k = pi/3 (edge 1 of three):
    // before the centre it lies on the cone 2pi/3, after on pi/3. Those cones are not
    // exactly representable, so the bin on each side is one of the two adjacent ones, but
    // it is constant (no spurious crossings, no slivers): exactly 2N visits.
    let grid = physics_grid(Edges::uniform(0.0, 10.0, 5), 3, 4);
    let th = grid.polar_edges()[1];
    for d in [
        DVec3::new(th.sin(), 0.0, th.cos()),
        DVec3::new(0.5 * th.sin(), -0.5 * th.sin() * 3f64.sqrt(), th.cos()),
        DVec3::new(-th.sin(), 0.0, -th.cos()),
    ] {
        let ray = Ray::new(-d * 32.0, d);
        let v = grid.walk_vec(&ray).unwrap();
        let ctx = format!("{ray:?} {v:?}");
        assert_eq!(v.len(), 10, "{ctx}");
        let theta_after = theta_of(d);
        let k_after = (0..3).find(|&j| (grid.polar_edges()[j] - theta_after).abs() < 1e-12);
        let k_before = (0..4).find(|&j| (grid.polar_edges()[j] - (PI - theta_after)).abs() < 1e-12);
        let (ka, kb) = (k_after.unwrap() as u32, k_before.unwrap() as u32);
        for (i, x) in v.iter().enumerate() {
            let (k, r) = if i < 5 { (kb, 4 - i) } else { (ka, i - 5) };
            assert_eq!(x.index.radial, r as u32, "{ctx}");
            assert!(x.index.polar == k || x.index.polar + 1 == k, "{ctx}");
            assert_eq!(
                x.index.polar,
                v[if i < 5 { 0 } else { 9 }].index.polar,
                "{ctx}"
            );
        }
        check_invariants(&grid, &ray, &v, &ctx);
        assert_chord(&grid, &ray, &v, &ctx);
    }
    // Lines parallel to a generator, off the centre: the cone equation degenerates to a
    // linear one (one crossing of the double cone); compare with the reference.
    let mut rng = Rng(0x9e7);
    for k in 0..50 {
        let d = DVec3::new(th.sin(), 0.0, th.cos()) * rng.range(0.5, 2.0);
        let o = rng.in_ball(3.0) - d * 40.0;
        let ray = Ray::new(o, d);
        let ctx = format!("parallel {k} {ray:?}");
        let v = grid.walk_vec(&ray).unwrap();
        check_invariants(&grid, &ray, &v, &ctx);
        assert_chord(&grid, &ray, &v, &ctx);
        let line = line_dd(&ray, DVec3::ZERO);
        let tol =
            1e-11 * (10.0 / line.speed() + line.tc.f().abs()) + 2.0 * shell_slack(&grid, &line);
        assert_same_walk(&v, &reference_walk(&grid, &ray), tol, &ctx);
    }
}

#[test]
fn grazing_a_plane() {
    let grid = grid444(Convention::Seed);
    // y = +-eps off the plane y = 0: polar pi - tiny (bin 1) or pi + tiny (bin 2) for
    // x < 0, then tiny (bin 0) or 2pi - tiny (bin 3); the crossing at x = 0 of the polar
    // edge pi/2 or 3pi/2 coincides with the azimuthal pi/2 crossing. h^2 = 0.0625 + eps^2,
    // which rounds to 0.0625 for these eps.
    for eps in [1e-14, 1e-30, 1e-100, 1e-300] {
        for (y, before, after) in [(eps, (1, 1), (0, 0)), (-eps, (2, 1), (3, 0))] {
            let ray = Ray::new(DVec3::new(-8.0, y, 0.25), DVec3::X);
            let want = axis_walk(8.0, 0.0625 + eps * eps, before, after);
            assert_walk(&grid, &ray, &want, &format!("{ray:?}"));
        }
    }
    // At a relative angle of 1e-14: (-8, -2e-14, 0.25) + t (1, 1e-14, 0) crosses y = 0 at
    // t = 2 (x = -6, outside), and is at y = 6e-14 > 0 at x = 0: polar bin 1 then 0.
    let ray = Ray::new(DVec3::new(-8.0, -2e-14, 0.25), DVec3::new(1.0, 1e-14, 0.0));
    let want = axis_walk(8.0, 0.0625, (1, 1), (0, 0));
    assert_walk(&grid, &ray, &want, "tilted 1e-14");
    // Crossing y = 0 inside the grid at x = -1 (t = 7): polar bin 2 -> 1 there, in shell 0.
    let ray = Ray::new(DVec3::new(-8.0, -7e-14, 0.25), DVec3::new(1.0, 1e-14, 0.0));
    let v = grid.walk_vec(&ray).unwrap();
    let ctx = format!("{ray:?} {v:?}");
    let polar: Vec<u32> = v.iter().map(|x| x.index.polar).collect();
    assert_eq!(polar, [2, 2, 2, 1, 1, 0, 0, 0, 0], "{ctx}");
    assert_eq!(v[3].index, vi(1, 1, 1), "{ctx}");
    assert_close(v[3].t_enter, 7.0, 1e-13, &ctx);
    check_invariants(&grid, &ray, &v, &ctx);
    assert_chord(&grid, &ray, &v, &ctx);
}

// ---------------------------------------------------------------------------------------
// Sectors and re-entry.

#[test]
fn hollow_core_re_entry() {
    // Shells [1,2),[2,3),[3,4); (-8,0.5,0.25) + t x, h^2 = 0.3125 < 1: two runs around the
    // core gap [8 - sqrt(0.6875), 8 + sqrt(0.6875)]; polar and azimuthal bins 1 (x < 0)
    // then 0.
    let grid = seed_grid(Edges::explicit([1.0, 2.0, 3.0, 4.0]), 4, 4);
    let ray = Ray::new(DVec3::new(-8.0, 0.5, 0.25), DVec3::X);
    let t = |r: f64, s: f64| axis_crossing(8.0, r, 0.3125, s);
    let want = [
        (vi(2, 1, 1), t(4.0, -1.0), t(3.0, -1.0)),
        (vi(1, 1, 1), t(3.0, -1.0), t(2.0, -1.0)),
        (vi(0, 1, 1), t(2.0, -1.0), t(1.0, -1.0)),
        (vi(0, 0, 0), t(1.0, 1.0), t(2.0, 1.0)),
        (vi(1, 0, 0), t(2.0, 1.0), t(3.0, 1.0)),
        (vi(2, 0, 0), t(3.0, 1.0), t(4.0, 1.0)),
    ];
    assert_walk(&grid, &ray, &want, "core");
    let v = grid.walk_vec(&ray).unwrap();
    assert!(v[2].t_exit < v[3].t_enter);
    assert_chord(&grid, &ray, &v, "core");
    // Starting inside the core: the first visit is the re-entry.
    let ray = Ray::new(DVec3::new(0.0, 0.5, 0.25), DVec3::X);
    let want = [
        (vi(0, 0, 0), t(1.0, 1.0) - 8.0, t(2.0, 1.0) - 8.0),
        (vi(1, 0, 0), t(2.0, 1.0) - 8.0, t(3.0, 1.0) - 8.0),
        (vi(2, 0, 0), t(3.0, 1.0) - 8.0, t(4.0, 1.0) - 8.0),
    ];
    assert_walk(&grid, &ray, &want, "from the core");
}

#[test]
fn sector_wider_than_pi_re_entered() {
    // Polar range [0, 3pi/2] (edges at multiples of pi/2, exact): the quadrant x > 0,
    // y < 0 is outside. (-3,-4,0.25) + t (1,1,0) is in the third quadrant (bin 2) until
    // x = 0 at t = 3 (polar 3pi/2, the closed top edge), outside until y = 0 at t = 4
    // (polar 0, the lower edge), then in the first quadrant (bin 0). Closest approach
    // t = 3.5 with r^2 = 2 (t - 3.5)^2 + 0.5625; azimuthal bin 1 (x < 0) then 0.
    let grid = SphericalGrid::builder(Convention::Seed)
        .radial(Edges::uniform(0.0, 4.0, 4))
        .polar(Edges::explicit([0.0, FRAC_PI_2, PI, 3.0 * FRAC_PI_2]))
        .azimuthal(Edges::uniform(0.0, TAU, 4))
        .build()
        .unwrap();
    let ray = Ray::new(DVec3::new(-3.0, -4.0, 0.25), DVec3::new(1.0, 1.0, 0.0));
    let t = |r: f64, s: f64| {
        let half = (DD::new(r) * DD::new(r) - DD::new(0.5625)).sqrt() / DD::new(2.0).sqrt();
        (DD::new(3.5) + DD::new(s) * half).f()
    };
    let want = [
        (vi(3, 2, 1), t(4.0, -1.0), t(3.0, -1.0)),
        (vi(2, 2, 1), t(3.0, -1.0), t(2.0, -1.0)),
        (vi(1, 2, 1), t(2.0, -1.0), 3.0),
        (vi(1, 0, 0), 4.0, t(2.0, 1.0)),
        (vi(2, 0, 0), t(2.0, 1.0), t(3.0, 1.0)),
        (vi(3, 0, 0), t(3.0, 1.0), t(4.0, 1.0)),
    ];
    assert_walk(&grid, &ray, &want, "270 degree sector");
    // The same line from the other end.
    let ray = Ray::new(DVec3::new(4.0, 3.0, 0.25), DVec3::new(-1.0, -1.0, 0.0));
    let v = grid.walk_vec(&ray).unwrap();
    let idx: Vec<VoxelIndex> = want.iter().rev().map(|w| w.0).collect();
    assert_eq!(v.iter().map(|x| x.index).collect::<Vec<_>>(), idx);
    assert_close(v[2].t_exit, 3.0, 1e-14, "reverse gap start");
    assert_close(v[3].t_enter, 4.0, 1e-14, "reverse gap end");
    check_invariants(&grid, &ray, &v, "reverse");
}

#[test]
fn sector_straddling_zero() {
    // Polar range [-pi/4, pi/4] in two bins split at 0 (the half-plane y = 0, x > 0).
    // Along (2, -3 + t, z): inside for |y| < 2 (t in (1, 5)), bin 0 for y < 0, bin 1 for
    // y >= 0; r = sqrt(4 + y^2 + z^2) in [2, 3) for these z: shell 2.
    for (lo_a, hi_a, n_a) in [(0.0, TAU, 1), (-0.5, 0.5, 2)] {
        let grid = SphericalGrid::builder(Convention::Seed)
            .radial(Edges::uniform(0.0, 4.0, 4))
            .polar(Edges::uniform(-FRAC_PI_4, FRAC_PI_4, 2))
            .azimuthal(Edges::uniform(lo_a, hi_a, n_a))
            .build()
            .unwrap();
        assert_eq!(grid.polar_edges()[1], 0.0);
        for z in [0.0, 0.25] {
            // Azimuthal atan2(z, 2) is 0 or 0.124: bin 0 of the full circle, bin 1 of
            // [-0.5, 0.5].
            let a = if n_a == 1 { 0 } else { 1 };
            let ray = Ray::new(DVec3::new(2.0, -3.0, z), DVec3::Y);
            let want = [(vi(2, 0, a), 1.0, 3.0), (vi(2, 1, a), 3.0, 5.0)];
            assert_walk(&grid, &ray, &want, &format!("{ray:?}"));
        }
        // Through the wedge's apex line (the z axis): the angle jumps by pi, from the
        // wedge (x > 0) to the opposite side, outside. (4,0.5,0.25) -> (-4,-0.5,0.25).
        let ray = Ray::new(DVec3::new(4.0, 0.5, 0.25), DVec3::new(-1.0, -0.125, 0.0));
        let v = grid.walk_vec(&ray).unwrap();
        check_invariants(&grid, &ray, &v, "apex");
        assert!(v.iter().all(|x| x.index.polar == 1), "{v:?}");
        // It leaves at the apex line (t = 4), or earlier where atan2(0.25, 4 - t) reaches
        // the azimuthal range's top 0.5.
        let end = if n_a == 1 {
            4.0
        } else {
            4.0 - 0.25 / 0.5f64.tan()
        };
        assert_close(v.last().unwrap().t_exit, end, 1e-13, "apex");
    }
}

#[test]
fn sector_boundary_planes() {
    // Seed polar range [0, pi/2]: its top edge is the half-plane x = 0, y > 0 (closed,
    // in the last bin), its lower edge y = 0, x > 0 (bin 0).
    let grid = SphericalGrid::builder(Convention::Seed)
        .radial(Edges::uniform(0.0, 4.0, 4))
        .polar(Edges::uniform(0.0, FRAC_PI_2, 2))
        .azimuthal(Edges::uniform(0.0, TAU, 4))
        .build()
        .unwrap();
    // In x = 0 along y at z = 0.5: y < 0 is polar 3pi/2 (outside); y > 0 is pi/2, the top
    // edge: bin 1. Azimuthal atan2(0.5, 0) = pi/2: bin 1. Enters where the line meets
    // the z axis (t = 8): the expected walk is the outward half of `axis_walk` (the
    // inward half, bins (9, 9) as placeholders, is outside the sector).
    let ray = Ray::new(DVec3::new(0.0, -8.0, 0.5), DVec3::Y);
    let want: Vec<_> = axis_walk(8.0, 0.25, (9, 9), (1, 1))
        .into_iter()
        .skip(4)
        .collect();
    assert_walk(&grid, &ray, &want, "top edge plane");
    // In y = 0 along x at z = 0.5: x < 0 is polar pi (outside), x > 0 polar 0: bin 0.
    let ray = Ray::new(DVec3::new(-8.0, 0.0, 0.5), DVec3::X);
    let want: Vec<_> = axis_walk(8.0, 0.25, (9, 9), (0, 0))
        .into_iter()
        .skip(4)
        .collect();
    assert_walk(&grid, &ray, &want, "lower edge plane");
    // In x = 0 with y < 0 only (o = (0, -8, 0.5), walked to t = 7.5): never inside.
    let ray = Ray::with_range(DVec3::new(0.0, -8.0, 0.5), DVec3::Y, 0.0, 7.5);
    assert!(grid.walk_vec(&ray).unwrap().is_empty());
}

#[test]
fn nearly_through_the_centre() {
    // Lines passing the centre at 10^-k of the radius: the fans sweep half a turn within
    // ~10^-k, their crossings merge once closer than the event tolerance. Checked against
    // the brute-force reference (which merges the same way), the invariants and the chord.
    let grids = [
        seed_grid(Edges::uniform(0.0, 4.0, 4), 6, 8),
        physics_grid(Edges::uniform(0.0, 4.0, 4), 6, 8),
        seed_grid(Edges::uniform(0.0, 1.0, 1024), 1024, 1024),
        physics_grid(Edges::uniform(0.0, 1.0, 1024), 1024, 1024),
    ];
    let mut rng = Rng(0xcea7);
    let mut compared = 0;
    for grid in &grids {
        let r = grid.r_max();
        for k in [1, 3, 6, 9, 12, 13, 14, 15, 16, 18, 30, 100, 300] {
            for _ in 0..6 {
                let d = rng.direction();
                let off = d.any_orthonormal_vector() * (r * 10f64.powi(-k));
                let ray = Ray::new(off - d * (3.0 * r), d * rng.range(0.5, 2.0) / r);
                let ctx = format!("1e-{k}: {ray:?}");
                let v = grid.walk_vec(&ray).unwrap();
                check_invariants(grid, &ray, &v, &ctx);
                assert_chord(grid, &ray, &v, &ctx);
                assert_contiguous(&v, &ctx);
                let line = line_dd(&ray, DVec3::ZERO);
                let tol = grid.time_tolerance(&ray).unwrap()
                    + 1e-11 * (r / line.speed() + line.tc.f().abs());
                // Crossings spaced about the event tolerance apart merge or not by
                // rounding: no unique expected sequence; the invariants still hold.
                let (want, ambiguous) = reference_walk_checked(grid, &ray);
                if !ambiguous {
                    assert_same_walk(&v, &want, tol, &ctx);
                    compared += 1;
                }
            }
        }
    }
    // With 1024 bins two fans' crossings interleave at ~1e-12 spacing once the line
    // passes within ~1e-9 of the centre, so some pair is always about the tolerance
    // apart; the small grids stay unambiguous except near 1e-13 .. 1e-14 (149 of 312).
    assert!(compared > 120, "only {compared} unambiguous rays");
}

/// Asserts that the walk `v` of `ray` is the reference walk's, times within the event
/// tolerance plus 1e-11 of the time scale and the shells' slack, unless the reference
/// finds the order of some crossings ambiguous; returns whether it compared.
#[track_caller]
fn matches_reference(grid: &SphericalGrid, ray: &Ray, v: &[Visit], ctx: &str) -> bool {
    let line = line_dd(ray, grid.center());
    let tol = grid.time_tolerance(ray).unwrap()
        + 1e-11 * (grid.r_max() / line.speed() + line.tc.f().abs())
        + 2.0 * shell_slack(grid, &line);
    let (want, ambiguous) = reference_walk_checked(grid, ray);
    if !ambiguous {
        assert_same_walk(v, &want, tol, ctx);
    }
    !ambiguous
}

/// Theta cones within 1e-9 rad of the axis (nearly a line) and of the equator (nearly a
/// plane, crossed twice within ~1e-9 of each other): the walker against the reference,
/// whose root formulas must not lose the near-equator crossings to cancellation nor make
/// one up near the axis.
#[test]
fn cones_hugging_the_axis_or_the_equator() {
    let grids = [
        SphericalGrid::builder(Convention::Physics)
            .center(DVec3::new(1.0, 0.0, 0.0))
            .radial(Edges::uniform(0.1, 1.0, 1))
            .polar(Edges::uniform(1e-9, PI, 4))
            .azimuthal(Edges::uniform(0.0, TAU, 7))
            .build()
            .unwrap(),
        SphericalGrid::builder(Convention::Physics)
            .radial(Edges::uniform(0.0, 2.0, 3))
            .polar(Edges::explicit([
                0.0,
                1e-9,
                FRAC_PI_2 - 1e-9,
                FRAC_PI_2 + 1e-9,
                PI - 1e-9,
                PI,
            ]))
            .build()
            .unwrap(),
    ];
    let mut rng = Rng(0xc0de);
    let mut compared = 0;
    for grid in &grids {
        let c = grid.center();
        let r = grid.r_max();
        for _ in 0..300 {
            let d = rng.direction();
            let through = c + DVec3::new(
                rng.range(-r, r),
                rng.range(-r, r),
                rng.range(-0.1 * r, 0.1 * r),
            );
            let ray = Ray::new(through - d * (3.0 * r), d);
            let ctx = format!("{ray:?}");
            let v = grid.walk_vec(&ray).unwrap();
            check_invariants(grid, &ray, &v, &ctx);
            assert_chord(grid, &ray, &v, &ctx);
            compared += usize::from(matches_reference(grid, &ray, &v, &ctx));
        }
    }
    assert!(compared > 500, "only {compared} unambiguous rays");
}

/// Theta cones of grids far from unit scale (radii 1e88, 1e150 and 1e-150): the walker
/// against the reference, whose cone roots must not overflow or underflow (their
/// discriminant holds fourth powers of the line's coordinates).
#[test]
fn cones_of_grids_at_extreme_scales() {
    let mut rng = Rng(0x5ca1e);
    let mut compared = 0;
    for scale in [1.5914343565113173e88, 1e150, 1e-150] {
        let grid = SphericalGrid::builder(Convention::Physics)
            .radial(Edges::log_spaced(1e-3 * scale, scale, 6))
            .polar(Edges::uniform(0.0, PI, 10))
            .azimuthal(Edges::uniform(0.0, TAU, 7))
            .build()
            .unwrap();
        let r = grid.r_max();
        for _ in 0..200 {
            let d = rng.direction() * rng.range(0.1, 10.0) * r;
            let through = rng.direction() * rng.range(0.0, r);
            let ray = Ray::new(through - d * 3.0, d);
            let ctx = format!("{ray:?}");
            let v = grid.walk_vec(&ray).unwrap();
            check_invariants(&grid, &ray, &v, &ctx);
            compared += usize::from(matches_reference(&grid, &ray, &v, &ctx));
        }
    }
    assert!(compared > 500, "only {compared} unambiguous rays");
}

#[test]
fn lines_through_the_fan_axes() {
    // Lines meeting the z axis (seed polar / physics phi fan axis) or the y axis (seed
    // azimuthal) at a point off the centre: the projected angle jumps by pi there.
    // Seed and physics, against the reference.
    let grids = [
        seed_grid(Edges::uniform(0.0, 4.0, 4), 6, 8),
        physics_grid(Edges::uniform(0.0, 4.0, 4), 6, 8),
        seed_grid(Edges::explicit([0.5, 1.0, 2.0, 4.0]), 5, 7),
    ];
    let mut rng = Rng(0xa915);
    for grid in &grids {
        for k in 0..200 {
            let s = rng.range(-3.0, 3.0);
            let p = if k % 2 == 0 {
                DVec3::new(0.0, 0.0, s)
            } else {
                DVec3::new(0.0, s, 0.0)
            };
            let d = rng.direction();
            let ray = Ray::with_range(p, d, -8.0, 8.0);
            let ctx = format!("{ray:?}");
            let v = grid.walk_vec(&ray).unwrap();
            check_invariants(grid, &ray, &v, &ctx);
            assert_chord(grid, &ray, &v, &ctx);
            let line = line_dd(&ray, DVec3::ZERO);
            let tol =
                1e-11 * (4.0 / line.speed() + line.tc.f().abs()) + 2.0 * shell_slack(grid, &line);
            assert_same_walk(&v, &reference_walk(grid, &ray), tol, &ctx);
        }
    }
}

#[test]
fn nearly_tangent_to_cones() {
    // A line through a point P of the cone theta_k with a direction in the cone's tangent
    // plane at P (a generator component plus a circumferential one) only touches it.
    // Moved off P by a relative 10^-4 .. 10^-10 towards the convex solid side
    // (theta < theta_k for theta_k < pi/2, theta > theta_k beyond pi/2) it dips into the
    // neighbouring bin around P; moved the other way it stays in its bin there.
    let grid = physics_grid(Edges::uniform(0.0, 4.0, 4), 6, 8);
    let edges = grid.polar_edges().to_vec();
    let mut rng = Rng(0xc0de5);
    let mut compared = 0;
    for k in [1usize, 2, 4, 5] {
        let th = edges[k];
        for _ in 0..8 {
            let phi = rng.range(0.0, TAU);
            let rad = rng.range(1.2, 2.8);
            let g = DVec3::new(th.sin() * phi.cos(), th.sin() * phi.sin(), th.cos());
            let c = DVec3::new(-phi.sin(), phi.cos(), 0.0);
            let e_theta = DVec3::new(th.cos() * phi.cos(), th.cos() * phi.sin(), -th.sin());
            let d = (g * rng.range(-1.0, 1.0) + c * rng.range(0.3, 1.0)).normalize();
            for delta in [1e-4, 1e-6, 1e-8, 1e-10] {
                for sign in [-1.0, 1.0] {
                    // Towards smaller theta is into the solid for the upper cones.
                    let into_solid = (sign < 0.0) == (th < FRAC_PI_2);
                    let p = g * rad + e_theta * (sign * delta * rad);
                    let ray = Ray::new(p - d * 8.0, d);
                    let ctx = format!("theta_{k}, {sign:+} {delta:e}: {ray:?}");
                    let v = grid.walk_vec(&ray).unwrap();
                    check_invariants(&grid, &ray, &v, &ctx);
                    assert_chord(&grid, &ray, &v, &ctx);
                    // The bin at the closest approach to P (t = 8).
                    let at = v
                        .iter()
                        .find(|x| x.t_enter <= 8.0 && 8.0 <= x.t_exit)
                        .expect("inside");
                    let want = match (th < FRAC_PI_2, into_solid) {
                        (true, true) => k - 1,
                        (true, false) => k,
                        (false, true) => k,
                        (false, false) => k - 1,
                    };
                    assert_eq!(at.index.polar as usize, want, "{ctx}: {v:?}");
                    let (r, ambiguous) = reference_walk_checked(&grid, &ray);
                    if !ambiguous {
                        let line = line_dd(&ray, DVec3::ZERO);
                        let tol =
                            1e-9 * (4.0 + line.tc.f().abs()) + 2.0 * shell_slack(&grid, &line);
                        assert_same_walk(&v, &r, tol, &ctx);
                        compared += 1;
                    }
                }
            }
        }
    }
    assert!(compared > 200, "{compared}");
}

/// Lines that meet a fan's axis within rounding (or exactly, or 1e-12 away), coming in
/// along one of its edges: past the axis every kernel must be in the bin of the opposite
/// direction (or outside a sector that does not hold it). Walkers that took such a line
/// as sweeping could find the edge it came along not crossed and keep its first bin to
/// the exit.
#[test]
fn lines_meeting_a_fan_axis_along_an_edge() {
    use spherical_traversal::Kernel;
    // (grid, edge angles, in-plane unit vector of an angle, out-of-plane axis)
    type InPlane = fn(f64) -> DVec3;
    let seed_plane: InPlane = |a| DVec3::new(a.cos(), 0.0, a.sin());
    let physics_plane: InPlane = |a| DVec3::new(a.cos(), a.sin(), 0.0);
    let cases = [
        (
            SphericalGrid::builder(Convention::Seed)
                .radial(Edges::uniform(0.0, 1.0, 1))
                .azimuthal(Edges::uniform(0.0, TAU, 9))
                .build()
                .unwrap(),
            (0..9).map(|k| TAU * k as f64 / 9.0).collect::<Vec<_>>(),
            seed_plane,
            DVec3::Y,
        ),
        (
            SphericalGrid::builder(Convention::Physics)
                .radial(Edges::uniform(0.0, 1.0, 1))
                .azimuthal(Edges::uniform(0.5, 2.0, 3))
                .build()
                .unwrap(),
            (0..=3).map(|k| 0.5 + 1.5 * k as f64 / 3.0).collect(),
            physics_plane,
            DVec3::Z,
        ),
    ];
    let offsets = [
        0.0, 1e-18, -1e-18, 1e-17, -1e-17, 1e-16, -1e-16, 3e-16, -3e-16, 1e-15, -1e-15, 1e-12,
        -1e-12,
    ];
    for (grid, edges, in_plane, w) in &cases {
        let cl = Classifier::new(grid);
        // The rays, and for each a time past the axis and before the exit.
        let (mut rays, mut probes) = (Vec::new(), Vec::new());
        for &a in edges {
            let (e, n) = (in_plane(a), in_plane(a + FRAC_PI_2));
            for &delta in &offsets {
                for (speed, tilt) in [(1.0, 0.3), (0.37, -0.45), (1.9, 0.8), (2.3, 0.05)] {
                    // Along the edge at angle `a` towards the axis, passing it at t = 1 at
                    // a distance `delta` (a quarter of the radius from the centre), then on
                    // at the angle a + pi.
                    let d = (-e + tilt * *w) * speed;
                    rays.push(Ray::new(n * delta + 0.25 * *w - d, d));
                    probes.push(1.2);
                }
            }
        }
        // Two such lines found by fuzzing (the walk kept bin 2 past the axis, and bin 3
        // instead of 4 then 8).
        if grid.convention() == Convention::Physics {
            rays.push(Ray::new(
                DVec3::new(-0.08322936730942848, 0.18185948536513635, -1.6),
                DVec3::new(0.16645873461885696, -0.3637189707302727, 1.6),
            ));
            probes.push(1.2);
        } else {
            rays.push(Ray::new(
                DVec3::new(-1.12763114494309, 0.4, 0.41042417199080267),
                DVec3::new(1.691446717414635, -0.6, -0.615636257986204),
            ));
            probes.push(1.0);
        }
        let scalar: Vec<Vec<Visit>> = rays.iter().map(|r| grid.walk_vec(r).unwrap()).collect();
        for ((ray, visits), &t) in rays.iter().zip(&scalar).zip(&probes) {
            let want = cl.voxel(ray.origin + ray.direction * t - grid.center());
            let got = visits
                .iter()
                .find(|v| v.t_enter <= t && t < v.t_exit)
                .map(|v| v.index);
            assert_eq!(got, want, "{ray:?}: {visits:?}");
            check_invariants(grid, ray, visits, &format!("{ray:?}"));
        }
        for &kernel in Kernel::ALL {
            let csr = grid.batch().kernel(kernel).threads(1).walk_csr(&rays[..]);
            assert!(csr.errors.is_empty(), "{kernel:?}: {:?}", csr.errors);
            for (i, want) in scalar.iter().enumerate() {
                let got = csr.visits_of(i);
                if kernel.is_double() {
                    assert_eq!(got, &want[..], "{kernel:?}: {:?}", rays[i]);
                } else {
                    let t = probes[i];
                    let at = |v: &[Visit]| {
                        v.iter()
                            .find(|v| v.t_enter <= t && t < v.t_exit)
                            .map(|v| v.index)
                    };
                    assert_eq!(at(got), at(want), "{kernel:?}: {:?}: {got:?}", rays[i]);
                }
            }
        }
    }
}

/// The invariant checker's exemption for gaps lying along an angular edge holds only for
/// edges with the outside beyond them (a sector's own ends, which the previous test walks
/// along): a walk that left out the stretch of a ray lying in an edge plane inside the
/// grid is rejected, and the same walk in full is accepted.
#[test]
fn the_checker_rejects_a_gap_along_an_edge_inside_the_grid() {
    // Physics convention, phi edges every pi/2: the half-plane x = 0, y > 0 is the edge
    // between phi bins 0 and 1, with voxels on both sides. The ray lies in it.
    let grid = physics_grid(Edges::uniform(0.0, 1.0, 4), 4, 4);
    let ray = Ray::new(DVec3::new(0.0, 0.5, -2.0), DVec3::Z);
    let visits = grid.walk_vec(&ray).unwrap();
    assert!(visits.len() >= 3, "{visits:?}");
    check_invariants(&grid, &ray, &visits, "the whole walk");
    let mut gap = visits.clone();
    gap.remove(visits.len() / 2);
    let rejected = std::panic::catch_unwind(|| {
        check_invariants(&grid, &ray, &gap, "a visit left out");
    });
    assert!(rejected.is_err(), "a gap inside the grid passed: {gap:?}");
}
