//! The batch API: CSR, per-ray callback and sampler forms agree with each other and with
//! one-by-one scalar walks, bit for bit, whatever the thread count, chunk size and
//! double-precision kernel.

use glam::DVec3;
use spherical_traversal::{
    Convention, Csr, Edges, Kernel, Ray, Rays, RaysSoa, SphericalGrid, Visit, VoxelIndex, WalkError,
};
use std::f64::consts::PI;
use std::sync::Mutex;

/// A small deterministic generator (xorshift), so the rays are the same on every run.
use test_support::{Rng, seed_grid_at};

/// The kernels that reproduce the scalar walker bit for bit.
const DOUBLE_KERNELS: [Kernel; 4] = [Kernel::Scalar, Kernel::F64x4, Kernel::F64x8, Kernel::Auto];

fn grids() -> Vec<SphericalGrid> {
    vec![
        seed_grid_at(
            DVec3::new(0.5, -0.25, 1.0),
            Edges::uniform(0.0, 10.0, 12),
            9,
            7,
        ),
        SphericalGrid::builder(Convention::Physics)
            .radial(Edges::log_spaced(0.5, 10.0, 10))
            .polar(Edges::uniform(0.2, PI - 0.3, 6))
            .azimuthal(Edges::uniform(-1.0, 2.5, 5))
            .build()
            .unwrap(),
    ]
}

/// Hits, misses, rays starting inside, clipped ranges, and invalid rays of every kind
/// (`every_error_kind_is_among_the_rays`), spread over the batch.
fn rays(n: usize, seed: u64) -> Vec<Ray> {
    let mut rng = Rng(seed);
    (0..n)
        .map(|i| match i % 17 {
            2 => Ray::new(DVec3::new(f64::NAN, 0.0, 0.0), DVec3::X),
            5 => Ray::new(DVec3::ZERO, DVec3::ZERO),
            7 => Ray::new(DVec3::splat(-20.0), DVec3::new(1.0, f64::INFINITY, 1.0)),
            11 => Ray::with_range(DVec3::ONE, DVec3::X, 2.0, 1.0),
            // (Infinite rather than NaN times, so that the errors compare equal.)
            13 => Ray::with_range(DVec3::ONE, DVec3::X, f64::INFINITY, 1.0),
            15 => Ray::with_range(DVec3::ONE, DVec3::X, 0.0, f64::NEG_INFINITY),
            // Crossing times that overflow f64.
            16 => Ray::new(DVec3::new(-30.0, 0.1, 0.2), DVec3::new(5e-324, 0.0, 0.0)),
            _ => {
                let o = rng.in_cube(20.0);
                let target = rng.in_cube(8.0);
                let d = (target - o) * rng.range(0.1, 3.0);
                let t_end = if i % 3 == 0 {
                    rng.range(0.2, 1.5)
                } else {
                    f64::INFINITY
                };
                Ray::with_range(o, d, rng.range(-0.5, 0.5), t_end)
            }
        })
        .collect()
}

#[test]
fn every_error_kind_is_among_the_rays() {
    use std::mem::discriminant;
    let want = [
        WalkError::NonFiniteOrigin,
        WalkError::NonFiniteDirection,
        WalkError::ZeroDirection,
        WalkError::NonFiniteTBegin(f64::INFINITY),
        WalkError::InvalidTEnd(f64::NEG_INFINITY),
        WalkError::EndBeforeBegin {
            t_begin: 2.0,
            t_end: 1.0,
        },
        WalkError::OutOfRange,
    ];
    for grid in grids() {
        let walked = one_by_one(&grid, &rays(34, 1));
        let kinds: Vec<_> = walked
            .iter()
            .filter_map(|w| w.as_ref().err().map(discriminant))
            .collect();
        // Two of each (the random rays add some reversed ranges).
        for e in &want {
            let n = kinds.iter().filter(|&&k| k == discriminant(e)).count();
            assert!(n >= 2, "{e:?} in {walked:?}");
        }
    }
}

/// One ray's walk.
type Walked = Result<Vec<Visit>, WalkError>;

fn one_by_one(grid: &SphericalGrid, rays: &[Ray]) -> Vec<Walked> {
    rays.iter().map(|r| grid.walk_vec(r)).collect()
}

fn assert_csr_matches(csr: &Csr, expected: &[Walked], ctx: &str) {
    assert_eq!(csr.offsets.len(), expected.len() + 1, "{ctx}");
    assert_eq!(csr.offsets[0], 0, "{ctx}");
    let mut errors = Vec::new();
    for (i, e) in expected.iter().enumerate() {
        match e {
            Ok(v) => assert_eq!(csr.visits_of(i), &v[..], "{ctx}: ray {i}"),
            Err(err) => {
                assert!(csr.visits_of(i).is_empty(), "{ctx}: ray {i}");
                errors.push((i, *err));
            }
        }
    }
    assert_eq!(csr.errors, errors, "{ctx}");
    assert_eq!(*csr.offsets.last().unwrap(), csr.visits.len(), "{ctx}");
}

/// The f32 kernels give the same visits, bit for bit, for any thread count (the rays of a
/// packet, and so its hand-over to the scalar walker, depend on the chunks, not on the
/// threads), and the scalar walker's errors. (Their bound against the scalar walker is
/// `tests/all/packets.rs`'s; here some ray must differ from it, which shows that the f32
/// kernel ran.)
#[test]
fn single_precision_kernels_do_not_depend_on_threads() {
    for grid in grids() {
        let rays = rays(1500, 0xf32);
        let expected = one_by_one(&grid, &rays);
        for kernel in test_support::f32_packet_kernels() {
            for chunk in [7, 256] {
                let run = |threads| {
                    grid.batch()
                        .kernel(kernel)
                        .threads(threads)
                        .chunk(chunk)
                        .walk_csr(&rays[..])
                };
                let one = run(1);
                let bits = |c: &Csr| {
                    c.visits
                        .iter()
                        .map(|v| (v.index, v.t_enter.to_bits(), v.t_exit.to_bits()))
                        .collect::<Vec<_>>()
                };
                for threads in [2, 3, 0] {
                    let other = run(threads);
                    let ctx = format!("{kernel} chunk {chunk} threads {threads}");
                    assert_eq!(other.offsets, one.offsets, "{ctx}");
                    assert_eq!(bits(&other), bits(&one), "{ctx}");
                    assert_eq!(other.errors, one.errors, "{ctx}");
                }
                let want_errors: Vec<_> = expected
                    .iter()
                    .enumerate()
                    .filter_map(|(i, e)| e.as_ref().err().map(|e| (i, *e)))
                    .collect();
                assert_eq!(one.errors, want_errors, "{kernel}");
                let differing = expected
                    .iter()
                    .enumerate()
                    .filter(|(i, e)| e.as_ref().is_ok_and(|v| one.visits_of(*i) != &v[..]))
                    .count();
                assert!(
                    differing > 0,
                    "{kernel} chunk {chunk}: no ray differs from f64"
                );
            }
        }
    }
}

#[test]
fn csr_equals_one_by_one_for_any_threads_and_chunks() {
    for grid in grids() {
        let rays = rays(1500, 0x5eed);
        let expected = one_by_one(&grid, &rays);
        assert!(
            expected
                .iter()
                .filter(|e| e.as_ref().is_ok_and(|v| !v.is_empty()))
                .count()
                > 300
        );
        for kernel in DOUBLE_KERNELS {
            for threads in [1, 2, 3, 0] {
                for chunk in [1, 7, 256, 5000] {
                    let csr = grid
                        .batch()
                        .kernel(kernel)
                        .threads(threads)
                        .chunk(chunk)
                        .walk_csr(&rays[..]);
                    let ctx = format!("{kernel:?} threads {threads} chunk {chunk}");
                    assert_csr_matches(&csr, &expected, &ctx);
                }
            }
        }
    }
}

#[test]
fn a_reused_csr_holds_the_new_batch_alone() {
    // Into one Csr, batch after batch: larger (its arrays grow), smaller (they are cut
    // down, old visits beyond the new ones gone), then larger within what it holds.
    let grid = &grids()[0];
    let (many, few) = (rays(1200, 0x5eed), rays(300, 0xfeed));
    let mut reused = Csr::default();
    for (batch, threads) in [(&many[..], 2), (&few[..], 1), (&many[..700], 0)] {
        let b = grid.batch().threads(threads).chunk(64);
        b.walk_csr_into(batch, &mut reused);
        assert_eq!(reused, b.walk_csr(batch), "{} rays", batch.len());
        assert_csr_matches(&reused, &one_by_one(grid, batch), "reused");
    }
    assert!(reused.visits.capacity() >= reused.visits.len());
}

#[test]
fn structure_of_arrays_input_equals_ray_slices() {
    let grid = &grids()[0];
    let rays = rays(700, 42);
    let col = |f: fn(&Ray) -> f64| rays.iter().map(f).collect::<Vec<f64>>();
    let (ox, oy, oz) = (
        col(|r| r.origin.x),
        col(|r| r.origin.y),
        col(|r| r.origin.z),
    );
    let (dx, dy, dz) = (
        col(|r| r.direction.x),
        col(|r| r.direction.y),
        col(|r| r.direction.z),
    );
    let (tb, te) = (col(|r| r.t_begin), col(|r| r.t_end));
    let soa = RaysSoa::new(&ox, &oy, &oz, &dx, &dy, &dz, &tb, &te).unwrap();
    let from_soa = grid.batch().threads(2).walk_csr(&soa);
    assert_csr_matches(&from_soa, &one_by_one(grid, &rays), "soa");
    assert!(!Rays::is_empty(&soa) && !Rays::is_empty(&rays[..]));
    let none = RaysSoa::new(&[], &[], &[], &[], &[], &[], &[], &[]).unwrap();
    assert!(Rays::is_empty(&none) && Rays::is_empty(&rays[..0]));
    assert_eq!(grid.batch().walk_csr(&none).offsets, [0]);
    let short = &te[..10];
    let err = RaysSoa::new(&ox, &oy, &oz, &dx, &dy, &dz, &tb, short).unwrap_err();
    assert_eq!((err.slice, err.expected, err.found), (7, 700, 10));
    assert_eq!(
        err.to_string(),
        "ray slice t_end has 10 elements, ox has 700"
    );
}

#[test]
fn per_ray_callback_equals_csr() {
    for grid in grids() {
        let rays = rays(900, 7);
        let expected = one_by_one(&grid, &rays);
        for (kernel, threads) in DOUBLE_KERNELS.iter().flat_map(|&k| [(k, 1), (k, 2)]) {
            let seen: Mutex<Vec<Option<Walked>>> = Mutex::new(vec![None; rays.len()]);
            grid.batch()
                .kernel(kernel)
                .threads(threads)
                .chunk(13)
                .for_each_ray(&rays[..], |i, r| {
                    let mut s = seen.lock().unwrap();
                    assert!(s[i].is_none(), "ray {i} delivered twice");
                    s[i] = Some(r.map(|v| v.to_vec()));
                });
            let seen: Vec<_> = seen
                .into_inner()
                .unwrap()
                .into_iter()
                .map(Option::unwrap)
                .collect();
            assert_eq!(seen, expected, "{kernel:?} threads {threads}");
        }
    }
}

#[test]
fn a_batch_inside_a_callback_of_another_gives_the_same_visits() {
    // Each thread keeps one set of scratch buffers; a batch started from a callback on the
    // same thread, while the outer batch still holds them, must use its own.
    let grid = &grids()[0];
    let rays = rays(200, 11);
    let expected = one_by_one(grid, &rays);
    for kernel in [Kernel::Scalar, Kernel::F64x4, Kernel::F64x8] {
        let checked = Mutex::new(0);
        grid.batch()
            .kernel(kernel)
            .threads(1)
            .for_each_ray(&rays[..], |i, outer| {
                let inner = grid
                    .batch()
                    .kernel(kernel)
                    .threads(1)
                    .walk_csr(&rays[i..=i]);
                assert_eq!(outer.map(|v| v.to_vec()), expected[i], "{kernel:?} ray {i}");
                match &expected[i] {
                    Ok(v) => assert_eq!(inner.visits_of(0), &v[..], "{kernel:?} ray {i}"),
                    Err(_) => assert_eq!(inner.errors.len(), 1, "{kernel:?} ray {i}"),
                }
                *checked.lock().unwrap() += 1;
            });
        assert_eq!(checked.into_inner().unwrap(), rays.len());
    }
}

#[test]
fn sampler_streams_every_visit_once_in_order() {
    for grid in grids() {
        let rays = rays(1200, 99);
        let expected = one_by_one(&grid, &rays);
        for (kernel, threads) in DOUBLE_KERNELS
            .iter()
            .flat_map(|&k| [(k, 1), (k, 2), (k, 3)])
        {
            type Acc = Vec<(usize, VoxelIndex, f64, f64)>;
            let (accs, errors) = grid
                .batch()
                .kernel(kernel)
                .threads(threads)
                .chunk(5)
                .sample(&rays[..], Acc::new, |acc: &mut Acc, ray, voxel, t0, t1| {
                    acc.push((ray, voxel, t0, t1))
                });
            assert!(!accs.is_empty());
            // Each ray's visits land in one accumulator, in order (packet kernels
            // interleave the rays of a packet).
            let mut per_ray: Vec<Vec<Visit>> = vec![Vec::new(); rays.len()];
            let mut home: Vec<Option<usize>> = vec![None; rays.len()];
            for (a, acc) in accs.iter().enumerate() {
                for &(ray, index, t_enter, t_exit) in acc {
                    assert_eq!(
                        *home[ray].get_or_insert(a),
                        a,
                        "{kernel:?}: ray {ray} split across accumulators"
                    );
                    per_ray[ray].push(Visit {
                        index,
                        t_enter,
                        t_exit,
                    });
                }
            }
            let mut want_errors = Vec::new();
            for (i, e) in expected.iter().enumerate() {
                match e {
                    Ok(v) => assert_eq!(per_ray[i], *v, "{kernel:?} threads {threads} ray {i}"),
                    Err(err) => {
                        assert!(per_ray[i].is_empty());
                        want_errors.push((i, *err));
                    }
                }
            }
            assert_eq!(errors, want_errors);
        }
    }
}

#[test]
fn integrating_a_field_does_not_depend_on_threads() {
    // Column density of a field f(i, j, k) along each ray, one value per ray.
    let grid = &grids()[1];
    let rays = rays(2000, 3);
    let field =
        |v: VoxelIndex| 1.0 + v.radial as f64 + 0.1 * v.polar as f64 + 0.01 * v.azimuthal as f64;
    let columns = |kernel: Kernel, threads: usize| {
        let (accs, _) = grid.batch().kernel(kernel).threads(threads).sample(
            &rays[..],
            || vec![0.0; rays.len()],
            |acc: &mut Vec<f64>, ray, voxel, t0, t1| acc[ray] += field(voxel) * (t1 - t0),
        );
        // Each ray lives in exactly one accumulator: adding zeros is exact.
        let mut total = vec![0.0; rays.len()];
        for acc in accs {
            for (t, a) in total.iter_mut().zip(acc) {
                *t += a;
            }
        }
        total
    };
    let one = columns(Kernel::Scalar, 1);
    assert!(one.iter().filter(|&&c| c > 0.0).count() > 500);
    for kernel in DOUBLE_KERNELS {
        for threads in [1, 2, 3, 0] {
            assert_eq!(
                columns(kernel, threads)
                    .iter()
                    .map(|c| c.to_bits())
                    .collect::<Vec<_>>(),
                one.iter().map(|c| c.to_bits()).collect::<Vec<_>>(),
                "{kernel:?} threads {threads}"
            );
        }
    }
}

#[test]
fn empty_input_and_kernel_names() {
    let grid = &grids()[0];
    let none: [Ray; 0] = [];
    let csr = grid.batch().walk_csr(&none[..]);
    assert_eq!(csr.offsets, [0]);
    assert!(csr.visits.is_empty() && csr.errors.is_empty());
    let (accs, errors) = grid
        .batch()
        .sample(&none[..], || 0u32, |a, _, _, _, _| *a += 1);
    assert!(errors.is_empty() && !accs.is_empty() && accs.iter().all(|&a| a == 0));
    for k in Kernel::ALL {
        assert_eq!(k.to_string().parse::<Kernel>(), Ok(*k));
    }
    // The concrete kernels are every kernel but Auto, in the same order.
    let concrete: Vec<Kernel> = Kernel::ALL
        .iter()
        .copied()
        .filter(|&k| k != Kernel::Auto)
        .collect();
    assert_eq!(Kernel::CONCRETE, &concrete[..]);
    let unknown = "nonsense".parse::<Kernel>().unwrap_err();
    assert_eq!(
        unknown,
        spherical_traversal::UnknownKernel("nonsense".into())
    );
    assert_eq!(
        unknown.to_string(),
        "unknown kernel 'nonsense' (expected one of: scalar, f64x4, f32x8, f64x8, f32x16, f64-runs, f32-runs, auto)"
    );
    // Auto is the documented choice of the build: f64x8 where it is one AVX-512 register,
    // the scalar walker otherwise.
    let auto = if cfg!(target_feature = "avx512f") {
        Kernel::F64x8
    } else {
        Kernel::Scalar
    };
    assert_eq!(Kernel::Auto.resolve(), auto);
    // Auto stands for a double-precision kernel; the others for themselves.
    assert!(auto != Kernel::Auto && auto.is_double(), "{auto:?}");
    for k in Kernel::CONCRETE {
        assert_eq!(k.resolve(), *k);
    }
}

#[test]
fn a_thread_count_other_than_the_pools_gets_a_pool_of_that_size() {
    // `threads(n)` walks on n threads: the global pool where it has n, else a pool of n
    // built for the call; 1 walks on the calling thread alone.
    let grid = &grids()[0];
    let rays = rays(600, 21);
    let global = rayon::current_num_threads();
    let caller = std::thread::current().id();
    for n in [1, 2, 3, global, global + 2] {
        let seen = Mutex::new(Vec::new());
        grid.batch().threads(n).for_each_ray(&rays[..], |_, _| {
            let here = (rayon::current_num_threads(), std::thread::current().id());
            seen.lock().unwrap().push(here);
        });
        let seen = seen.into_inner().unwrap();
        assert_eq!(seen.len(), rays.len());
        if n == 1 {
            assert!(
                seen.iter().all(|&(_, id)| id == caller),
                "threads(1) left the caller"
            );
        } else {
            assert!(
                seen.iter().all(|&(t, _)| t == n),
                "threads({n}): {:?}",
                &seen[..4]
            );
        }
    }
}
