//! Packet kernels against the scalar walker, lane by lane: the f64 kernels reproduce it
//! bit for bit; the f32 kernels agree except where their documented error allows, and the
//! differences are counted and bounded.

use glam::DVec3;
use proptest::collection::vec;
use proptest::prelude::*;
use proptest::test_runner::TestRunner;
use spherical_traversal::{Convention, Csr, Edges, Kernel, Ray, SphericalGrid, Visit};
use std::f64::consts::TAU;
use std::sync::atomic::{AtomicUsize, Ordering};

use test_support::strategies::{RaySpec, config, grid_spec, ray_spec, ray_spec_near_axis};
use test_support::{
    GridSpec, Rng, bits, f32_packet_kernels, f64_packet_kernels, mixed_rays, physics_grid,
    same_csr_bits, seed_grid, seed_grid_at, stiff_rays, voxel_at,
};

fn grids() -> Vec<(&'static str, SphericalGrid)> {
    let b = SphericalGrid::builder;
    vec![
        (
            "seed uniform",
            seed_grid(Edges::uniform(0.0, 10.0, 16), 12, 10),
        ),
        (
            "seed hollow sectors",
            b(Convention::Seed)
                .center(DVec3::new(1.0, -2.0, 0.5))
                .radial(Edges::log_spaced(0.5, 10.0, 9))
                .polar(Edges::uniform(-0.7, 2.9, 5))
                .azimuthal(Edges::explicit([0.3, 0.5, 1.0, 1.1]))
                .build()
                .unwrap(),
        ),
        (
            "physics uniform",
            physics_grid(Edges::uniform(0.0, 10.0, 12), 9, 11),
        ),
        (
            "physics hollow cap sector",
            b(Convention::Physics)
                .center(DVec3::new(-3.0, 0.0, 2.0))
                .radial(Edges::explicit([1.0, 2.0, 2.5, 6.0, 10.0]))
                .polar(Edges::uniform(0.3, 2.5, 4))
                .azimuthal(Edges::uniform(-1.0, 4.0, 6))
                .build()
                .unwrap(),
        ),
    ]
}

/// Every visit's index and the bits of its times: `==` on `f64` does not tell `-0.0` from
/// `0.0`, and the f64 kernels promise the scalar walker's very bits.
fn csr(grid: &SphericalGrid, rays: &[Ray], kernel: Kernel, threads: usize) -> Csr {
    grid.batch()
        .kernel(kernel)
        .threads(threads)
        .chunk(37)
        .walk_csr(rays)
}

#[test]
fn double_precision_kernels_reproduce_the_scalar_walker_bit_for_bit() {
    for (name, grid) in grids() {
        // A ragged count: the last packet is partly empty for every width.
        let rays = mixed_rays(&grid, 3001, 0xfeed);
        let scalar = csr(&grid, &rays, Kernel::Scalar, 1);
        let hits = (0..rays.len())
            .filter(|&i| !scalar.visits_of(i).is_empty())
            .count();
        assert!(hits > 800, "{name}: only {hits} hits");
        for kernel in f64_packet_kernels() {
            for threads in [1, 2] {
                let packet = csr(&grid, &rays, kernel, threads);
                assert_eq!(packet.errors, scalar.errors, "{name} {kernel:?}");
                for (i, ray) in rays.iter().enumerate() {
                    assert_eq!(
                        bits(packet.visits_of(i)),
                        bits(scalar.visits_of(i)),
                        "{name} {kernel:?} threads {threads} ray {i}: {ray:?}"
                    );
                }
            }
        }
    }
}

/// A ray through the centre at time zero crosses a shell and fan edges there at once: the
/// local times of the tie are `0.0` and `-0.0`, and the packet's minimum and maximum must
/// pick the one the scalar walker picks (x86's `min` returns its second operand on a tie).
#[test]
fn a_tie_of_signed_zeros_is_resolved_as_the_scalar_walker_does() {
    let grid = seed_grid(Edges::uniform(0.0, 1.0, 10), 7, 5);
    let d = DVec3::new(-1.0229007159715953, -7.240944885385961, 6.82073246008577);
    for (t_begin, t_end) in [(-1.0, 1.0), (-10.0, f64::INFINITY)] {
        // Full packets, so that the packet loop (not the hybrid switch) walks them.
        let rays = vec![Ray::with_range(DVec3::ZERO, d, t_begin, t_end); 16];
        let scalar = csr(&grid, &rays, Kernel::Scalar, 1);
        assert!(
            scalar.visits.iter().any(|v| v.t_enter == 0.0),
            "the walk has a transition at time zero"
        );
        for kernel in f64_packet_kernels() {
            let packet = csr(&grid, &rays, kernel, 1);
            assert_eq!(bits(&packet.visits), bits(&scalar.visits), "{kernel:?}");
        }
    }
}

/// Rays that end just after a crossing, within the event tolerance, end in the voxel
/// before it (SPEC section 2: crossings within the tolerance before `t_end` count as at
/// `t_end`), in full packets too, where the packet loop (not the hybrid switch) ends them.
#[test]
fn full_packets_ending_within_the_tolerance_after_a_crossing_end_before_it() {
    let grid = SphericalGrid::builder(Convention::Seed)
        .radial(Edges::uniform(0.0, 1.0, 4))
        .build()
        .unwrap();
    // Sixteen lines across the sphere, each ending a third of its tolerance after it
    // crosses the shell edge r = 0.5 on the way in.
    let rays: Vec<Ray> = (0..16)
        .map(|k| {
            let y = 0.05 + 0.01 * k as f64;
            let origin = DVec3::new(-2.0, y, 0.0);
            let crossing = 2.0 - (0.25 - y * y).sqrt();
            let ray = Ray::new(origin, DVec3::X);
            let tol = grid.time_tolerance(&ray).unwrap();
            Ray::with_range(origin, DVec3::X, 0.0, crossing + tol / 3.0)
        })
        .collect();
    let scalar = csr(&grid, &rays, Kernel::Scalar, 1);
    for (i, ray) in rays.iter().enumerate() {
        let visits = scalar.visits_of(i);
        let last = visits.last().unwrap();
        assert_eq!(
            last.index.radial, 2,
            "ray {i}: ends in the shell outside r = 0.5"
        );
        assert_eq!(last.t_exit, ray.t_end, "ray {i}");
    }
    for kernel in f64_packet_kernels() {
        let packet = csr(&grid, &rays, kernel, 1);
        assert!(same_csr_bits(&packet, &scalar), "{kernel:?}");
    }
}

#[test]
fn packets_of_rays_crossing_many_shells_at_their_own_times_walk_to_their_ends() {
    // A packet counts its lanes' crossings together against its step limit: lanes that
    // cross most of 64 shells in and out, each at its own times (one step of the packet
    // loop per crossing), stay within it and walk as the scalar walker does.
    let grid = SphericalGrid::builder(Convention::Seed)
        .radial(Edges::uniform(0.0, 1.0, 64))
        .build()
        .unwrap();
    let rays: Vec<Ray> = (0..16)
        .map(|k| {
            let k = k as f64;
            let origin = DVec3::new(-2.0 - 0.0137 * k, 0.0031 * k, 0.0017 * k);
            Ray::new(origin, DVec3::new(1.0, 0.001 * k, -0.0007 * k))
        })
        .collect();
    let scalar = csr(&grid, &rays, Kernel::Scalar, 1);
    assert!(scalar.errors.is_empty());
    for i in 0..rays.len() {
        let n = scalar.visits_of(i).len();
        assert!(n > 100, "ray {i}: {n} visits");
    }
    for kernel in f64_packet_kernels() {
        assert!(
            same_csr_bits(&csr(&grid, &rays, kernel, 1), &scalar),
            "{kernel:?}"
        );
    }
    for kernel in f32_packet_kernels() {
        let packet = csr(&grid, &rays, kernel, 1);
        assert!(packet.errors.is_empty(), "{kernel:?}: {:?}", packet.errors);
        assert_eq!(packet.offsets, scalar.offsets, "{kernel:?}");
    }
}

#[test]
fn lanes_through_a_fans_axis_keep_their_jump_while_other_lanes_cross_its_edges() {
    // Lanes whose line meets the azimuthal fan's axis jump by pi there (a pending crossing
    // from their start); in the same packets, lanes that sweep the fan cross its edges
    // first. Three bins give a ring with extra entries (every kernel steps it without the
    // lazy look-ahead), eleven a ring without them (without the look-ahead only in
    // sixteen lanes).
    for bins in [3, 11] {
        let grid = SphericalGrid::builder(Convention::Physics)
            .radial(Edges::uniform(0.0, 4.0, 4))
            .azimuthal(Edges::uniform(0.0, TAU, bins))
            .build()
            .unwrap();
        let through = |k: usize| k.is_multiple_of(5);
        let rays: Vec<Ray> = (0..16)
            .map(|k| {
                let x = k as f64;
                let y = if through(k) { 0.0 } else { 0.2 + 0.05 * x };
                Ray::new(DVec3::new(-3.0, y, 0.4 - 0.05 * x), DVec3::X)
            })
            .collect();
        let scalar = csr(&grid, &rays, Kernel::Scalar, 1);
        assert!(scalar.errors.is_empty(), "{bins} bins: {:?}", scalar.errors);
        let bin_at = |i: usize, t: f64| voxel_at(scalar.visits_of(i), t).unwrap().azimuthal;
        let (before, after) = (bins / 2, 0);
        for i in (0..rays.len()).filter(|&i| through(i)) {
            // Before the axis phi = pi, after it 0.
            assert_eq!(bin_at(i, 2.5), before as u32, "{bins} bins, ray {i}");
            assert_eq!(bin_at(i, 3.5), after, "{bins} bins, ray {i}");
        }
        for i in (0..rays.len()).filter(|&i| !through(i)) {
            // Each sweeping lane changes azimuthal bin before the axis is met at t = 3.
            assert_ne!(bin_at(i, 1.2), bin_at(i, 2.99), "{bins} bins, ray {i}");
        }
        assert_packets_walk_as_the_scalar_walker(&format!("{bins} bins"), &grid, &rays, &scalar);
    }
}

#[test]
fn packets_starting_within_the_tolerance_before_a_fans_edge_start_across_it() {
    // A crossing within the tolerance after `t_begin` counts as at `t_begin`: the walk
    // starts in the bin after the edge, with no sliver before it, in full packets as
    // alone. The lines cross the azimuthal edge phi = pi/2 (the plane x = 0) at t = 2.
    let grid = SphericalGrid::builder(Convention::Physics)
        .radial(Edges::uniform(0.0, 4.0, 4))
        .azimuthal(Edges::uniform(0.0, TAU, 8))
        .build()
        .unwrap();
    let rays: Vec<Ray> = (0..16)
        .map(|k| {
            let k = k as f64;
            let (origin, d) = (DVec3::new(-2.0, 0.3 + 0.1 * k, 0.5 - 0.07 * k), DVec3::X);
            let tol = grid.time_tolerance(&Ray::new(origin, d)).unwrap();
            Ray::with_range(origin, d, 2.0 - tol / 3.0, 10.0)
        })
        .collect();
    let scalar = csr(&grid, &rays, Kernel::Scalar, 1);
    assert!(scalar.errors.is_empty(), "{:?}", scalar.errors);
    for (i, ray) in rays.iter().enumerate() {
        let first = scalar.visits_of(i)[0];
        assert_eq!(first.index.azimuthal, 1, "ray {i}: starts past pi/2");
        assert_eq!(first.t_enter, ray.t_begin, "ray {i}");
        assert!(first.t_exit > 2.1, "ray {i}: {first:?}");
    }
    assert_packets_walk_as_the_scalar_walker("edge phi = pi/2", &grid, &rays, &scalar);
}

/// The `f64` kernels walk `rays` (one batch, full packets) as the scalar walker did
/// (`scalar`) bit for bit; the `f32` kernels through the same voxels, every time within
/// `4e-6` of the ray's scale (no ray may differ). `what` names the case in failures.
fn assert_packets_walk_as_the_scalar_walker(
    what: &str,
    grid: &SphericalGrid,
    rays: &[Ray],
    scalar: &Csr,
) {
    for kernel in f64_packet_kernels() {
        let packet = csr(grid, rays, kernel, 1);
        assert!(same_csr_bits(&packet, scalar), "{what}, {kernel:?}");
    }
    for kernel in f32_packet_kernels() {
        let packet = csr(grid, rays, kernel, 1);
        assert!(
            packet.errors.is_empty(),
            "{what}, {kernel:?}: {:?}",
            packet.errors
        );
        for (i, ray) in rays.iter().enumerate() {
            let (a, b) = (scalar.visits_of(i), packet.visits_of(i));
            let same = compare_f32(grid, ray, a, b, 4e-6, 1e-5);
            assert_eq!(same, Ok(None), "{what}, {kernel:?}, ray {i}\n{a:?}\n{b:?}");
        }
    }
}

/// Where an f32 walk may differ from the scalar walker's in its voxels (the exceptions of
/// `Kernel`'s documented f32 bound).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Exception {
    /// A visit or a gap between visits, in either walk, shorter than `F32_RESOLUTION` of
    /// the ray's scale: two crossings that f32 cannot order.
    Tie,
    /// The line passes within `1e-6 r_max` of tangent to a shell.
    Tangent,
    /// The line passes within `1e-6 r_max` of a fan's axis ([`near_fan_axis`]).
    FanAxis,
}

/// The scale of `ray`'s times: the time it takes to cross the outer radius plus the
/// magnitude of its time of closest approach (f32 local times carry an error of a few
/// ulps of both).
fn time_scale(grid: &SphericalGrid, ray: &Ray) -> f64 {
    let tc = -(ray.origin - grid.center()).dot(ray.direction) / ray.direction.length_squared();
    grid.r_max() / ray.direction.length() + tc.abs()
}

/// Every enter and exit time of `a` lies within `tol` of one of `b`'s, except the ends of
/// visits and gaps of `a` shorter than `short` (which `b` may have merged away).
fn times_covered(a: &[Visit], b: &[Visit], tol: f64, short: f64) -> Result<(), String> {
    let times = |v: &[Visit]| {
        v.iter()
            .flat_map(|x| [x.t_enter, x.t_exit])
            .collect::<Vec<_>>()
    };
    let tb = times(b);
    let ta = times(a);
    // A time whose neighbour (the next different time either side) is closer than
    // `short` bounds a short visit or gap.
    let kept = (0..ta.len()).filter(|&k| {
        let differs = |j: &usize| ta[*j] != ta[k];
        let before = (0..k).rev().find(differs);
        let after = (k + 1..ta.len()).find(differs);
        let near = |j: Option<usize>| j.is_some_and(|j| (ta[j] - ta[k]).abs() < short);
        !near(before) && !near(after)
    });
    for t in kept.map(|k| ta[k]) {
        let nearest = tb
            .iter()
            .map(|u| (u - t).abs())
            .fold(f64::INFINITY, f64::min);
        if nearest > tol {
            return Err(format!(
                "time {t} is {nearest:e} from the other walk's (> {tol:e})"
            ));
        }
    }
    Ok(())
}

/// Compares an f32 kernel's walk `b` of `ray` with the scalar walker's `a`. The same
/// voxels: every time within `same_tol` of the ray's scale, `TANGENT_TIME` near tangent
/// (`Ok(None)`). Other voxels: only
/// with a documented [`Exception`] whose bounds hold (`Ok(Some(_))`, the first of them):
/// a near tie, with the time in the grid within `chord_tol` of the scale and every time of
/// either walk within `same_tol` plus `F32_RESOLUTION` of a time of the other; near
/// tangent, the same with `TANGENT_TIME` (f32 cannot place such crossings better); near a
/// fan's axis, with nothing bounded.
fn compare_f32(
    grid: &SphericalGrid,
    ray: &Ray,
    a: &[Visit],
    b: &[Visit],
    same_tol: f64,
    chord_tol: f64,
) -> Result<Option<Exception>, String> {
    let scale = time_scale(grid, ray);
    let rel = ray.origin - grid.center();
    let tc = -rel.dot(ray.direction) / ray.direction.length_squared();
    let impact = (rel + ray.direction * tc).length();
    let near_tangent = grid
        .radial_edges()
        .iter()
        .any(|&r| (r - impact).abs() <= 1e-6 * grid.r_max());
    let same = a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.index == y.index);
    if same {
        let tol = if near_tangent { TANGENT_TIME } else { same_tol } * scale;
        for (x, y) in a.iter().zip(b) {
            for (p, q) in [(x.t_enter, y.t_enter), (x.t_exit, y.t_exit)] {
                if (p - q).abs() > tol {
                    return Err(format!(
                        "time {q} vs {p}: {:e} of the scale",
                        (p - q).abs() / scale
                    ));
                }
            }
        }
        return Ok(None);
    }
    // f32 resolves crossings to 64 ulps of the scale, and one at a grazing angle `a` (a
    // shell met just off tangent) to about `eps_f32 / sin a` of it: two crossings within
    // that may swap or merge.
    let grazing = (GRAZING_TIME / shell_sine(grid, impact)).min(TANGENT_TIME);
    let res = F32_RESOLUTION.max(grazing) * scale;
    let short = |v: &[Visit]| {
        v.iter().any(|x| x.dt() < res)
            || v.windows(2)
                .any(|w| w[1].t_enter > w[0].t_exit && w[1].t_enter - w[0].t_exit < res)
    };
    let len = |v: &[Visit]| v.iter().map(|x| x.dt()).sum::<f64>();
    let matched = |tol: f64| -> Result<(), String> {
        if (len(a) - len(b)).abs() > chord_tol * scale {
            return Err(format!("time in the grid {} vs {}", len(b), len(a)));
        }
        times_covered(a, b, tol, res)?;
        times_covered(b, a, tol, res)
    };
    // The first documented exception that applies and whose bounds hold.
    let mut why = Vec::new();
    if short(a) || short(b) {
        match matched(same_tol * scale + res) {
            Ok(()) => return Ok(Some(Exception::Tie)),
            Err(e) => why.push(format!("near tie, but {e}")),
        }
    }
    if near_tangent {
        match matched(TANGENT_TIME * scale) {
            Ok(()) => return Ok(Some(Exception::Tangent)),
            Err(e) => why.push(format!("near tangent, but {e}")),
        }
    }
    if near_fan_axis(grid, ray) {
        return Ok(Some(Exception::FanAxis));
    }
    why.push("the voxels differ".into());
    Err(why.join("; "))
}

/// The smallest sine of the angle at which a line at distance `impact` from the grid's
/// centre meets a shell it crosses (1 if it crosses none).
fn shell_sine(grid: &SphericalGrid, impact: f64) -> f64 {
    grid.radial_edges()
        .iter()
        .filter(|&&r| r > impact)
        .map(|&r| (1.0 - (impact / r).powi(2)).sqrt())
        .fold(1.0, f64::min)
}

/// How far f32 may place a crossing of a shell it passes within `1e-6 r_max` of tangent,
/// relative to the ray's scale: about the half-chord of such a touch, `sqrt(2e-6)`.
const TANGENT_TIME: f64 = 2e-3;

/// Single-precision kernels: local times carry a relative error of a few f32 ulps of the
/// grid's crossing time. A voxel boundary crossed within that error of another may be
/// crossed in the other order or merged, so voxel sequences may differ on such rays, each
/// only with a documented reason and its times still matched ([`compare_f32`]); the test
/// bounds how many rays differ, by reason.
#[test]
fn single_precision_kernels_agree_within_their_error_bound() {
    for (name, grid) in grids() {
        let rays = mixed_rays(&grid, 3001, 0xbeef);
        let scalar = csr(&grid, &rays, Kernel::Scalar, 1);
        for kernel in f32_packet_kernels() {
            let packet = csr(&grid, &rays, kernel, 2);
            assert_eq!(packet.errors, scalar.errors, "{name} {kernel:?}");
            let mut exceptions = std::collections::BTreeMap::new();
            for (i, ray) in rays.iter().enumerate() {
                let (a, b) = (scalar.visits_of(i), packet.visits_of(i));
                match compare_f32(&grid, ray, a, b, 4e-6, 1e-5) {
                    Ok(None) => {}
                    Ok(Some(e)) => *exceptions.entry(e).or_insert(0usize) += 1,
                    Err(why) => panic!("{name} {kernel:?} ray {i} {ray:?}: {why}\n{a:?}\n{b:?}"),
                }
            }
            eprintln!(
                "{name} {kernel:?}: of {} rays, differing: {exceptions:?}",
                rays.len()
            );
            // None differs in native, x86-64-v3 and portable builds; a few near ties may.
            let differing: usize = exceptions.values().sum();
            assert!(differing <= 3, "{name} {kernel:?}: {exceptions:?} differ");
        }
    }
}

/// A ray walked alone by an f32 kernel finishes with the scalar walker's loop from the
/// first step (the hybrid switch), its pending angular crossings recomputed in `f64`, so
/// that edges crossed at the same time stay one transition: here the seed convention's
/// polar and azimuthal edges at `pi/2`, one plane. (Left at their `f32` times, the two
/// crossings of that plane came apart on about a quarter of these rays.)
#[test]
fn rays_walked_alone_by_f32_kernels_keep_the_seed_conventions_shared_plane_one_crossing() {
    let grid = seed_grid(Edges::uniform(0.0, 10.0, 5), 4, 4);
    let mut rng = Rng(7);
    let mut point = |h: f64| DVec3::new(rng.range(-h, h), rng.range(-h, h), rng.range(-h, h));
    let rays: Vec<Ray> = (0..2000)
        .map(|_| {
            let (origin, target) = (point(20.0), point(6.0));
            Ray::new(origin, target - origin)
        })
        .collect();
    for kernel in f32_packet_kernels() {
        let mut differing = 0;
        for (i, ray) in rays.iter().enumerate() {
            let a = grid.walk_vec(ray).unwrap();
            let b = csr(&grid, std::slice::from_ref(ray), kernel, 1);
            match compare_f32(&grid, ray, &a, b.visits_of(0), 4e-6, 1e-5) {
                Ok(None) => {}
                Ok(Some(_)) => differing += 1,
                Err(why) => panic!("{kernel:?} ray {i} {ray:?}: {why}"),
            }
        }
        // None differs in native, x86-64-v3 and portable builds; a few near ties may.
        assert!(
            differing <= 3,
            "{kernel:?}: {differing} of {} differ",
            rays.len()
        );
    }
}

fn stiff_grids() -> Vec<(&'static str, SphericalGrid)> {
    let mut g = grids();
    g.push((
        "unit sphere at 1e7",
        seed_grid_at(
            DVec3::new(1e7, -1e7, 3e6),
            Edges::uniform(0.0, 1.0, 8),
            8,
            8,
        ),
    ));
    g.push((
        "radius 1e-9",
        physics_grid(Edges::uniform(0.0, 1e-9, 6), 6, 6),
    ));
    g.push((
        "1024 bins",
        seed_grid(Edges::uniform(0.0, 1.0, 1024), 1024, 1024),
    ));
    g.push((
        "physics 1024 bins",
        physics_grid(Edges::uniform(0.0, 1.0, 1024), 1024, 1024),
    ));
    g
}

/// Relative resolution of the single-precision kernels' local times (64 f32 ulps of the
/// grid's crossing time).
const F32_RESOLUTION: f64 = 64.0 * f32::EPSILON as f64;

#[test]
fn stiff_and_extreme_rays_through_every_kernel() {
    for (name, grid) in stiff_grids() {
        let tagged = stiff_rays(&grid);
        let rays: Vec<Ray> = tagged.iter().map(|t| t.0).collect();
        let scalar = csr(&grid, &rays, Kernel::Scalar, 1);
        assert!(scalar.visits.len() > 20, "{name}: too few hits");
        for kernel in f64_packet_kernels() {
            let packet = csr(&grid, &rays, kernel, 1);
            assert_eq!(packet, scalar, "{name} {kernel:?}");
            assert!(
                same_csr_bits(&packet, &scalar),
                "{name} {kernel:?}: signs of zero"
            );
        }
        for kernel in f32_packet_kernels() {
            let packet = csr(&grid, &rays, kernel, 1);
            assert_eq!(packet.errors, scalar.errors, "{name} {kernel:?}");
            let mut exceptions = std::collections::BTreeMap::new();
            for (i, &(ray, resolvable)) in tagged.iter().enumerate() {
                let (a, b) = (scalar.visits_of(i), packet.visits_of(i));
                let ctx = format!("{name} {kernel:?} ray {i} {ray:?}");
                // Whatever the sequence (even along a fan's axis), the time spent inside
                // the grid agrees on these rays.
                let len = |v: &[Visit]| v.iter().map(|x| x.dt()).sum::<f64>();
                let scale = time_scale(&grid, &ray);
                assert!(
                    (len(a) - len(b)).abs() <= 1e-5 * scale,
                    "{ctx}: {a:?} vs {b:?}"
                );
                match compare_f32(&grid, &ray, a, b, 1e-5, 1e-5) {
                    Ok(None) => {}
                    Ok(Some(e)) => {
                        // The rays tangent to within 1e-10 are the ones f32 cannot
                        // resolve; the others may differ only by a near tie.
                        assert!(!resolvable || e == Exception::Tie, "{ctx}: {e:?}");
                        *exceptions.entry((resolvable, e)).or_insert(0usize) += 1;
                    }
                    Err(why) => panic!("{ctx}: {why}\n{a:?}\n{b:?}"),
                }
            }
            eprintln!(
                "{name} {kernel:?}: of {} rays, differing: {exceptions:?}",
                rays.len()
            );
            // Measured (native, x86-64-v3, portable builds): at most 2 resolvable rays
            // and 42% of the unresolvable ones differ.
            let unresolvable = tagged.iter().filter(|t| !t.1).count();
            let count = |r: bool| {
                exceptions
                    .iter()
                    .filter(|e| e.0.0 == r)
                    .map(|e| e.1)
                    .sum::<usize>()
            };
            assert!(count(true) <= 4, "{name} {kernel:?}: {exceptions:?}");
            assert!(
                count(false) * 2 <= unresolvable,
                "{name} {kernel:?}: {exceptions:?} of {unresolvable} unresolvable"
            );
        }
    }
}

/// Time in the grid, relative to the ray's scale, that an f32 walk of a random ray may
/// differ by. Crossings at a grazing angle `a` to a boundary carry an error of about
/// `eps / a`: of 600 000 random f32 walks, all but one agreed to `1e-5` of the scale, and
/// that one, grazing a sector's plane, to `1.6e-5`.
const GRAZING_CHORD: f64 = 1e-4;

/// Whether `ray` passes within `1e-6 r_max` of an axis of the grid's fans (z for physics
/// phi and seed polar, y for seed azimuthal). Single precision places the line only to
/// about `1e-7 r_max`, so it may pass such an axis on the other side, and sweep the bins
/// (or a sector's outside) beside it in a time that grows as the edges turn towards the
/// ray's direction: neither its voxel sequence nor its time in the grid is bounded there.
fn near_fan_axis(grid: &SphericalGrid, ray: &Ray) -> bool {
    let rel = ray.origin - grid.center();
    let axes: &[DVec3] = match grid.convention() {
        Convention::Physics => &[DVec3::Z],
        Convention::Seed => &[DVec3::Z, DVec3::Y],
    };
    axes.iter().any(|&u| {
        let n = u.cross(ray.direction);
        let distance = if n.length() > 0.0 {
            rel.dot(n).abs() / n.length()
        } else {
            rel.cross(u).length()
        };
        distance <= 1e-6 * grid.r_max()
    })
}

/// The smallest sine of the angle between `ray` and the planes of the grid's fan edges:
/// f32 places a crossing of a plane met at angle `a` to about `eps_f32 / a` of the scale.
fn fan_sine(grid: &SphericalGrid, ray: &Ray) -> f64 {
    let d = ray.direction.normalize();
    let xy = |e: f64| DVec3::new(-e.sin(), e.cos(), 0.0);
    let xz = |e: f64| DVec3::new(-e.sin(), 0.0, e.cos());
    let planes: Vec<DVec3> = match grid.convention() {
        Convention::Physics => grid.azimuthal_edges().iter().map(|&e| xy(e)).collect(),
        Convention::Seed => (grid.polar_edges().iter().map(|&e| xy(e)))
            .chain(grid.azimuthal_edges().iter().map(|&e| xz(e)))
            .collect(),
    };
    planes.iter().map(|n| n.dot(d).abs()).fold(1.0, f64::min)
}

/// f32 time error of a crossing at a grazing angle `a`, times `sin a`, relative to the
/// ray's scale (32 f32 ulps).
const GRAZING_TIME: f64 = 32.0 * f32::EPSILON as f64;

/// Random packets: a random grid (either convention; sectors, hollow cores, any scale) and
/// 1 to 40 random rays (so every width gets ragged last packets), every kernel against the
/// scalar walker. The f64 kernels must agree bit for bit. An f32 kernel must report the
/// same errors and, ray by ray, agree by [`compare_f32`] to [`GRAZING_CHORD`] of the ray's
/// scale, or [`GRAZING_TIME`] over the sine of its smallest angle to a fan's plane. Returns the f32 walks that differ in their voxels, by exception, and the number
/// of f32 walks.
fn check_packet(spec: &GridSpec, specs: &[RaySpec]) -> Result<([usize; 3], usize), TestCaseError> {
    let grid = spec.build();
    let rays: Vec<Ray> = specs.iter().filter_map(|r| r.ray(&grid)).collect();
    let scalar = csr(&grid, &rays, Kernel::Scalar, 1);
    for kernel in f64_packet_kernels() {
        let packet = csr(&grid, &rays, kernel, 1);
        prop_assert!(
            same_csr_bits(&packet, &scalar),
            "{:?} on {:?}",
            kernel,
            spec
        );
    }
    let mut differing = [0; 3];
    for kernel in f32_packet_kernels() {
        let packet = csr(&grid, &rays, kernel, 1);
        prop_assert_eq!(&packet.errors, &scalar.errors);
        for (i, ray) in rays.iter().enumerate() {
            let (a, b) = (scalar.visits_of(i), packet.visits_of(i));
            let tol = GRAZING_CHORD.max(GRAZING_TIME / fan_sine(&grid, ray));
            match compare_f32(&grid, ray, a, b, tol, tol) {
                Ok(None) => {}
                Ok(Some(e)) => differing[e as usize] += 1,
                Err(why) => {
                    return Err(TestCaseError::fail(format!(
                        "{kernel:?} on {spec:?}, ray {ray:?}: {why}\n{a:?}\n{b:?}"
                    )));
                }
            }
        }
    }
    Ok((differing, 2 * rays.len()))
}

/// Runs [`check_packet`] on 400 random packets (or `PROPTEST_CASES`) of `convention` with
/// rays from `rays`; fails on the first failing case (shrunk), and if more of the f32
/// walks than `max_per_mille` (by exception: near tie, near tangent, near a fan's axis)
/// differ in their voxel sequence.
fn random_packets(convention: Convention, rays: BoxedStrategy<RaySpec>, max_per_mille: [usize; 3]) {
    let differing: [AtomicUsize; 3] = Default::default();
    let walked = AtomicUsize::new(0);
    let mut runner = TestRunner::new(config(400));
    let result = runner.run(
        &(grid_spec(convention), vec(rays, 1..=40)),
        |(spec, rays)| {
            let (d, w) = check_packet(&spec, &rays)?;
            for (total, d) in differing.iter().zip(d) {
                total.fetch_add(d, Ordering::Relaxed);
            }
            walked.fetch_add(w, Ordering::Relaxed);
            Ok(())
        },
    );
    if let Err(e) = result {
        panic!("{e}");
    }
    let differing = differing.map(AtomicUsize::into_inner);
    let walked = walked.into_inner();
    eprintln!(
        "{convention:?}: of {walked} f32 walks, differing in their voxels \
         (near tie, near tangent, near a fan's axis): {differing:?}"
    );
    for (d, max) in differing.iter().zip(max_per_mille) {
        assert!(
            d * 1000 <= max * walked,
            "{differing:?} of {walked} f32 walks differ"
        );
    }
}

#[test]
fn random_packets_seed_convention() {
    random_packets(Convention::Seed, ray_spec().boxed(), [2, 2, 2]);
}

#[test]
fn random_packets_physics_convention() {
    random_packets(Convention::Physics, ray_spec().boxed(), [2, 2, 2]);
}

/// A random packets case: a ray passing 1.1e-6 r_max outside tangent to a shell (just
/// outside the near-tangent class) leaves it 3.7e-5 of its scale after crossing a phi
/// plane, further apart than 64 f32 ulps; at that grazing angle f32 places the shell's
/// crossing to about `eps_f32 / sin a` and crosses the two in the other order, with a
/// visit between them of 1.4e-5 of the scale: a near tie at the grazing crossing's
/// resolution.
#[test]
fn a_crossing_at_a_grazing_angle_may_swap_with_one_within_its_resolution() {
    let grid = SphericalGrid::builder(Convention::Physics)
        .center(DVec3::new(
            -39.36854527815584,
            -32.521920728787904,
            39.803109693648686,
        ))
        .radial(Edges::uniform(1.4964639649303058, 5.281026348472777, 20))
        .polar(Edges::explicit(vec![0.0, std::f64::consts::FRAC_PI_2]))
        .azimuthal(Edges::uniform(-5.578500861113136, 0.14326610229322423, 19))
        .build()
        .unwrap();
    let ray = Ray::with_range(
        DVec3::new(-43.14127710948283, -29.868792163539737, 43.69170980709852),
        DVec3::new(9.902277203560502, 2.017201736802544, -1.6905555236371406),
        -0.06765384575590794,
        0.5020478861809519,
    );
    // A full packet of it: a packet with few live lanes hands them to the scalar walker.
    let rays = [ray; 8];
    let scalar = csr(&grid, &rays, Kernel::Scalar, 1);
    let packet = csr(&grid, &rays, Kernel::F32x8, 1);
    let (a, b) = (scalar.visits_of(0), packet.visits_of(0));
    assert_ne!(
        a.iter().map(|v| v.index).collect::<Vec<_>>(),
        b.iter().map(|v| v.index).collect::<Vec<_>>(),
        "the case no longer differs"
    );
    let tol = GRAZING_CHORD.max(GRAZING_TIME / fan_sine(&grid, &ray));
    assert_eq!(
        compare_f32(&grid, &ray, a, b, tol, tol),
        Ok(Some(Exception::Tie))
    );
}

/// Rays aimed within twice a polar cone's radius of the z axis: phi sweeps fast there, so
/// many walks hold crossings closer than f32 resolves (each difference must still be
/// explained by such a near tie, its times matched). The share varies with the random
/// grids: 28% to 34% in 45 runs of 400 cases, once 35%; the bound is 40%.
#[test]
fn random_packets_near_the_poles() {
    random_packets(
        Convention::Physics,
        ray_spec_near_axis().boxed(),
        [400, 5, 5],
    );
}

/// Rays whose f32 crossing times fell just before `t_begin` or after `t_end` (found by
/// fuzzing): every kernel's visits stay within `[t_begin, t_end]`, in order.
#[test]
// The inputs as found (the first polar edge is pi/2 written out).
#[allow(clippy::approx_constant)]
fn visits_stay_within_the_time_range_in_every_kernel() {
    let s = 2f64.powi(1000);
    let cases = [
        (
            SphericalGrid::builder(Convention::Seed)
                .center(DVec3::new(3000000.0, -0.8999999999999999, 0.75))
                .radial(Edges::uniform(0.0, 0.3, 2))
                .polar(Edges::explicit(vec![1.5707963267948966, 4.71238898038469]))
                .azimuthal(Edges::uniform(2.1700281109593025, 8.453213418138889, 2))
                .build()
                .unwrap(),
            Ray::with_range(
                DVec3::new(2999999.9419432906, -1.021507340494475, 0.6839289420239449),
                DVec3::new(-0.0, -1.0, -0.0),
                0.0,
                0.12754383507063158,
            ),
        ),
        (
            SphericalGrid::builder(Convention::Physics)
                .center(DVec3::new(5.43230922487e-312 * s, 0.0, 0.0))
                .radial(Edges::uniform(0.0, 5.43230922487e-312 * s, 8))
                .polar(Edges::uniform(2.1791794393297446, 2.1801794393297445, 1024))
                .azimuthal(Edges::uniform(3.8816418703204647, 7.507815902794512, 11))
                .build()
                .unwrap(),
            Ray::with_range(
                DVec3::new(
                    6.31043451092e-312 * s,
                    1.08070389552e-312 * s,
                    -9.71485420597e-313 * s,
                ),
                DVec3::splat(5e-324 * s) * DVec3::new(1.0, 1.0, -1.0),
                -1.0,
                1.0,
            ),
        ),
    ];
    for (grid, ray) in &cases {
        assert!(!grid.walk_vec(ray).unwrap().is_empty(), "{ray:?}");
        for &kernel in Kernel::ALL {
            // Alone (its packet finishes with the scalar walker's loop at once) and as a
            // full packet of copies (walked by the packet loop).
            for copies in [1, 16] {
                let rays = vec![*ray; copies];
                let csr = grid.batch().kernel(kernel).threads(1).walk_csr(&rays[..]);
                assert!(csr.errors.is_empty(), "{kernel:?}: {:?}", csr.errors);
                for i in 0..copies {
                    let visits = csr.visits_of(i);
                    assert!(!visits.is_empty(), "{kernel:?}");
                    let mut t = ray.t_begin;
                    for v in visits {
                        assert!(
                            t <= v.t_enter && v.t_enter < v.t_exit && v.t_exit <= ray.t_end,
                            "{kernel:?} {ray:?} x {copies}: {visits:?}"
                        );
                        t = v.t_exit;
                    }
                }
            }
        }
    }
}

/// Every kernel's visits stay maximal (no two touching visits of one voxel) where two
/// crossings fall at one time with the voxel between them outside: rays through the axis
/// of a polar sector wider than pi, which leave the sector and come back into it at the
/// axis. (The `f32` kernels, whose crossings there round together, reported the voxel's
/// stay in two touching parts.)
#[test]
fn visits_stay_maximal_where_crossings_round_together() {
    let grid = SphericalGrid::builder(Convention::Seed)
        .radial(Edges::uniform(0.0, 10.0, 2))
        .polar(Edges::explicit([2.545137371761726, 8.206152488305548]))
        .azimuthal(Edges::uniform(0.0, TAU, 7))
        .build()
        .unwrap();
    let mut rng = Rng(0x3a7e);
    // Rays from near the grid and from 1e10 radii away, where ray times are coarser than
    // the f32 local times.
    let rays: Vec<Ray> = (0..200_000)
        .map(|k| {
            let on_axis = DVec3::new(0.0, 0.0, rng.range(-8.0, 8.0));
            let d = rng.direction() * rng.range(1.0, 30.0);
            let far = if k % 2 == 0 { 1.0 } else { 1e10 };
            Ray::new(on_axis - d * far, d)
        })
        .collect();
    for &kernel in Kernel::ALL {
        let csr = grid.batch().kernel(kernel).threads(1).walk_csr(&rays[..]);
        assert!(csr.errors.is_empty(), "{kernel:?}: {:?}", csr.errors);
        for (i, ray) in rays.iter().enumerate() {
            let v = csr.visits_of(i);
            for w in v.windows(2) {
                assert!(
                    w[0].index != w[1].index || w[0].t_exit != w[1].t_enter,
                    "{kernel:?}: {ray:?}: touching visits of one voxel {w:?}"
                );
            }
        }
    }
}
