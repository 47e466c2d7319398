//! The runs kernels (`f64-runs`, `f32-runs`) against the scalar walker's images on scenes
//! that stress their closed forms: views along the axes, along an edge plane and along a
//! cone's generator, lines through the centre and a fan's axis (left to the scalar
//! walker), tangent lines, hollow cores, sectors (one straddling angle 0, one wider than
//! pi), both conventions, off-centre grids, zoomed and shifted images, every built-in
//! integrator.

use glam::DVec3;
use spherical_traversal::{
    Builtin, Camera, Convention, Edges, EmissionAbsorption, Field, Image, Integrator, Kernel, Max,
    Mean, Min, SphericalGrid, Sum,
};
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI, TAU};

/// The scenes' grids, by name.
fn grids() -> Vec<(&'static str, SphericalGrid)> {
    let build = |b: spherical_traversal::GridBuilder| b.build().unwrap();
    vec![
        (
            "physics, log shells, hollow core",
            build(
                SphericalGrid::builder(Convention::Physics)
                    .radial(Edges::log_spaced(0.05, 2.0, 13))
                    .polar(Edges::uniform(0.0, PI, 10))
                    .azimuthal(Edges::uniform(0.0, TAU, 12)),
            ),
        ),
        (
            "physics sectors, off centre",
            build(
                SphericalGrid::builder(Convention::Physics)
                    .center(DVec3::new(0.5, -1.0, 0.25))
                    .radial(Edges::explicit(vec![0.0, 0.3, 0.35, 0.9, 1.5]))
                    .polar(Edges::explicit(vec![0.2, 0.9, FRAC_PI_2, 2.0, 2.9]))
                    .azimuthal(Edges::uniform(-1.0, 2.5, 7)),
            ),
        ),
        (
            "physics, a sector wider than pi, axisymmetric in theta",
            build(
                SphericalGrid::builder(Convention::Physics)
                    .radial(Edges::uniform(0.1, 1.0, 6))
                    .azimuthal(Edges::explicit(vec![FRAC_PI_4, 1.0, 2.0, 4.5, 5.0])),
            ),
        ),
        (
            "physics, axisymmetric",
            build(
                SphericalGrid::builder(Convention::Physics)
                    .radial(Edges::uniform(0.0, 1.0, 8))
                    .polar(Edges::uniform(0.0, PI, 9)),
            ),
        ),
        (
            "seed, off centre",
            build(
                SphericalGrid::builder(Convention::Seed)
                    .center(DVec3::new(0.25, -0.5, 1.0))
                    .radial(Edges::uniform(0.0, 2.0, 9))
                    .polar(Edges::uniform(0.0, TAU, 8))
                    .azimuthal(Edges::uniform(0.0, TAU, 12)),
            ),
        ),
        (
            "seed sectors, hollow core",
            build(
                SphericalGrid::builder(Convention::Seed)
                    .radial(Edges::uniform(0.4, 1.2, 5))
                    .polar(Edges::uniform(-0.5, 2.0, 5))
                    .azimuthal(Edges::uniform(1.0, 4.0, 6)),
            ),
        ),
    ]
}

/// The cameras of every scene over `grid`: along the axes, along the physics phi edge
/// plane at `pi / 4` and near the physics cone at `theta = pi / 3`'s generator, nearly
/// along an axis, oblique; odd sizes (the centre pixel's line passes through the centre),
/// a zoomed and shifted image.
fn cameras(grid: &SphericalGrid) -> Vec<Camera> {
    let r = grid.r_max();
    let c = grid.center();
    let mut cameras: Vec<Camera> = [
        DVec3::Z,
        -DVec3::Z,
        DVec3::X,
        DVec3::Y,
        DVec3::new(1.0, 1.0, 0.3),
        DVec3::new((PI / 3.0).sin(), 0.0, (PI / 3.0).cos()),
        DVec3::new(1e-9, 0.0, 1.0),
        DVec3::new(0.35, 1.0, -0.5),
    ]
    .into_iter()
    .map(|v| Camera::orthographic(v).size(33, 31))
    .collect();
    cameras.push(
        Camera::orthographic(DVec3::new(-0.3, 0.8, 0.2))
            .look_at(c + DVec3::new(0.2, 0.1, -0.3) * r)
            .extent(0.7 * r, 0.5 * r)
            .size(40, 24),
    );
    // Pinhole cameras outside the grid: the whole grid in view, an off-centre look, an
    // eye on the z axis (lines along it and through the centre), an eye just outside the
    // outer sphere with a wide view (lines at every angle, some away from the grid), and
    // one looking away from it.
    cameras.extend([
        Camera::perspective(c + DVec3::new(0.3, -3.0, 0.8) * r, c)
            .fov_y(0.9)
            .size(33, 31),
        Camera::perspective(
            c + DVec3::new(-2.0, 1.5, 2.5) * r,
            c + DVec3::new(0.2, 0.1, -0.3) * r,
        )
        .fov_y(0.4)
        .size(24, 20),
        Camera::perspective(c + DVec3::new(0.0, 0.0, 3.0) * r, c).size(31, 31),
        Camera::perspective(
            c + DVec3::new(0.6, 0.5, -0.7) * (1.05 * r / 1.0488088481701516),
            c,
        )
        .fov_y(2.6)
        .size(29, 27),
        // A far eye with a narrow view (the closest points free of the eye's distance).
        Camera::perspective(c + DVec3::new(0.3, -1.0, 0.5).normalize() * 1000.0 * r, c)
            .fov_y(2.2e-3)
            .size(23, 21),
        // Looking away from the grid: every line's chord lies behind the eye.
        Camera::perspective(
            c + DVec3::new(0.0, 3.0, 0.0) * r,
            c + DVec3::new(0.0, 6.0, 0.0) * r,
        )
        .fov_y(0.6)
        .size(9, 7),
    ]);
    cameras
}

/// A reproducible field of values in `[lo, lo + 1)`.
fn noise(grid: &SphericalGrid, seed: u64, lo: f64) -> Vec<f64> {
    let n: usize = grid.shape().iter().product();
    let mut rng = test_support::Rng(seed);
    (0..n).map(|_| lo + rng.unit()).collect()
}

fn render<I: Integrator>(grid: &SphericalGrid, camera: Camera, k: Kernel, i: &I) -> Image {
    grid.projection(camera).kernel(k).render(i).unwrap()
}

/// Asserts that `got` is within `tol` times the largest pixel of `want` of it, pixel by
/// pixel (NaN where `want` is); returns how many pixels differ at all.
fn within(got: &Image, want: &Image, tol: f64, ctx: &str) -> usize {
    let largest = want
        .pixels()
        .iter()
        .filter(|p| p.is_finite())
        .fold(0.0f64, |m, p| m.max(p.abs()));
    let mut differ = 0;
    for (p, (&g, &w)) in got.pixels().iter().zip(want.pixels()).enumerate() {
        assert!(
            (g - w).abs() <= tol * largest || (g.is_nan() && w.is_nan()),
            "{ctx}: pixel {p}: {g} vs {w} (largest {largest})"
        );
        differ += (g.to_bits() != w.to_bits()) as usize;
    }
    differ
}

#[test]
fn runs_images_are_the_scalar_walkers_within_their_bounds() {
    let mut compared = 0;
    for (name, grid) in grids() {
        // Pixels whose f64-runs sum is not the scalar walker's bit for bit: some in every
        // scene (the runs' own arithmetic, not the packets').
        let mut rounded = 0;
        let field = noise(&grid, 5, 0.5);
        let field32: Vec<f32> = field.iter().map(|&v| v as f32).collect();
        let absorption: Vec<f64> = noise(&grid, 9, 0.0)
            .iter()
            .map(|k| k / grid.r_max())
            .collect();
        let ea = EmissionAbsorption::new(&field32[..], &absorption[..]);
        for camera in cameras(&grid) {
            let ctx = |what: &str, k: Kernel| format!("{name}, {camera:?}, {what}, {k}");
            let scalar = |i: &dyn Fn(Kernel) -> Image| i(Kernel::Scalar);
            // Sums, means and emission-absorption: within 1e-12 (f64) and 2e-5 (f32) of
            // the largest pixel.
            for k in [Kernel::F64Runs, Kernel::F32Runs] {
                let tol = if k.is_double() { 1e-12 } else { 2e-5 };
                let sum = |k| render(&grid, camera, k, &Sum(&field));
                let differ = within(&sum(k), &scalar(&sum), tol, &ctx("sum", k));
                if k.is_double() {
                    rounded += differ;
                }
                let sum32 = |k| render(&grid, camera, k, &Sum(&field32));
                within(&sum32(k), &scalar(&sum32), tol, &ctx("sum f32", k));
                let mean = |k| render(&grid, camera, k, &Mean(&field));
                within(&mean(k), &scalar(&mean), tol, &ctx("mean", k));
                let emission = |k| render(&grid, camera, k, &ea);
                within(&emission(k), &scalar(&emission), tol, &ctx("emission", k));
            }
            // The f64 runs visit the scalar walker's voxels: the same extremes and
            // voxel-sums, bit for bit.
            let k = Kernel::F64Runs;
            let max = |k| render(&grid, camera, k, &Max(&field));
            let min = |k| render(&grid, camera, k, &Min(&field));
            let voxel_sum = |k| {
                let voxel_sum = Builtin::VoxelSum.over(Field::F64(&field));
                grid.projection(camera)
                    .kernel(k)
                    .render_builtin(&voxel_sum)
                    .unwrap()
            };
            let images: [(&str, &dyn Fn(Kernel) -> Image); 2] = [("max", &max), ("min", &min)];
            for (what, image) in images {
                let differ = within(&image(k), &image(Kernel::Scalar), 0.0, &ctx(what, k));
                assert_eq!(differ, 0);
            }
            within(
                &voxel_sum(k),
                &voxel_sum(Kernel::Scalar),
                1e-14,
                &ctx("voxel-sum", k),
            );
            compared += 1;
        }
        assert!(rounded > 0, "{name}");
    }
    assert_eq!(compared, 6 * 15);
}

#[test]
fn runs_kernels_render_pinhole_cameras_inside_the_grid_and_other_integrators_with_the_packets() {
    let (_, grid) = grids().swap_remove(0);
    let field = noise(&grid, 3, 0.0);
    /// Sum by another name: no built-in shape, so the packets render it.
    struct Column<'a>(&'a [f64]);
    impl Integrator for Column<'_> {
        type State = f64;
        fn start(&self) -> f64 {
            0.0
        }
        fn visit(&self, acc: &mut f64, s: &spherical_traversal::Segment) {
            *acc += self.0[s.offset] * s.length();
        }
        fn finish(&self, acc: &f64) -> f64 {
            *acc
        }
    }
    let ortho = Camera::orthographic(DVec3::new(0.3, -0.4, 1.0)).size(21, 19);
    // A pinhole camera inside the grid (outside it, the runs render pinhole cameras too).
    let pinhole = Camera::perspective(DVec3::new(0.3, 0.2, -0.1), DVec3::ZERO).size(21, 19);
    for runs in [Kernel::F64Runs, Kernel::F32Runs] {
        // The packet kernels of the runs kernels' precision give these images: the f64
        // ones bit for bit whatever their width.
        let by_runs = render(&grid, ortho, runs, &Column(&field));
        let by_pinhole = render(&grid, pinhole, runs, &Sum(&field));
        if runs.is_double() {
            let scalar = render(&grid, ortho, Kernel::Scalar, &Column(&field));
            assert_eq!(by_runs, scalar, "{runs}");
            assert_eq!(
                by_pinhole,
                render(&grid, pinhole, Kernel::Scalar, &Sum(&field))
            );
        } else {
            let packets = render(&grid, ortho, register_f32(), &Column(&field));
            assert_eq!(by_runs, packets, "{runs}");
        }
    }
}

#[test]
fn runs_kernels_walk_batches_with_the_packets_of_their_precision() {
    let (_, grid) = grids().swap_remove(1);
    let rays: Vec<spherical_traversal::Ray> = (0..64)
        .map(|i| {
            let a = i as f64 * 0.37;
            spherical_traversal::Ray::new(
                grid.center() + DVec3::new(3.0 * a.cos(), 3.0 * a.sin(), 1.0 - 0.03 * i as f64),
                DVec3::new(-a.cos(), -a.sin() + 0.1, -0.2),
            )
        })
        .collect();
    let walk = |k: Kernel| grid.batch().kernel(k).threads(1).walk_csr(&rays[..]);
    let scalar = walk(Kernel::Scalar);
    assert_eq!(walk(Kernel::F64Runs).visits, scalar.visits);
    assert_eq!(walk(Kernel::F32Runs).visits, walk(register_f32()).visits);
}

/// The f32 packet kernel of one vector register in this build.
fn register_f32() -> Kernel {
    if cfg!(target_feature = "avx512f") {
        Kernel::F32x16
    } else {
        Kernel::F32x8
    }
}
