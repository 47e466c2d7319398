//! Bad input (SPEC section 3): every case returns the error variant that names the
//! problem; none panics, hangs or answers silently. And a walk's visit count stays
//! within a small multiple of the bin count on adversarial rays.

use glam::DVec3;
use spherical_traversal::{
    Axis, Convention, Edges, GridError, Kernel, MAX_ANGLE, MAX_BINS, Ray, SeedError, SphericalGrid,
    WalkError, walk_spherical_volume,
};
use std::f64::consts::{FRAC_PI_2, PI, TAU};
use test_support::{Rng, assert_close, physics_grid, seed_grid};

const NAN: f64 = f64::NAN;
const INF: f64 = f64::INFINITY;

fn grid() -> SphericalGrid {
    seed_grid(Edges::uniform(0.0, 4.0, 4), 4, 4)
}

/// Every walking entry point reports the same error for `ray`, without calling back.
#[track_caller]
fn walk_err(ray: Ray) -> WalkError {
    let g = grid();
    let mut called = false;
    let e = g.walk(&ray, |_| called = true).unwrap_err();
    assert!(!called, "visitor called for invalid {ray:?}");
    // Compared by their Debug form: a NaN payload is not equal to itself.
    let same = |x: WalkError| assert_eq!(format!("{x:?}"), format!("{e:?}"), "{ray:?}");
    same(g.walk_vec(&ray).unwrap_err());
    let mut out = vec![];
    same(g.walk_into(&ray, &mut out).unwrap_err());
    assert!(out.is_empty());
    same(g.time_tolerance(&ray).unwrap_err());
    same(ray.validate().unwrap_err());
    assert!(!e.to_string().is_empty());
    e
}

const O: DVec3 = DVec3::new(-8.0, 0.5, 0.25);
const D: DVec3 = DVec3::X;

#[test]
fn non_finite_origin() {
    for bad in [NAN, INF, -INF] {
        for axis in 0..3 {
            let mut o = O.to_array();
            o[axis] = bad;
            let e = walk_err(Ray::new(DVec3::from_array(o), D));
            assert!(matches!(e, WalkError::NonFiniteOrigin), "{e:?}");
        }
    }
}

#[test]
fn non_finite_direction() {
    for bad in [NAN, INF, -INF] {
        for axis in 0..3 {
            let mut d = D.to_array();
            d[axis] = bad;
            let e = walk_err(Ray::new(O, DVec3::from_array(d)));
            assert!(matches!(e, WalkError::NonFiniteDirection), "{e:?}");
        }
    }
    // Both bad: the origin is reported first.
    let e = walk_err(Ray::new(DVec3::splat(NAN), DVec3::splat(NAN)));
    assert!(matches!(e, WalkError::NonFiniteOrigin), "{e:?}");
}

#[test]
fn zero_direction() {
    for d in [DVec3::ZERO, DVec3::new(-0.0, 0.0, -0.0), DVec3::splat(-0.0)] {
        let e = walk_err(Ray::new(O, d));
        assert!(matches!(e, WalkError::ZeroDirection), "{e:?}");
    }
    // The smallest subnormal direction is not zero: an error about its scale, not
    // about being zero (its crossing times would overflow).
    let ray = Ray::new(O, DVec3::new(5e-324, 0.0, 0.0));
    assert_eq!(ray.validate(), Ok(()));
    match grid().walk_vec(&ray) {
        Err(WalkError::OutOfRange) => {}
        other => panic!("subnormal direction: {other:?}"),
    }
}

#[test]
fn bad_time_range() {
    for t in [NAN, INF, -INF] {
        let e = walk_err(Ray::with_range(O, D, t, INF));
        assert!(
            matches!(e, WalkError::NonFiniteTBegin(x) if x.to_bits() == t.to_bits()),
            "{e:?}"
        );
    }
    for t in [NAN, -INF] {
        let e = walk_err(Ray::with_range(O, D, 0.0, t));
        assert!(
            matches!(e, WalkError::InvalidTEnd(x) if x.to_bits() == t.to_bits()),
            "{e:?}"
        );
    }
    for (a, b) in [
        (1.0, 0.0),
        (5.0, 5f64.next_down()),
        (-1e300, -1e301),
        (0.0, -0.5),
    ] {
        let e = walk_err(Ray::with_range(O, D, a, b));
        assert_eq!(
            e,
            WalkError::EndBeforeBegin {
                t_begin: a,
                t_end: b
            }
        );
    }
    // Valid edge cases: an empty range visits nothing; +inf is allowed for t_end only.
    let g = grid();
    for t in [0.0, 8.0, 100.0] {
        assert_eq!(g.walk_vec(&Ray::with_range(O, D, t, t)).unwrap(), []);
    }
    assert!(
        !g.walk_vec(&Ray::with_range(O, D, -1e300, INF))
            .unwrap()
            .is_empty()
    );
    assert!(
        !g.walk_vec(&Ray::with_range(O, D, 0.0, f64::MAX))
            .unwrap()
            .is_empty()
    );
}

/// Builds a grid of `convention` with the given edges (defaults elsewhere).
fn build(
    convention: Convention,
    r: Edges,
    p: Option<Edges>,
    a: Option<Edges>,
) -> Result<SphericalGrid, GridError> {
    let mut b = SphericalGrid::builder(convention).radial(r);
    if let Some(p) = p {
        b = b.polar(p);
    }
    if let Some(a) = a {
        b = b.azimuthal(a);
    }
    b.build()
}

fn ok_radial() -> Edges {
    Edges::uniform(0.0, 1.0, 2)
}

#[test]
fn no_bins_on_each_axis() {
    for conv in [Convention::Seed, Convention::Physics] {
        let cases = [
            (
                build(conv, Edges::uniform(0.0, 1.0, 0), None, None),
                Axis::Radial,
            ),
            (
                build(conv, Edges::explicit([1.0]), None, None),
                Axis::Radial,
            ),
            (
                build(conv, Edges::explicit(Vec::<f64>::new()), None, None),
                Axis::Radial,
            ),
            (
                build(conv, ok_radial(), Some(Edges::uniform(0.0, 1.0, 0)), None),
                Axis::Polar,
            ),
            (
                build(conv, ok_radial(), Some(Edges::explicit([0.5])), None),
                Axis::Polar,
            ),
            (
                build(conv, ok_radial(), None, Some(Edges::uniform(0.0, 1.0, 0))),
                Axis::Azimuthal,
            ),
            (
                build(
                    conv,
                    ok_radial(),
                    None,
                    Some(Edges::explicit(Vec::<f64>::new())),
                ),
                Axis::Azimuthal,
            ),
        ];
        for (k, (r, axis)) in cases.into_iter().enumerate() {
            match r {
                Err(GridError::NoBins { axis: a }) => assert_eq!(a, axis, "case {k}"),
                other => panic!("{conv:?} case {k}: {other:?}"),
            }
        }
    }
    // No radial edges at all.
    let r = SphericalGrid::builder(Convention::Seed).build();
    assert!(
        matches!(r, Err(GridError::NoBins { axis: Axis::Radial })),
        "{r:?}"
    );
}

#[test]
fn too_many_bins_on_each_axis() {
    for conv in [Convention::Seed, Convention::Physics] {
        let huge = |n: usize| Edges::uniform(0.0, 1.0, n);
        let angles = |n: usize| Edges::uniform(0.0, 3.0, n);
        let cases = [
            (
                build(conv, huge(usize::MAX), None, None),
                Axis::Radial,
                usize::MAX,
            ),
            (
                build(conv, huge(MAX_BINS + 1), None, None),
                Axis::Radial,
                MAX_BINS + 1,
            ),
            (
                build(conv, Edges::log_spaced(1.0, 2.0, usize::MAX), None, None),
                Axis::Radial,
                usize::MAX,
            ),
            (
                build(conv, ok_radial(), Some(angles(1 << 61)), None),
                Axis::Polar,
                1 << 61,
            ),
            (
                build(conv, ok_radial(), None, Some(angles(usize::MAX))),
                Axis::Azimuthal,
                usize::MAX,
            ),
        ];
        for (k, (r, axis, n)) in cases.into_iter().enumerate() {
            match r {
                Err(e @ GridError::TooManyBins { axis: a, bins }) => {
                    assert_eq!((a, bins), (axis, n), "{conv:?} case {k}");
                    assert!(e.to_string().contains(&MAX_BINS.to_string()), "{e}");
                }
                other => panic!("{conv:?} case {k}: {other:?}"),
            }
        }
    }
    // The seed function reports it too.
    let r = walk_spherical_volume(
        [-13.0; 3],
        [1.0; 3],
        [0.0; 3],
        [10.0, TAU, TAU],
        usize::MAX,
        4,
        4,
        [0.0; 3],
        0.0,
        30.0,
    );
    assert!(
        matches!(r, Err(SeedError::Grid(GridError::TooManyBins { .. }))),
        "{r:?}"
    );
    // The limit itself is allowed: a ray grazing the outer shells crosses about
    // 2 * 1e-4 * 2^22 of them.
    let grid = build(
        Convention::Seed,
        Edges::uniform(0.0, 1.0, MAX_BINS),
        None,
        None,
    )
    .unwrap();
    let visits = grid
        .walk_vec(&Ray::new(DVec3::new(-2.0, 0.9999, 0.0), D))
        .unwrap();
    assert!((800..900).contains(&visits.len()), "{}", visits.len());
}

#[test]
fn edges_not_strictly_increasing() {
    let cases = [
        (
            build(
                Convention::Seed,
                Edges::explicit([0.0, 2.0, 1.0]),
                None,
                None,
            ),
            Axis::Radial,
            1,
        ),
        (
            build(
                Convention::Seed,
                Edges::explicit([0.0, 1.0, 1.0, 2.0]),
                None,
                None,
            ),
            Axis::Radial,
            1,
        ),
        (
            build(Convention::Seed, Edges::explicit([3.0, 2.0]), None, None),
            Axis::Radial,
            0,
        ),
        // Uniform with hi < lo or hi == lo.
        (
            build(Convention::Seed, Edges::uniform(2.0, 1.0, 3), None, None),
            Axis::Radial,
            0,
        ),
        (
            build(Convention::Seed, Edges::uniform(1.0, 1.0, 3), None, None),
            Axis::Radial,
            0,
        ),
        (
            build(
                Convention::Seed,
                ok_radial(),
                Some(Edges::explicit([0.0, 1.0, 0.5, 2.0])),
                None,
            ),
            Axis::Polar,
            1,
        ),
        (
            build(
                Convention::Physics,
                ok_radial(),
                Some(Edges::explicit([0.0, 1.0, 1.0])),
                None,
            ),
            Axis::Polar,
            1,
        ),
        (
            build(
                Convention::Seed,
                ok_radial(),
                None,
                Some(Edges::explicit([0.0, 3.0, 2.0, 4.0])),
            ),
            Axis::Azimuthal,
            1,
        ),
        (
            build(
                Convention::Physics,
                ok_radial(),
                None,
                Some(Edges::uniform(3.0, 1.0, 2)),
            ),
            Axis::Azimuthal,
            0,
        ),
    ];
    for (k, (r, axis, index)) in cases.into_iter().enumerate() {
        match r {
            Err(GridError::NotIncreasing { axis: a, index: i }) => {
                assert_eq!((a, i), (axis, index), "case {k}")
            }
            other => panic!("case {k}: {other:?}"),
        }
    }
    // NaN edges are reported as non-finite, not as unordered.
    let r = build(
        Convention::Seed,
        Edges::explicit([0.0, NAN, 1.0]),
        None,
        None,
    );
    assert!(
        matches!(
            r,
            Err(GridError::NonFiniteEdge {
                axis: Axis::Radial,
                ..
            })
        ),
        "{r:?}"
    );
}

#[test]
fn negative_radius() {
    for r in [
        Edges::uniform(-1.0, 2.0, 3),
        Edges::explicit([-1e-300, 1.0]),
        Edges::explicit([-5.0, -1.0, 2.0]),
    ] {
        let e = build(Convention::Seed, r.clone(), None, None);
        assert!(
            matches!(e, Err(GridError::NegativeRadius { value }) if value < 0.0),
            "{r:?}: {e:?}"
        );
    }
    // A radius too small to represent relative to the outer one is an error too.
    let e = build(Convention::Seed, Edges::explicit([1e-320, 1.0]), None, None);
    assert!(
        matches!(e, Err(GridError::RadiusOutOfRange { .. })),
        "{e:?}"
    );
    // -0.0 is not negative.
    assert!(build(Convention::Seed, Edges::explicit([-0.0, 1.0]), None, None).is_ok());
}

#[test]
fn angle_ranges_out_of_limits() {
    // Seed (both axes) and physics phi: 0 < hi - lo <= 2 pi (to a few ulps).
    for conv in [Convention::Seed, Convention::Physics] {
        for bad in [
            Edges::uniform(0.0, 7.0, 4),
            Edges::uniform(-1.0, TAU, 3),
            Edges::uniform(0.0, TAU + 1e-9, 4),
            Edges::explicit([0.0, 1.0, 2.0 * TAU]),
            Edges::explicit([-4.0, 0.0, 3.0]),
            // Beyond MAX_ANGLE: doubles there cannot place an edge (at 1e15 they are an
            // eighth of a radian apart, and this range would pass for a full circle).
            Edges::uniform(1e15, 1e15 + 5.0, 1),
            Edges::uniform(2000.0, 2001.0, 3),
            Edges::explicit([-1e6, -1e6 + 1.0]),
            Edges::uniform(MAX_ANGLE - 1.0, MAX_ANGLE.next_up(), 2),
        ] {
            let e = build(conv, ok_radial(), None, Some(bad.clone()));
            assert!(
                matches!(
                    e,
                    Err(GridError::AngleRange {
                        axis: Axis::Azimuthal,
                        ..
                    })
                ),
                "{conv:?} {bad:?}: {e:?}"
            );
            if conv == Convention::Seed {
                let e = build(conv, ok_radial(), Some(bad.clone()), None);
                assert!(
                    matches!(
                        e,
                        Err(GridError::AngleRange {
                            axis: Axis::Polar,
                            ..
                        })
                    ),
                    "{bad:?}: {e:?}"
                );
            }
        }
        // hi == lo: the edges are not increasing (or the range is empty).
        for bad in [Edges::uniform(1.0, 1.0, 2), Edges::explicit([2.0, 2.0])] {
            let e = build(conv, ok_radial(), None, Some(bad.clone()));
            assert!(
                matches!(
                    e,
                    Err(GridError::NotIncreasing {
                        axis: Axis::Azimuthal,
                        ..
                    }) | Err(GridError::AngleRange {
                        axis: Axis::Azimuthal,
                        ..
                    })
                ),
                "{bad:?}: {e:?}"
            );
        }
        // Valid limits: exactly 2 pi, 2 pi plus an ulp (periodic), straddling 0.
        for good in [
            Edges::uniform(0.0, TAU, 3),
            Edges::uniform(0.0, TAU.next_up(), 3),
            Edges::uniform(-PI, PI, 5),
            Edges::uniform(-0.5, 0.5, 1),
            Edges::uniform(1000.0, 1000.0 + TAU, 4),
            Edges::uniform(-MAX_ANGLE, 1.0 - MAX_ANGLE, 2),
        ] {
            assert!(
                build(conv, ok_radial(), None, Some(good.clone())).is_ok(),
                "{good:?}"
            );
        }
    }
    // Physics theta: 0 <= lo < hi <= pi.
    for bad in [
        Edges::uniform(0.0, 3.2, 2),
        Edges::uniform(-0.1, 1.0, 2),
        Edges::explicit([0.0, FRAC_PI_2, 4.0]),
        Edges::uniform(0.0, TAU, 4),
        Edges::explicit([-PI, 0.0]),
    ] {
        let e = build(Convention::Physics, ok_radial(), Some(bad.clone()), None);
        assert!(
            matches!(
                e,
                Err(GridError::AngleRange {
                    axis: Axis::Polar,
                    ..
                })
            ),
            "{bad:?}: {e:?}"
        );
    }
    for good in [
        Edges::uniform(0.0, PI, 3),
        Edges::uniform(0.0, FRAC_PI_2, 1),
        Edges::uniform(FRAC_PI_2, PI, 2),
    ] {
        assert!(
            build(Convention::Physics, ok_radial(), Some(good.clone()), None).is_ok(),
            "{good:?}"
        );
    }
}

#[test]
fn non_finite_centre_and_edges() {
    for c in [
        DVec3::new(NAN, 0.0, 0.0),
        DVec3::new(0.0, INF, 0.0),
        DVec3::new(0.0, 0.0, -INF),
    ] {
        let e = SphericalGrid::builder(Convention::Seed)
            .center(c)
            .radial(ok_radial())
            .build();
        assert!(matches!(e, Err(GridError::NonFiniteCenter)), "{c:?}: {e:?}");
    }
    let nonfinite = |axis: Axis, e: Result<SphericalGrid, GridError>, ctx: &str| match e {
        Err(GridError::NonFiniteEdge { axis: a, value }) => {
            assert_eq!(a, axis, "{ctx}");
            assert!(!value.is_finite(), "{ctx}");
        }
        other => panic!("{ctx}: {other:?}"),
    };
    for bad in [NAN, INF, -INF] {
        for conv in [Convention::Seed, Convention::Physics] {
            for edges in [
                Edges::uniform(0.0, bad, 3),
                Edges::uniform(bad, 1.0, 3),
                Edges::explicit([0.0, 0.5, bad]),
            ] {
                let ctx = format!("{conv:?} {edges:?}");
                nonfinite(Axis::Radial, build(conv, edges.clone(), None, None), &ctx);
                nonfinite(
                    Axis::Polar,
                    build(conv, ok_radial(), Some(edges.clone()), None),
                    &ctx,
                );
                nonfinite(
                    Axis::Azimuthal,
                    build(conv, ok_radial(), None, Some(edges.clone())),
                    &ctx,
                );
            }
        }
    }
    // Log-spaced edges from 0 or a negative start are not finite / not a number.
    for edges in [
        Edges::log_spaced(0.0, 1.0, 4),
        Edges::log_spaced(-1.0, 1.0, 4),
    ] {
        let e = build(Convention::Seed, edges.clone(), None, None);
        assert!(
            matches!(e, Err(GridError::NonFiniteEdge { axis: Axis::Radial, value }) if value.is_nan()),
            "{edges:?}: {e:?}"
        );
    }
}

#[test]
fn extreme_but_finite_inputs_do_not_panic() {
    // Scales beyond what f64 crossing times can hold are an error, not a panic or a
    // silent answer; representable ones walk normally.
    let tiny = seed_grid(Edges::uniform(0.0, 1e-300, 2), 2, 2);
    let huge = seed_grid(Edges::uniform(0.0, 1e300, 2), 2, 2);
    let r = tiny.walk_vec(&Ray::new(
        DVec3::new(-3e-300, 0.0, 0.0),
        DVec3::new(1e300, 0.0, 0.0),
    ));
    assert!(matches!(r, Err(WalkError::OutOfRange)), "{r:?}");
    let r = huge.walk_vec(&Ray::new(
        DVec3::new(-3e300, 0.0, 0.0),
        DVec3::new(1e-300, 0.0, 0.0),
    ));
    assert!(matches!(r, Err(WalkError::OutOfRange)), "{r:?}");
    // (-3, 0.1, 0) + t x scaled by 1e300 and by 1e-300: shells at 0, 0.5, 1 (times the
    // scale), h = 0.1; the azimuthal angle (two bins) changes at x = 0 (t = 3).
    for (g, s) in [(&huge, 1e300), (&tiny, 1e-300)] {
        let ray = Ray::new(DVec3::new(-3.0 * s, 0.1 * s, 0.0), DVec3::X);
        let v = g.walk_vec(&ray).unwrap();
        let idx: Vec<[u32; 3]> = v.iter().map(|x| x.index.to_array()).collect();
        assert_eq!(idx, [[1, 0, 1], [0, 0, 1], [0, 0, 0], [1, 0, 0]], "{ray:?}");
        let (w1, w5) = ((1.0f64 - 0.01).sqrt(), (0.25f64 - 0.01).sqrt());
        let want = [3.0 - w1, 3.0 - w5, 3.0, 3.0 + w5, 3.0 + w1];
        for (k, x) in v.iter().enumerate() {
            assert_close(x.t_enter / s, want[k], 1e-14, "t_enter");
            assert_close(x.t_exit / s, want[k + 1], 1e-14, "t_exit");
        }
    }
    // Origins at f64::MAX. Lines that pass far from the grid miss it; a direction whose
    // length overflows, or a line through the grid whose times near the grid cannot
    // resolve its chord (ulp(1e308) or ulp(1) against 8 / |d|), is out of range.
    let g = grid();
    let (max, corner) = (DVec3::new(-f64::MAX, 0.0, 0.0), DVec3::splat(f64::MAX));
    // The two lines passing 1e308 from the grid are a miss where the build fuses the
    // cross products' multiply-adds (FMA), and out of range where it does not (the
    // products overflow): both are the contract's (SPEC section 3), nothing else is.
    type Walked = Result<Vec<spherical_traversal::Visit>, WalkError>;
    let far_miss = [Ok(vec![]), Err(WalkError::OutOfRange)];
    let out = [Err(WalkError::OutOfRange)];
    let cases: [(DVec3, DVec3, &[Walked]); 6] = [
        (corner, DVec3::X, &far_miss),
        (corner, DVec3::splat(-f64::MAX), &out),
        (corner, DVec3::new(1e-300, 0.0, 0.0), &far_miss),
        (max, DVec3::X, &out),
        (max, DVec3::splat(-f64::MAX), &out),
        (max, DVec3::new(1e-300, 0.0, 0.0), &out),
    ];
    for (o, d, want) in cases {
        let got = g.walk_vec(&Ray::new(o, d));
        assert!(want.contains(&got), "{o:?} {d:?}: {got:?}");
    }
}

/// Values an adversary would pick: zeros of both signs, the grid's edges and their
/// neighbours, tiny and huge magnitudes, subnormals.
fn nasty(rng: &mut Rng, edges: &[f64]) -> f64 {
    let e = edges[rng.below(edges.len())];
    let v = match rng.below(14) {
        0 => 0.0,
        1 => -0.0,
        2 => e,
        3 => e.next_up(),
        4 => e.next_down(),
        5 => 1e-300,
        6 => 5e-324,
        7 => 1e300,
        8 => 1e-14 * e,
        9 => e * (1.0 + 1e-14),
        10 => rng.range(-10.0, 10.0),
        11 => f64::MAX / 4.0,
        12 => 2f64.powi(rng.below(200) as i32 - 100),
        _ => rng.range(-1.0, 1.0) * e,
    };
    if rng.below(2) == 0 { v } else { -v }
}

#[test]
fn visit_count_is_bounded_on_adversarial_rays() {
    use std::f64::consts::FRAC_PI_4;
    let grids = [
        seed_grid(Edges::uniform(0.0, 4.0, 4), 4, 4),
        seed_grid(Edges::explicit([1.0, 2.0, 3.0, 4.0]), 8, 3),
        physics_grid(Edges::uniform(0.0, 4.0, 4), 4, 4),
        physics_grid(Edges::log_spaced(1e-3, 4.0, 16), 7, 5),
        SphericalGrid::builder(Convention::Seed)
            .radial(Edges::uniform(0.5, 4.0, 3))
            .polar(Edges::explicit([-FRAC_PI_4, 0.0, FRAC_PI_2, PI, 1.5 * PI]))
            .azimuthal(Edges::uniform(-1.0, 2.0, 3))
            .build()
            .unwrap(),
        SphericalGrid::builder(Convention::Physics)
            .radial(Edges::uniform(0.0, 4.0, 2))
            .polar(Edges::uniform(FRAC_PI_2, PI, 2))
            .azimuthal(Edges::uniform(1.0, 5.5, 4))
            .build()
            .unwrap(),
        seed_grid(Edges::uniform(0.0, 4.0, 64), 64, 64),
    ];
    let mut rng = Rng(0xbad);
    let (mut walked, mut out_of_range) = (0, 0);
    for g in &grids {
        let [nr, np, na] = g.shape();
        // A line crosses each shell at most twice, each fan edge once plus one jump
        // through the axis, each cone at most twice: visits <= 1 + crossings.
        let bound = 1 + 2 * (nr + 1) + 2 * (np + 1) + (na + 1) + 2;
        let mut edges: Vec<f64> = g.radial_edges().to_vec();
        edges.extend([1.0, 0.5, 8.0]);
        for _ in 0..3000 {
            let o = DVec3::new(
                nasty(&mut rng, &edges),
                nasty(&mut rng, &edges),
                nasty(&mut rng, &edges),
            );
            let d = DVec3::new(
                nasty(&mut rng, &edges),
                nasty(&mut rng, &edges),
                nasty(&mut rng, &edges),
            );
            let (a, b) = match rng.below(5) {
                0 => (0.0, INF),
                1 => (-1e300, INF),
                2 => {
                    let a = nasty(&mut rng, &edges);
                    (a, a + nasty(&mut rng, &edges).abs())
                }
                3 => (nasty(&mut rng, &edges), INF),
                _ => (0.0, 1.0),
            };
            let ray = Ray::with_range(o, d, a, b);
            match g.walk_vec(&ray) {
                Ok(v) => {
                    walked += usize::from(!v.is_empty());
                    assert!(v.len() <= bound, "{ray:?}: {} visits > {bound}", v.len());
                    for x in &v {
                        assert!(
                            x.t_exit > x.t_enter && x.t_enter >= a && x.t_exit <= b,
                            "{ray:?}: {x:?}"
                        );
                        let i = x.index;
                        assert!(
                            (i.radial as usize) < nr
                                && (i.polar as usize) < np
                                && (i.azimuthal as usize) < na
                        );
                    }
                    for w in v.windows(2) {
                        assert!(w[1].t_enter >= w[0].t_exit, "{ray:?}: {w:?}");
                        assert!(
                            w[1].t_enter > w[0].t_exit || w[1].index != w[0].index,
                            "{ray:?}: {w:?}"
                        );
                    }
                }
                Err(WalkError::ZeroDirection) => assert_eq!(d, DVec3::ZERO),
                Err(WalkError::EndBeforeBegin { .. }) => assert!(b < a),
                // Only where some number of the ray is beyond what the grid's scale lets
                // f64 times resolve (SPEC section 3): a magnitude outside
                // [1e-100, 1e15] times the radius.
                Err(WalkError::OutOfRange) => {
                    let r = g.r_max();
                    let extreme = |x: f64| x != 0.0 && !(1e-100 * r..=1e15 * r).contains(&x.abs());
                    let numbers = [o.x, o.y, o.z, d.x, d.y, d.z, a, b];
                    assert!(
                        numbers.iter().any(|&x| x.is_finite() && extreme(x)),
                        "{ray:?}: OutOfRange"
                    );
                    out_of_range += 1;
                }
                Err(e) => panic!("{ray:?}: unexpected {e:?}"),
            }
        }
    }
    assert!(walked > 1000, "only {walked} adversarial rays hit a grid");
    assert!(out_of_range > 100, "only {out_of_range} rays out of range");
}

/// SPEC section 3: a ray the walker cannot resolve must get an error, not a silent
/// answer. Far enough along a line through the grid the resolution of f64 times
/// (`TIME_RESOLUTION * |t_closest|`) exceeds the whole chord: every crossing would merge
/// and the ray would be reported to miss a grid it crosses.
#[test]
fn unresolvable_far_ray_is_an_error_not_a_miss() {
    // grid: seed, radial uniform(0, 4, 4), polar and azimuthal uniform(0, 2pi, 4);
    // ray (-1e17, 0.5, 0) + t (1, 0, 0): chord 2 sqrt(15.75) = 7.94 around t = 1e17.
    let g = grid();
    // ulp(1e17) = 16 exceeds the chord: no crossing time can be told from another.
    let ray = Ray::new(DVec3::new(-1e17, 0.5, 0.0), DVec3::X);
    assert_eq!(g.walk_vec(&ray), Err(WalkError::OutOfRange));
    // At 1e14 (ulp 0.016) the walk resolves: the shells' crossings, to the ulp of t.
    let ray = Ray::new(DVec3::new(-1e14, 0.5, 0.0), DVec3::X);
    let v = g.walk_vec(&ray).unwrap();
    let idx: Vec<u32> = v.iter().map(|x| x.index.radial).collect();
    assert_eq!(idx, [3, 2, 1, 0, 0, 1, 2, 3], "{v:?}");
    let chord: f64 = v.iter().map(|x| x.dt()).sum();
    assert!(
        (chord - 2.0 * 15.75f64.sqrt()).abs() <= 8.0 * 0.016,
        "{chord}"
    );
}

/// SPEC section 3 again: a tiny direction far from the grid crosses it at ray times beyond
/// the double range. The walk cannot report them, so it is an error (in every kernel), not
/// a miss; the same ray with its range ending before the entry visits nothing.
#[test]
fn ray_times_beyond_the_double_range_are_an_error_not_a_miss() {
    let g = grid();
    // Enters the grid (radius 4) at t = (1e10 - 4) / 1e-299, about 1e309.
    let ray = Ray::new(DVec3::new(-1e10, 0.5, 0.0), DVec3::new(1e-299, 0.0, 0.0));
    assert_eq!(g.walk_vec(&ray), Err(WalkError::OutOfRange));
    let early = Ray::with_range(ray.origin, ray.direction, 0.0, 1e300);
    assert_eq!(g.walk_vec(&early), Ok(vec![]));
    for &kernel in Kernel::ALL {
        // Full packets, so that the packet set-up (not only the scalar code) sees them.
        let rays = [vec![ray; 16], vec![early; 16]].concat();
        let csr = g.batch().kernel(kernel).threads(1).walk_csr(&rays[..]);
        let want: Vec<_> = (0..16).map(|i| (i, WalkError::OutOfRange)).collect();
        assert_eq!(csr.errors, want, "{kernel:?}");
        assert!(csr.visits.is_empty(), "{kernel:?}");
    }
}
