//! Projections: analytic images (columns of spheres, shells, a hollow core, an r^-2 wind,
//! extremes, emission and absorption), fused kernels against the scalar walker's
//! materialised visits, and bad cameras and fields.

use glam::DVec3;
use spherical_traversal::{
    Builtin, Camera, Convention, Edges, EmissionAbsorption, Field, Image, Integrator, Kernel, Max,
    Mean, Min, ProjectError, SphericalGrid, Sum, UnknownIntegrator,
};
use std::f64::consts::PI;
use test_support::{physics_grid, seed_grid_at};

/// A seed-convention grid off the origin with these radial edges and `n x n` full-circle
/// angular bins.
fn seed(radial: Edges, n: usize) -> SphericalGrid {
    seed_grid_at(DVec3::new(0.25, -0.5, 1.0), radial, n, n)
}

/// A field that is `f(shell)` in every voxel of the shell.
fn by_shell(grid: &SphericalGrid, f: impl Fn(usize) -> f64) -> Vec<f64> {
    let [nr, np, na] = grid.shape();
    (0..nr * np * na).map(|k| f(k / (np * na))).collect()
}

/// The length of the line at distance `b` from the centre inside radius `r`.
fn chord(r: f64, b: f64) -> f64 {
    2.0 * (r * r - b * b).max(0.0).sqrt()
}

/// The distance from the grid's centre of pixel `(row, col)`'s line.
fn impact(camera: &Camera, grid: &SphericalGrid, row: usize, col: usize) -> f64 {
    let ray = camera.ray(grid, row, col).unwrap();
    let q = grid.center() - ray.origin;
    (q - q.dot(ray.direction) * ray.direction).length()
}

/// The views every analytic image is checked from: along the axes (through the poles of
/// both conventions), oblique, and nearly along an axis.
fn views() -> Vec<DVec3> {
    vec![
        DVec3::Z,
        -DVec3::Z,
        DVec3::X,
        DVec3::Y,
        DVec3::new(1.0, 2.0, 3.0),
        DVec3::new(-0.3, 0.1, -1.0),
        DVec3::new(1e-9, 0.0, 1.0),
    ]
}

/// Every kernel's image of `integrator`, with its name and the tolerance to hold it to
/// (relative to `scale`): `f64` kernels near the scalar walker's rounding, `f32` ones the
/// walk's documented time bound (`4e-6` of the crossing time per visit end; sums of
/// lengths telescope).
fn every_kernel<I: Integrator>(
    grid: &SphericalGrid,
    camera: Camera,
    integrator: &I,
) -> Vec<(Kernel, Image, f64)> {
    Kernel::ALL
        .iter()
        .map(|&k| {
            let image = grid
                .projection(camera)
                .kernel(k)
                .render(integrator)
                .unwrap();
            (k, image, if k.is_double() { 1e-12 } else { 2e-5 })
        })
        .collect()
}

/// Checks every kernel's image of `integrator` against `want(row, col)` to the kernel's
/// tolerance times `scale`.
fn check<I: Integrator>(
    grid: &SphericalGrid,
    camera: Camera,
    integrator: &I,
    scale: f64,
    want: impl Fn(usize, usize) -> f64,
) {
    let (px, py) = camera.pixels();
    for (k, image, tol) in every_kernel(grid, camera, integrator) {
        for row in 0..py {
            for col in 0..px {
                let (got, want) = (image.get(row, col), want(row, col));
                assert!(
                    (got - want).abs() <= tol * scale || (got.is_nan() && want.is_nan()),
                    "{k} pixel ({row}, {col}): {got} vs {want} ({camera:?})"
                );
            }
        }
    }
}

#[test]
fn a_uniform_ball_projects_to_its_chords() {
    for grid in [
        physics_grid(Edges::uniform(0.0, 2.0, 8), 6, 8),
        seed(Edges::uniform(0.0, 2.0, 5), 7),
    ] {
        let field = by_shell(&grid, |_| 1.5);
        for view in views() {
            let camera = Camera::orthographic(view).size(24, 20);
            check(&grid, camera, &Sum(&field), 4.0, |r, c| {
                1.5 * chord(2.0, impact(&camera, &grid, r, c))
            });
        }
    }
}

#[test]
fn shell_fields_project_to_sums_of_shell_chords() {
    let radial = Edges::log_spaced(0.05, 3.0, 9);
    let grid = physics_grid(radial.clone(), 5, 7);
    let edges = grid.radial_edges().to_vec();
    let f = |k: usize| 1.0 + k as f64 * 0.5;
    let field = by_shell(&grid, f);
    let exact = |b: f64| -> f64 {
        (0..edges.len() - 1)
            .map(|k| f(k) * (chord(edges[k + 1], b) - chord(edges[k], b)))
            .sum()
    };
    for view in views() {
        // A look-at point off the centre and a non-square extent.
        let camera = Camera::orthographic(view)
            .look_at(DVec3::new(0.1, -0.2, 0.05))
            .extent(6.5, 5.0)
            .size(26, 20);
        check(&grid, camera, &Sum(&field), 30.0, |r, c| {
            exact(impact(&camera, &grid, r, c))
        });
    }
}

#[test]
fn a_hollow_core_leaves_its_chord_out() {
    let grid = seed(Edges::uniform(0.5, 1.0, 4), 6);
    let field = by_shell(&grid, |_| 1.0);
    for view in views() {
        let camera = Camera::orthographic(view).size(21, 21);
        check(&grid, camera, &Sum(&field), 2.0, |r, c| {
            let b = impact(&camera, &grid, r, c);
            chord(1.0, b) - chord(0.5, b)
        });
    }
}

#[test]
fn an_inverse_square_wind_projects_to_its_closed_form_column() {
    // rho = 1 / r^2 between r0 and R: the column at impact b is
    // (2 / b) (atan(L_R / b) - atan(L_0 / b)) with L_r = sqrt(r^2 - b^2). Each of the 1024
    // log-spaced shells holds the radial mean of 1 / r^2 over it, 1 / (r_k r_k+1), which
    // is within a factor q^2 of 1 / r^2 anywhere in it (q = r_k+1 / r_k): so is the
    // column. Lines whose closest approach lies well inside the grid cross whole shells
    // on both sides, where the errors nearly cancel: there it is far closer.
    let (r0, r1, n) = (0.01, 1.0, 1024);
    let grid = physics_grid(Edges::log_spaced(r0, r1, n), 4, 4);
    let edges = grid.radial_edges().to_vec();
    let field = by_shell(&grid, |k| 1.0 / (edges[k] * edges[k + 1]));
    let q2 = (r1 / r0).powf(2.0 / n as f64);
    let half = |r: f64, b: f64| (r * r - b * b).max(0.0).sqrt();
    let camera = Camera::orthographic(DVec3::new(0.2, 0.3, 1.0)).size(33, 33);
    let mut inner_worst: f64 = 0.0;
    for k in Kernel::ALL {
        let image = grid
            .projection(camera)
            .kernel(*k)
            .render(&Sum(&field))
            .unwrap();
        for row in 0..33 {
            for col in 0..33 {
                let b = impact(&camera, &grid, row, col);
                if b >= r1 {
                    assert_eq!(image.get(row, col), 0.0);
                    continue;
                }
                // atan(L / b) / b written as pi / 2b - atan(b / L) / b inside the core.
                let inv = |l: f64| {
                    if b == 0.0 {
                        1.0 / l
                    } else {
                        (b / l).atan() / b
                    }
                };
                let want = if b < r0 {
                    2.0 * (inv(half(r0, b)) - inv(half(r1, b)))
                } else {
                    2.0 / b * (half(r1, b) / b).atan()
                };
                let err = (image.get(row, col) - want).abs() / want;
                assert!(err <= q2 - 1.0, "{k} ({row}, {col}) b = {b}: {err}");
                if b < 0.9 {
                    inner_worst = inner_worst.max(err);
                }
            }
        }
    }
    // Measured 2.7e-4, a thirty-third of the bound.
    assert!(inner_worst < (q2 - 1.0) / 20.0, "{inner_worst}");
}

#[test]
fn extremes_are_the_outermost_and_innermost_shells_reached() {
    // f grows outward: the largest value on a line is the outer shell's, the smallest
    // that of the shell its closest approach lies in; NaN off the grid.
    let grid = physics_grid(Edges::uniform(0.0, 1.0, 6), 3, 5);
    let edges = grid.radial_edges().to_vec();
    let field = by_shell(&grid, |k| (k + 1) as f64);
    for view in views() {
        let camera = Camera::orthographic(view).extent(2.4, 2.4).size(19, 19);
        let innermost = |r, c| {
            let b = impact(&camera, &grid, r, c);
            match edges.windows(2).position(|e| b < e[1]) {
                Some(k) => (k + 1) as f64,
                None => f64::NAN,
            }
        };
        let outer = |r, c| {
            if innermost(r, c).is_nan() {
                f64::NAN
            } else {
                6.0
            }
        };
        // Exactly (lines through a shell boundary itself are not among these).
        check(&grid, camera, &Max(&field), 0.0, outer);
        check(&grid, camera, &Min(&field), 0.0, innermost);
        check(&grid, camera, &Mean(&field), 6.0, |r, c| {
            let b = impact(&camera, &grid, r, c);
            let sums = (0..6).fold((0.0, 0.0), |(s, l), k| {
                let dl = chord(edges[k + 1], b) - chord(edges[k], b);
                (s + (k + 1) as f64 * dl, l + dl)
            });
            if sums.1 > 0.0 {
                sums.0 / sums.1
            } else {
                f64::NAN
            }
        });
    }
}

#[test]
fn a_uniform_emitting_absorbing_sphere_saturates() {
    let grid = seed(Edges::uniform(0.0, 1.0, 4), 4);
    let (j, k) = (2.0, 1.5);
    let (emission, absorption) = (by_shell(&grid, |_| j), by_shell(&grid, |_| k));
    let ea = EmissionAbsorption::new(&emission[..], &absorption[..]);
    for view in views() {
        let camera = Camera::orthographic(view).size(17, 17);
        check(&grid, camera, &ea, j / k, |r, c| {
            let l = chord(1.0, impact(&camera, &grid, r, c));
            j / k * (1.0 - (-k * l).exp())
        });
    }
    // Without absorption it is the emission's column.
    let zero = by_shell(&grid, |_| 0.0);
    let thin = EmissionAbsorption::new(&emission[..], &zero[..]);
    let camera = Camera::orthographic(DVec3::new(0.5, -1.0, 0.25)).size(15, 15);
    check(&grid, camera, &thin, 2.0 * j, |r, c| {
        j * chord(1.0, impact(&camera, &grid, r, c))
    });
}

#[test]
fn emission_absorption_depends_on_which_half_is_in_front() {
    // Physics convention, two polar bins: z < 0 (theta > pi / 2) and z > 0. Looking along
    // +z a line crosses the lower half first.
    let grid = physics_grid(Edges::uniform(0.0, 1.0, 3), 2, 3);
    let [_, np, na] = grid.shape();
    let upper = |k: usize| k % (np * na) < na; // polar bin 0: theta < pi / 2
    let (j1, k1, j2, k2) = (1.0, 4.0, 3.0, 0.5); // upper, lower
    let emission: Vec<f64> = (0..3 * np * na)
        .map(|k| if upper(k) { j1 } else { j2 })
        .collect();
    let absorption: Vec<f64> = (0..3 * np * na)
        .map(|k| if upper(k) { k1 } else { k2 })
        .collect();
    let ea = EmissionAbsorption::new(&emission[..], &absorption[..]);
    let part = |j: f64, k: f64, l: f64| (j / k * (1.0 - (-k * l).exp()), (-k * l).exp());
    for (view, first, second) in [
        (DVec3::Z, (j2, k2), (j1, k1)),
        (-DVec3::Z, (j1, k1), (j2, k2)),
    ] {
        let camera = Camera::orthographic(view).size(13, 13);
        check(&grid, camera, &ea, 10.0, |r, c| {
            let half = chord(1.0, impact(&camera, &grid, r, c)) / 2.0;
            let (i_a, t_a) = part(first.0, first.1, half);
            let (i_b, _) = part(second.0, second.1, half);
            i_a + t_a * i_b
        });
    }
    let centre = |view| {
        let camera = Camera::orthographic(view).size(13, 13);
        grid.projection(camera).render(&ea).unwrap().get(6, 6)
    };
    let (up, down) = (centre(DVec3::Z), centre(-DVec3::Z));
    assert!((up - down).abs() > 0.5, "{up} {down}");
}

#[test]
fn a_pinhole_camera_sees_the_ball_within_its_angle() {
    // From distance D a line at angle a from the view passes the centre at b = D sin a.
    let grid = physics_grid(Edges::uniform(0.0, 1.0, 5), 4, 6);
    let field = by_shell(&grid, |_| 1.0);
    let eye = DVec3::new(0.0, -4.0, 1.0);
    for camera in [
        Camera::perspective(eye, DVec3::ZERO)
            .fov_y(0.6)
            .size(21, 17),
        Camera::perspective(eye, DVec3::new(0.1, 0.0, 0.0))
            .up(DVec3::new(1.0, 0.0, 1.0))
            .size(16, 16),
    ] {
        check(&grid, camera, &Sum(&field), 2.0, |r, c| {
            let ray = camera.ray(&grid, r, c).unwrap();
            assert_eq!(ray.origin, eye);
            chord(1.0, impact(&camera, &grid, r, c))
        });
    }
}

/// The scalar walker's image of `integrator` from the camera's rays' materialised visits,
/// each line's stopping after the first visit that leaves its state done.
fn materialised<I: Integrator>(grid: &SphericalGrid, camera: Camera, integrator: &I) -> Vec<f64> {
    let (px, py) = camera.pixels();
    let [_, np, na] = grid.shape();
    let mut out = Vec::new();
    for row in 0..py {
        for col in 0..px {
            let visits = grid.walk_vec(&camera.ray(grid, row, col).unwrap()).unwrap();
            let mut state = integrator.start();
            for v in visits {
                let [r, p, a] = v.index.to_array().map(|i| i as usize);
                let segment = spherical_traversal::Segment {
                    index: v.index,
                    offset: (r * np + p) * na + a,
                    t_enter: v.t_enter,
                    t_exit: v.t_exit,
                };
                integrator.visit(&mut state, &segment);
                if integrator.stops() && integrator.done(&state) {
                    break;
                }
            }
            out.push(integrator.finish(&state));
        }
    }
    out
}

/// A reproducible field of values in `[lo, lo + 1)`.
fn noise(grid: &SphericalGrid, seed: u64, lo: f64) -> Vec<f64> {
    let n: usize = grid.shape().iter().product();
    let mut rng = test_support::Rng(seed);
    (0..n).map(|_| lo + rng.unit()).collect()
}

/// Asserts that two images are the same bit for bit.
fn same_bits(got: &[f64], want: &[f64], k: Kernel) {
    assert_eq!(got.len(), want.len());
    for (p, (g, w)) in got.iter().zip(want).enumerate() {
        assert_eq!(g.to_bits(), w.to_bits(), "{k} pixel {p}: {g} vs {w}");
    }
}

/// Every kernel's image against the materialised one: `f64` kernels bit for bit, `f32`
/// kernels within `tol * scale` per pixel.
fn against_materialised<I: Integrator>(
    grid: &SphericalGrid,
    camera: Camera,
    integrator: &I,
    scale: f64,
) {
    let want = materialised(grid, camera, integrator);
    for (k, image, tol) in every_kernel(grid, camera, integrator) {
        for (p, (&got, &want)) in image.pixels().iter().zip(&want).enumerate() {
            if k.images_bit_for_bit() {
                same_bits(&[got], &[want], k);
            } else {
                assert!(
                    (got - want).abs() <= tol * scale || (got.is_nan() && want.is_nan()),
                    "{k} pixel {p}: {got} vs {want}"
                );
            }
        }
    }
}

#[test]
fn fused_kernels_match_the_materialised_walk() {
    let grids = [
        physics_grid(Edges::log_spaced(0.1, 2.0, 12), 9, 11),
        seed(Edges::uniform(0.0, 1.0, 10), 12),
        SphericalGrid::builder(Convention::Physics)
            .radial(Edges::uniform(0.2, 1.0, 7))
            .polar(Edges::uniform(0.3, 2.0, 5))
            .azimuthal(Edges::uniform(-1.0, 2.5, 6))
            .build()
            .unwrap(),
    ];
    for grid in &grids {
        let r = grid.r_max();
        let field = noise(grid, 7, -0.5);
        let field32: Vec<f32> = field.iter().map(|&v| v as f32).collect();
        let absorption = noise(grid, 11, 0.0);
        let ea = EmissionAbsorption::new(&field32[..], &absorption[..]);
        for camera in [
            Camera::orthographic(DVec3::new(0.3, -0.4, 1.0)).size(37, 29),
            Camera::orthographic(DVec3::Z).size(32, 32),
            Camera::perspective(
                grid.center() + DVec3::new(3.0, 2.0, -1.0) * r,
                grid.center(),
            )
            .size(23, 31),
        ] {
            against_materialised(grid, camera, &Sum(&field), 2.0 * r);
            against_materialised(grid, camera, &Sum(&field32), 2.0 * r);
            against_materialised(grid, camera, &Mean(&field), 1.0);
            against_materialised(grid, camera, &ea, 2.0 * r);
            // Extremes: the f32 kernels may swap a voxel met within their bound of a
            // boundary, so only the f64 ones are compared there (the runs kernel's visit
            // the same voxels: the same extremes).
            for (k, image, _) in every_kernel(grid, camera, &Max(&field)) {
                if k.is_double() {
                    same_bits(image.pixels(), &materialised(grid, camera, &Max(&field)), k);
                }
            }
            for (k, image, _) in every_kernel(grid, camera, &Min(&field)) {
                if k.is_double() {
                    same_bits(image.pixels(), &materialised(grid, camera, &Min(&field)), k);
                }
            }
        }
    }
}

#[test]
fn emission_absorption_stops_lines_below_its_transmittance_cutoff() {
    let grid = physics_grid(Edges::log_spaced(0.1, 2.0, 12), 9, 11);
    let r = grid.r_max();
    let emission = noise(&grid, 3, 0.0);
    // About ten e-folds across the sphere: most central lines become opaque.
    let absorption: Vec<f64> = noise(&grid, 4, 2.0).iter().map(|k| k * 2.0 / r).collect();
    let camera = Camera::orthographic(DVec3::new(0.3, -0.4, 1.0)).size(37, 29);
    let exact = EmissionAbsorption::new(&emission[..], &absorption[..]);
    let full = materialised(&grid, camera, &exact);
    let max_source = (0..emission.len())
        .map(|o| emission[o] / absorption[o])
        .fold(0.0, f64::max);
    for cutoff in [1e-3, 0.05, 0.5] {
        let ea = exact.stop_below(cutoff);
        let want = materialised(&grid, camera, &ea);
        // Lines do stop, and what they leave out is within the documented bound.
        let stopped = want.iter().zip(&full).filter(|(w, f)| w != f).count();
        assert!(
            stopped > want.len() / 4,
            "cutoff {cutoff}: {stopped} lines stopped"
        );
        for (w, f) in want.iter().zip(&full) {
            assert!(
                *w <= *f && f - w <= cutoff * max_source,
                "cutoff {cutoff}: {w} vs {f}"
            );
        }
        for (k, image, tol) in every_kernel(&grid, camera, &ea) {
            for (p, (&got, &want)) in image.pixels().iter().zip(&want).enumerate() {
                if k.images_bit_for_bit() {
                    same_bits(&[got], &[want], k);
                } else {
                    // A line may stop one visit earlier or later where its transmittance
                    // is within f32 rounding (or the runs kernels' bound) of the cutoff.
                    let bound = tol * 2.0 * r + cutoff * max_source;
                    assert!(
                        (got - want).abs() <= bound,
                        "{k} pixel {p}: {got} vs {want}"
                    );
                }
            }
        }
    }
    // 0 stops nothing: the exact image, bit for bit.
    let never = exact.stop_below(0.0);
    for (k, image, tol) in every_kernel(&grid, camera, &never) {
        if k.images_bit_for_bit() {
            same_bits(image.pixels(), &full, k);
        } else if k.is_double() {
            for (&got, &want) in image.pixels().iter().zip(&full) {
                assert!((got - want).abs() <= tol * 2.0 * r, "{k}: {got} vs {want}");
            }
        }
    }
    for bad in [-0.1, 1.5, f64::NAN, f64::INFINITY] {
        let got = grid.projection(camera).render(&exact.stop_below(bad));
        assert!(
            matches!(got, Err(ProjectError::StopBelow(t)) if t.to_bits() == bad.to_bits()),
            "{bad}: {got:?}"
        );
    }
}

#[test]
fn images_do_not_depend_on_threads() {
    let grid = physics_grid(Edges::log_spaced(0.1, 2.0, 16), 8, 16);
    let field = noise(&grid, 3, 0.0);
    let camera = Camera::orthographic(DVec3::new(1.0, 1.0, 1.0)).size(70, 45);
    for &k in Kernel::ALL {
        let one = grid
            .projection(camera)
            .kernel(k)
            .threads(1)
            .render(&Sum(&field))
            .unwrap();
        let two = grid
            .projection(camera)
            .kernel(k)
            .threads(2)
            .render(&Sum(&field))
            .unwrap();
        let pool = grid
            .projection(camera)
            .kernel(k)
            .render(&Sum(&field))
            .unwrap();
        assert_eq!(one, two, "{k}");
        assert_eq!(one, pool, "{k}");
        assert_eq!((one.width(), one.height()), (70, 45));
    }
}

/// Asserts that the windows between the edges `rows` x `cols` of `camera`'s image, put
/// together, are the whole image bit for bit.
fn windows_tile_the_image<I: Integrator>(
    grid: &SphericalGrid,
    camera: Camera,
    k: Kernel,
    integrator: &I,
    rows: &[usize],
    cols: &[usize],
) {
    let whole = grid
        .projection(camera)
        .kernel(k)
        .render(integrator)
        .unwrap();
    let (px, py) = camera.pixels();
    let mut image = vec![f64::NAN; px * py];
    for r in rows.windows(2) {
        for c in cols.windows(2) {
            let part = grid
                .projection(camera)
                .kernel(k)
                .window(r[0]..r[1], c[0]..c[1])
                .render(integrator)
                .unwrap();
            assert_eq!((part.width(), part.height()), (c[1] - c[0], r[1] - r[0]));
            for row in r[0]..r[1] {
                for col in c[0]..c[1] {
                    image[row * px + col] = part.get(row - r[0], col - c[0]);
                }
            }
        }
    }
    same_bits(&image, whole.pixels(), k);
}

#[test]
fn windows_put_together_give_the_whole_image() {
    let grid = physics_grid(Edges::log_spaced(0.1, 2.0, 16), 8, 16);
    let field = noise(&grid, 4, 0.0);
    let absorption = noise(&grid, 5, 0.0);
    let ea = EmissionAbsorption::new(&field[..], &absorption[..]);
    let camera = Camera::orthographic(DVec3::new(1.0, -2.0, 0.5)).size(70, 45);
    for &k in Kernel::ALL {
        // Window edges on the 16-pixel tiles: every kernel, bit for bit.
        let sum = Sum(&field);
        windows_tile_the_image(&grid, camera, k, &sum, &[0, 16, 45], &[0, 32, 48, 70]);
        windows_tile_the_image(&grid, camera, k, &ea, &[0, 32, 45], &[0, 16, 70]);
        // Anywhere: the f64 kernels, whose lanes never depend on their neighbours.
        if k.is_double() {
            let (rows, cols) = ([0, 7, 30, 45], [0, 1, 35, 69, 70]);
            windows_tile_the_image(&grid, camera, k, &sum, &rows, &cols);
        }
    }
}

#[test]
fn empty_windows_and_windows_past_the_image_are_errors() {
    let grid = physics_grid(Edges::uniform(0.0, 1.0, 4), 2, 4);
    let field = vec![1.0; 32];
    let camera = Camera::orthographic(DVec3::Z).size(20, 10);
    for (rows, cols) in [(0..0, 0..5), (0..10, 3..3), (0..11, 0..20), (5..10, 15..21)] {
        let got = grid
            .projection(camera)
            .window(rows.clone(), cols.clone())
            .render(&Sum(&field));
        assert_eq!(
            got,
            Err(ProjectError::Window {
                rows,
                cols,
                px: 20,
                py: 10
            })
        );
    }
}

#[test]
fn bad_cameras_and_fields_are_errors() {
    let grid = physics_grid(Edges::uniform(0.0, 1.0, 2), 2, 2);
    let field = vec![1.0; 8];
    let render = |camera: Camera| grid.projection(camera).render(&Sum(&field[..]));
    let ortho = Camera::orthographic(DVec3::Z);
    assert_eq!(
        render(Camera::orthographic(DVec3::ZERO)),
        Err(ProjectError::ZeroView)
    );
    assert_eq!(
        render(Camera::orthographic(DVec3::splat(1e-320))),
        Err(ProjectError::ZeroView)
    );
    assert_eq!(
        render(Camera::orthographic(DVec3::new(f64::NAN, 0.0, 1.0))),
        Err(ProjectError::NonFiniteCamera)
    );
    assert_eq!(
        render(ortho.up(DVec3::new(0.0, 0.0, -2.0))),
        Err(ProjectError::UpParallelToView)
    );
    assert_eq!(
        render(ortho.up(DVec3::ZERO)),
        Err(ProjectError::UpParallelToView)
    );
    assert_eq!(
        render(ortho.look_at(DVec3::new(0.0, f64::INFINITY, 0.0))),
        Err(ProjectError::NonFiniteCamera)
    );
    for (w, h) in [
        (0.0, 1.0),
        (1.0, -1.0),
        (f64::NAN, 1.0),
        (1.0, f64::INFINITY),
    ] {
        let got = render(ortho.extent(w, h));
        assert!(
            matches!(got, Err(ProjectError::Extent { width, height })
                if width.to_bits() == w.to_bits() && height.to_bits() == h.to_bits()),
            "{w} {h}: {got:?}"
        );
    }
    assert_eq!(
        render(ortho.size(0, 4)),
        Err(ProjectError::Size { px: 0, py: 4 })
    );
    assert_eq!(
        render(ortho.size(usize::MAX, 2)),
        Err(ProjectError::Size {
            px: usize::MAX,
            py: 2
        })
    );
    let pinhole = Camera::perspective(DVec3::new(0.0, 0.0, -3.0), DVec3::ZERO);
    for fov in [0.0, PI, -1.0, f64::NAN] {
        let got = render(pinhole.fov_y(fov));
        assert!(
            matches!(got, Err(ProjectError::FieldOfView(f)) if f.to_bits() == fov.to_bits()),
            "{fov}: {got:?}"
        );
    }
    assert_eq!(
        render(Camera::perspective(DVec3::ONE, DVec3::ONE)),
        Err(ProjectError::ZeroView)
    );
    // The default up is parallel to a view along y: x is taken instead.
    assert!(render(Camera::orthographic(DVec3::Y)).is_ok());

    let short = [1.0; 7];
    assert_eq!(
        grid.projection(ortho).render(&Sum(&short[..])),
        Err(ProjectError::FieldLength {
            name: "field",
            shape: [2, 2, 2],
            len: 7
        })
    );
    let mut nan = field.clone();
    nan[5] = f64::NAN;
    assert_eq!(
        grid.projection(ortho).render(&Max(&nan[..])),
        Err(ProjectError::NonFiniteValue {
            name: "field",
            offset: 5
        })
    );
    let mut negative = field.clone();
    negative[3] = -1e-300;
    let ea = EmissionAbsorption::new(&field[..], &negative[..]);
    assert_eq!(
        grid.projection(ortho).render(&ea),
        Err(ProjectError::NegativeValue {
            name: "absorption",
            offset: 3
        })
    );
    let ea = EmissionAbsorption::new(&nan[..], &field[..]);
    assert_eq!(
        grid.projection(ortho).render(&ea),
        Err(ProjectError::NonFiniteValue {
            name: "emission",
            offset: 5
        })
    );
    // Messages name the problem.
    let e = ProjectError::FieldLength {
        name: "field",
        shape: [2, 2, 2],
        len: 7,
    };
    assert_eq!(
        e.to_string(),
        "field has 7 values, the grid 2x2x2 = 8 voxels"
    );
}

/// Every kernel's image of `typed` and of `chosen`, bit for bit the same.
fn same_images<I: Integrator>(
    grid: &SphericalGrid,
    camera: Camera,
    typed: &I,
    chosen: &spherical_traversal::BuiltinIntegrator<'_>,
) {
    for &k in Kernel::ALL {
        let projection = grid.projection(camera).kernel(k);
        let want = projection.render(typed).unwrap();
        let got = projection.render_builtin(chosen).unwrap();
        same_bits(got.pixels(), want.pixels(), k);
    }
}

/// The built-in integrator called `name` over `field`.
fn by_name<'a>(name: &str, field: Field<'a>) -> spherical_traversal::BuiltinIntegrator<'a> {
    name.parse::<Builtin>().unwrap().over(field)
}

#[test]
fn builtins_chosen_by_name_give_the_typed_integrators_images_bit_for_bit() {
    let grids = [
        physics_grid(Edges::log_spaced(0.1, 2.0, 12), 9, 11),
        seed(Edges::uniform(0.0, 1.0, 10), 12),
    ];
    for grid in &grids {
        let r = grid.r_max();
        let f64s = noise(grid, 5, -0.5);
        let f32s: Vec<f32> = f64s.iter().map(|&v| v as f32).collect();
        let k64 = noise(grid, 6, 0.0);
        let k32: Vec<f32> = k64.iter().map(|&v| v as f32).collect();
        // The f32 values as f64s (exactly): typed integrators over them give the images
        // of f32 fields, with the f64 instantiations the other tests make.
        let widen = |v: &[f32]| -> Vec<f64> { v.iter().map(|&x| x.into()).collect() };
        let (f32s_wide, k32_wide) = (widen(&f32s), widen(&k32));
        for camera in [
            Camera::orthographic(DVec3::new(0.3, -0.4, 1.0)).size(37, 29),
            Camera::perspective(
                grid.center() + DVec3::new(3.0, 2.0, -1.0) * r,
                grid.center(),
            )
            .size(23, 31),
        ] {
            same_images(
                grid,
                camera,
                &Sum(&f64s),
                &by_name("sum", Field::F64(&f64s)),
            );
            same_images(
                grid,
                camera,
                &Sum(&f32s),
                &by_name("sum", Field::F32(&f32s)),
            );
            same_images(
                grid,
                camera,
                &Mean(&f32s_wide),
                &by_name("mean", Field::F32(&f32s)),
            );
            same_images(
                grid,
                camera,
                &Max(&f64s),
                &by_name("max", Field::F64(&f64s)),
            );
            same_images(
                grid,
                camera,
                &Min(&f32s_wide),
                &by_name("min", Field::F32(&f32s)),
            );
            for cutoff in [0.0, 0.2] {
                let typed = EmissionAbsorption::new(&f32s[..], &k64[..]).stop_below(cutoff);
                let chosen = Builtin::EmissionAbsorption
                    .over(&f32s[..])
                    .absorption(&k64[..])
                    .stop_below(cutoff);
                same_images(grid, camera, &typed, &chosen);
                let typed = EmissionAbsorption::new(&f64s[..], &k32_wide[..]).stop_below(cutoff);
                let chosen = Builtin::EmissionAbsorption
                    .over(&f64s[..])
                    .absorption(&k32[..])
                    .stop_below(cutoff);
                same_images(grid, camera, &typed, &chosen);
            }
            // voxel-sum has no typed twin: each visit's value once, from the materialised
            // walk (the f64 kernels; the f32 ones may split a stay in two).
            let [_, np, na] = grid.shape();
            let (px, py) = camera.pixels();
            let mut want = Vec::new();
            for row in 0..py {
                for col in 0..px {
                    let ray = camera.ray(grid, row, col).unwrap();
                    let visits = grid.walk_vec(&ray).unwrap();
                    want.push(visits.iter().fold(0.0, |acc, v| {
                        let [i, j, k] = v.index.to_array().map(|i| i as usize);
                        acc + f64s[(i * np + j) * na + k]
                    }));
                }
            }
            // The f64 runs visit the same voxels, summed in another order where a line
            // gives its mirror image's pixel too.
            let voxel_sum = by_name("voxel-sum", Field::F64(&f64s));
            for &k in Kernel::ALL.iter().filter(|k| k.is_double()) {
                let projection = grid.projection(camera).kernel(k);
                let image = projection.render_builtin(&voxel_sum).unwrap();
                if k.images_bit_for_bit() {
                    same_bits(image.pixels(), &want, k);
                } else {
                    for (&got, &want) in image.pixels().iter().zip(&want) {
                        assert!((got - want).abs() <= 1e-12 * want.abs().max(1.0), "{k}");
                    }
                }
            }
        }
    }
}

#[test]
fn builtins_have_names_and_refuse_options_they_do_not_take() {
    for &b in Builtin::ALL {
        assert_eq!(b.name().parse::<Builtin>(), Ok(b));
        assert_eq!(b.to_string(), b.name());
    }
    assert_eq!(
        "column".parse::<Builtin>(),
        Err(UnknownIntegrator("column".into()))
    );
    assert_eq!(
        UnknownIntegrator("column".into()).to_string(),
        "unknown integrator 'column' (expected one of: sum, mean, max, min, voxel-sum, \
         emission-absorption)"
    );
    let grid = physics_grid(Edges::uniform(0.0, 1.0, 2), 2, 2);
    let field = [1.0; 8];
    let camera = Camera::orthographic(DVec3::Z).size(4, 4);
    let render =
        |i: &spherical_traversal::BuiltinIntegrator<'_>| grid.projection(camera).render_builtin(i);
    let ea = Builtin::EmissionAbsorption.over(&field[..]);
    assert_eq!(render(&ea), Err(ProjectError::MissingAbsorption));
    assert_eq!(
        ProjectError::MissingAbsorption.to_string(),
        "emission-absorption needs an absorption field"
    );
    let not_for = |option| ProjectError::NotFor {
        option,
        integrator: "max",
    };
    let max = Builtin::Max.over(&field[..]);
    assert_eq!(
        render(&max.absorption(&field[..])),
        Err(not_for("absorption"))
    );
    assert_eq!(render(&max.stop_below(0.5)), Err(not_for("stop_below")));
    assert_eq!(
        not_for("absorption").to_string(),
        "absorption is only for emission-absorption, not max"
    );
    assert_eq!(
        render(&ea.absorption(&field[..]).stop_below(2.0)),
        Err(ProjectError::StopBelow(2.0))
    );
    // The fields are checked as the typed integrators check theirs.
    let mut negative = field;
    negative[3] = -1.0;
    assert_eq!(
        render(&ea.absorption(&negative[..])),
        Err(ProjectError::NegativeValue {
            name: "absorption",
            offset: 3
        })
    );
    assert_eq!(
        render(&Builtin::VoxelSum.over(&field[..7])),
        Err(ProjectError::FieldLength {
            name: "field",
            shape: [2, 2, 2],
            len: 7
        })
    );
    let mut nan = field;
    nan[6] = f64::NAN;
    assert_eq!(
        render(
            &Builtin::EmissionAbsorption
                .over(&nan[..])
                .absorption(&field[..])
        ),
        Err(ProjectError::NonFiniteValue {
            name: "emission",
            offset: 6
        })
    );
}

#[test]
fn every_builtin_is_documented_in_the_spec_by_its_name() {
    // The built-ins' table is the library's (`Builtin::ALL`); SPEC section 6 describes each
    // by the name the command line and Python take.
    let spec = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/SPEC.md"))
        .expect("docs/SPEC.md");
    let section = &spec[spec.find("## 6.").unwrap()..spec.find("## 7.").unwrap()];
    let integrators = &section[section.find("**Integrators**").unwrap()..];
    for builtin in spherical_traversal::Builtin::ALL {
        let name = format!("`{}`", builtin.name());
        assert!(
            integrators.contains(&name),
            "{name} is not in SPEC section 6"
        );
        assert_eq!(builtin.name().parse(), Ok(*builtin));
        assert!(!builtin.summary().is_empty());
    }
}

#[test]
fn camera_parts_give_the_camera_of_the_builder_calls_and_refuse_misplaced_parts() {
    use spherical_traversal::{CameraParts, MisplacedPart};
    let grid = seed_grid_at(
        DVec3::new(0.5, -1.0, 2.0),
        Edges::uniform(0.0, 3.0, 4),
        4,
        4,
    );
    let (view, eye, at, up) = (
        DVec3::new(0.3, 1.0, -0.5),
        DVec3::new(-4.0, 1.0, 6.0),
        DVec3::new(0.1, 0.2, 0.3),
        DVec3::new(0.0, 0.0, 1.0),
    );
    let none = CameraParts::default();
    let cases = [
        (none, Camera::orthographic(DVec3::Z)),
        (
            CameraParts {
                view: Some(view),
                look_at: Some(at),
                extent: Some((2.0, 3.0)),
                up: Some(up),
                size: Some((40, 30)),
                ..none
            },
            Camera::orthographic(view)
                .look_at(at)
                .extent(2.0, 3.0)
                .up(up)
                .size(40, 30),
        ),
        (
            CameraParts {
                eye: Some(eye),
                ..none
            },
            Camera::perspective(eye, grid.center()),
        ),
        (
            CameraParts {
                eye: Some(eye),
                look_at: Some(at),
                fov_y: Some(0.7),
                up: Some(up),
                size: Some((20, 10)),
                ..none
            },
            Camera::perspective(eye, at).fov_y(0.7).up(up).size(20, 10),
        ),
    ];
    for (parts, want) in cases {
        assert_eq!(parts.camera(&grid), Ok(want), "{parts:?}");
    }
    let pinhole = CameraParts {
        eye: Some(eye),
        ..none
    };
    let misplaced = [
        (
            CameraParts {
                view: Some(view),
                ..pinhole
            },
            MisplacedPart::View,
        ),
        (
            CameraParts {
                extent: Some((1.0, 1.0)),
                ..pinhole
            },
            MisplacedPart::Extent,
        ),
        (
            CameraParts {
                fov_y: Some(0.5),
                ..none
            },
            MisplacedPart::FovY,
        ),
    ];
    for (parts, want) in misplaced {
        assert_eq!(parts.camera(&grid), Err(want), "{parts:?}");
    }
    assert_eq!(
        MisplacedPart::FovY.to_string(),
        "fov_y is for pinhole cameras: give eye too"
    );
}
