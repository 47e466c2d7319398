//! Rays lying in an angular boundary surface under both tie rules (SPEC section 1,
//! `BoundaryTie`): a fan's half-planes in both conventions (through the fan's axis,
//! parallel to it, within the tolerance of it, on coordinate planes and on edges that are
//! not), the physics equatorial plane and a physics cone through the centre. A lying ray
//! must get the voxels of the same ray turned (or moved) a hair to the rule's side of the
//! boundary, in every kernel: the `f64` kernels the scalar walker's visits bit for bit,
//! the `f32` kernels its voxels where the boundary is a coordinate plane.

use glam::DVec3;
use spherical_traversal::{BoundaryTie, Convention, Edges, Kernel, Ray, SphericalGrid};
use std::f64::consts::{PI, TAU};

/// A hair: far above the lying tolerance, far below any bin.
const HAIR: f64 = 1e-9;

fn grid(convention: Convention, polar: Edges, azimuthal: Edges, tie: BoundaryTie) -> SphericalGrid {
    SphericalGrid::builder(convention)
        .radial(Edges::uniform(0.0, 10.0, 4))
        .polar(polar)
        .azimuthal(azimuthal)
        .boundary_tie(tie)
        .build()
        .unwrap()
}

/// `v` turned by `angle` about the z axis.
fn about_z(v: DVec3, angle: f64) -> DVec3 {
    let (s, c) = angle.sin_cos();
    DVec3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z)
}

/// `v` turned by `angle` about the y axis, in the sense of `atan2(z, x)` (the seed
/// convention's azimuthal angle).
fn about_y(v: DVec3, angle: f64) -> DVec3 {
    let (s, c) = angle.sin_cos();
    DVec3::new(c * v.x - s * v.z, v.y, s * v.x + c * v.z)
}

/// The voxels of `ray` in the limit of a vanishing hair: the scalar walker's, without
/// visits shorter than `1e-6` (the turned line's own slivers where it passes the axis a
/// rounding error away), touching visits of one voxel joined.
fn limit_voxels(grid: &SphericalGrid, ray: Ray) -> Vec<[u32; 3]> {
    let mut out: Vec<[u32; 3]> = Vec::new();
    for v in grid.walk_vec(&ray).unwrap() {
        let index = v.index.to_array();
        if v.t_exit - v.t_enter >= 1e-6 && out.last() != Some(&index) {
            out.push(index);
        }
    }
    out
}

/// The voxels of `ray` with `kernel`.
fn voxels(grid: &SphericalGrid, ray: Ray, kernel: Kernel) -> Vec<[u32; 3]> {
    let csr = grid.batch().kernel(kernel).walk_csr(&[ray][..]);
    assert!(csr.errors.is_empty(), "{:?}", csr.errors);
    csr.visits_of(0)
        .iter()
        .map(|v| v.index.to_array())
        .collect()
}

/// Checks `lying` on `grid` against `off` (the same ray a hair to the side of the rule):
/// the same voxels with every kernel (the `f32` ones only where `f32_too`), the `f64`
/// kernels' visits the scalar walker's bit for bit. Returns the voxels.
fn check(grid: &SphericalGrid, lying: Ray, off: Ray, f32_too: bool, what: &str) -> Vec<[u32; 3]> {
    let want = limit_voxels(grid, off);
    let scalar = grid.walk_vec(&lying).unwrap();
    let got: Vec<[u32; 3]> = scalar.iter().map(|v| v.index.to_array()).collect();
    assert_eq!(got, want, "{what}, {:?}", grid.boundary_tie());
    for &kernel in Kernel::ALL {
        let csr = grid.batch().kernel(kernel).walk_csr(&[lying; 9][..]);
        for i in 0..9 {
            if kernel.is_double() {
                assert_eq!(csr.visits_of(i), &scalar[..], "{what}, {kernel}");
            } else if f32_too {
                let got: Vec<[u32; 3]> = csr
                    .visits_of(i)
                    .iter()
                    .map(|v| v.index.to_array())
                    .collect();
                assert_eq!(got, want, "{what}, {kernel}");
            }
        }
    }
    want
}

/// Checks a ray lying in fan boundaries under both rules against the same ray turned by
/// `-/+ HAIR` about the fan's axis (the rule's side), and that the rules differ on it.
/// `ray(angle)` is the ray turned by `angle` (0: the lying ray).
fn check_fan(
    what: &str,
    grid_of: impl Fn(BoundaryTie) -> SphericalGrid,
    ray: impl Fn(f64) -> Ray,
    f32_too: bool,
) {
    let below = check(
        &grid_of(BoundaryTie::Below),
        ray(0.0),
        ray(-HAIR),
        f32_too,
        what,
    );
    let above = check(
        &grid_of(BoundaryTie::Above),
        ray(0.0),
        ray(HAIR),
        f32_too,
        what,
    );
    assert_ne!(below, above, "{what}: the rules agree");
}

/// Checks that `near` (within the lying tolerance of a boundary) gets the voxels of
/// `exact` (lying in it) under both rules, with every `f64` kernel, bit for bit with the
/// scalar walker.
fn check_near(what: &str, grid_of: impl Fn(BoundaryTie) -> SphericalGrid, near: Ray, exact: Ray) {
    for &tie in BoundaryTie::ALL {
        let grid = grid_of(tie);
        let want = voxels(&grid, exact, Kernel::Scalar);
        let scalar = grid.walk_vec(&near).unwrap();
        for &kernel in Kernel::ALL.iter().filter(|k| k.is_double()) {
            let csr = grid.batch().kernel(kernel).walk_csr(&[near; 9][..]);
            assert_eq!(csr.visits_of(8), &scalar[..], "{what}, {tie:?}, {kernel}");
        }
        let got: Vec<[u32; 3]> = scalar.iter().map(|v| v.index.to_array()).collect();
        assert_eq!(got, want, "{what}, {tie:?}");
    }
}

/// The ray through `point` (on the turning axis) along `direction` turned by `angle` with
/// `turn`, starting 15 units before `point`: the turned line still goes through `point`
/// (to rounding far below the lying tolerance).
fn through(
    point: DVec3,
    direction: DVec3,
    turn: impl Fn(DVec3, f64) -> DVec3,
) -> impl Fn(f64) -> Ray {
    move |angle| {
        let d = turn(direction, angle);
        Ray::with_range(point - 15.0 * d, d, 0.0, 30.0)
    }
}

/// The ray from `origin` along `direction` (the turning axis), `origin` turned by `angle`.
fn parallel(
    origin: DVec3,
    direction: DVec3,
    turn: impl Fn(DVec3, f64) -> DVec3,
) -> impl Fn(f64) -> Ray {
    move |angle| Ray::with_range(turn(origin, angle), direction, 0.0, 30.0)
}

/// The seed grids of the fan cases: `polar` and `azimuthal` uniform bins over the circle.
fn seed_fans(polar: usize, azimuthal: usize) -> impl Fn(BoundaryTie) -> SphericalGrid {
    move |tie| {
        grid(
            Convention::Seed,
            Edges::uniform(0.0, TAU, polar),
            Edges::uniform(0.0, TAU, azimuthal),
            tie,
        )
    }
}

#[test]
fn seed_fans_coordinate_planes_through_the_axes() {
    // Through the centre in the plane x = 0, off both axes: polar angles 3 pi / 2 and
    // pi / 2, azimuthal ones 3 pi / 2 and pi / 2. With 8 polar and 3 azimuthal bins only
    // the polar ones are edges (6 and 2), with 3 and 4 only the azimuthal ones (3 and 1),
    // with 8 and 4 both (turned about z, then about y).
    let d = DVec3::new(0.0, 1.0, 1.0);
    let both = |v, a| about_y(about_z(v, a), a);
    check_fan(
        "polar",
        seed_fans(8, 3),
        through(DVec3::ZERO, d, about_z),
        true,
    );
    check_fan(
        "azimuthal",
        seed_fans(3, 4),
        through(DVec3::ZERO, d, about_y),
        true,
    );
    check_fan("both", seed_fans(8, 4), through(DVec3::ZERO, d, both), true);
}

#[test]
fn the_lowest_edge_opens_the_first_bin_under_both_rules() {
    // Along the x axis: the polar half-planes at pi and 0 (edges 4 and 0 of 8), the
    // azimuthal ones at pi and 0 (edges 2 and 0 of 4). Angle 0 is bin 0 under either rule;
    // pi is the bin above edge 4 (or 2), or the one below.
    let g = seed_fans(8, 4);
    let ray = Ray::with_range(DVec3::new(-15.0, 0.0, 0.0), DVec3::X, 0.0, 30.0);
    for (tie, polar, azimuthal) in [(BoundaryTie::Above, 4, 2), (BoundaryTie::Below, 3, 1)] {
        let grid = g(tie);
        let want: Vec<[u32; 3]> = [3, 2, 1, 0]
            .map(|i| [i, polar, azimuthal])
            .into_iter()
            .chain([0, 1, 2, 3].map(|i| [i, 0, 0]))
            .collect();
        for &kernel in Kernel::ALL {
            assert_eq!(voxels(&grid, ray, kernel), want, "{tie:?} {kernel}");
        }
    }
}

#[test]
fn seed_fans_an_edge_that_is_not_a_coordinate_plane() {
    // 40 polar sections: the line (1, 1, 1) through the centre lies in the half-planes at
    // 225 and 45 degrees, edges 25 and 5, which no exact sign test decides.
    let g = seed_fans(40, 4);
    check_fan(
        "225 degrees",
        &g,
        through(DVec3::ZERO, DVec3::ONE, about_z),
        false,
    );
    // The same line moved a few ulps off the axis: within the tolerance it still lies in
    // the half-planes, and gets the voxels of the line through the axis.
    let off = DVec3::new(2e-15, 0.0, 0.0);
    check_near(
        "225, ulps off",
        &g,
        through(off, DVec3::ONE, about_z)(0.0),
        through(DVec3::ZERO, DVec3::ONE, about_z)(0.0),
    );
}

#[test]
fn seed_fans_lines_parallel_to_the_axis() {
    // Parallel to the polar fan's axis (z) in its half-plane at pi: a constant polar angle.
    let ray = parallel(DVec3::new(-3.0, 0.0, -15.0), DVec3::Z, about_z);
    check_fan("parallel, at pi", seed_fans(8, 4), ray, true);
    // In the half-plane at 225 degrees of 40 sections.
    let foot = about_z(DVec3::new(3.0, 0.0, -15.0), 25.0 * TAU / 40.0);
    let ray = parallel(foot, DVec3::Z, about_z);
    check_fan("parallel, at 225 degrees", seed_fans(40, 4), ray, false);
}

#[test]
fn physics_phi_half_planes() {
    let g = |phi: Edges| {
        move |tie| {
            grid(
                Convention::Physics,
                Edges::uniform(0.0, PI, 6),
                phi.clone(),
                tie,
            )
        }
    };
    // In the plane x = 0 across the z axis: phi 3 pi / 2, then pi / 2 (edges 3 and 1 of 4).
    let on_axis = DVec3::new(0.0, 0.0, 1.5);
    let ray = through(on_axis, DVec3::Y, about_z);
    check_fan("plane x = 0", g(Edges::uniform(0.0, TAU, 4)), ray, true);
    // 225 and 45 degrees of 40 sections, through the axis and within ulps of it.
    let diagonal = DVec3::new(1.0, 1.0, 0.0);
    let forty = g(Edges::uniform(0.0, TAU, 40));
    let on_axis = DVec3::new(0.0, 0.0, 2.0);
    check_fan("225", &forty, through(on_axis, diagonal, about_z), false);
    let off = DVec3::new(0.0, 4e-15, 2.0);
    let (near, exact) = (
        through(off, diagonal, about_z)(0.0),
        through(on_axis, diagonal, about_z)(0.0),
    );
    check_near("225, ulps off", &forty, near, exact);
    // A sector [0, pi] of 4 bins: the line along x through the axis lies in its top edge
    // (pi, before the axis) and its lowest (0, after): the last bin and the first under
    // either rule.
    let sector = g(Edges::uniform(0.0, PI, 4));
    let ray = Ray::with_range(DVec3::new(-15.0, 0.0, 1.0), DVec3::X, 0.0, 30.0);
    let below = voxels(&sector(BoundaryTie::Below), ray, Kernel::Scalar);
    let above = voxels(&sector(BoundaryTie::Above), ray, Kernel::Scalar);
    assert_eq!(below, above);
    let phi: Vec<u32> = below.iter().map(|v| v[2]).collect();
    assert!(phi.starts_with(&[3]) && phi.ends_with(&[0]), "{phi:?}");
}

#[test]
fn physics_equatorial_plane() {
    // theta edges every 45 degrees: a line in z = 0 lies in edge 2 (pi / 2): bin 2 above
    // it, bin 1 below (the side of z > 0, theta < pi / 2).
    let g = |tie| {
        grid(
            Convention::Physics,
            Edges::uniform(0.0, PI, 4),
            Edges::uniform(0.0, TAU, 4),
            tie,
        )
    };
    let ray = Ray::with_range(
        DVec3::new(-15.0, 2.0, 0.0),
        DVec3::new(1.0, 0.1, 0.0),
        0.0,
        30.0,
    );
    let shifted = |dz: f64| Ray::with_range(ray.origin + DVec3::Z * dz, ray.direction, 0.0, 30.0);
    let below = check(&g(BoundaryTie::Below), ray, shifted(HAIR), true, "equator");
    let above = check(&g(BoundaryTie::Above), ray, shifted(-HAIR), true, "equator");
    assert!(below.iter().all(|v| v[1] == 1), "{below:?}");
    assert!(above.iter().all(|v| v[1] == 2), "{above:?}");
    // Through the centre in the plane: the same.
    let ray = Ray::with_range(
        DVec3::new(-15.0, 0.0, 0.0),
        DVec3::new(1.0, 0.5, 0.0),
        0.0,
        30.0,
    );
    let below = voxels(&g(BoundaryTie::Below), ray, Kernel::Scalar);
    assert!(below.iter().all(|v| v[1] == 1), "{below:?}");
}

#[test]
fn physics_cone_through_the_centre() {
    // theta edges every 30 degrees; a line through the centre at theta = 30 degrees lies in
    // cone 1 after the centre and in cone 5 (150 degrees) before it.
    let g = |tie| {
        grid(
            Convention::Physics,
            Edges::uniform(0.0, PI, 6),
            Edges::uniform(0.0, TAU, 4),
            tie,
        )
    };
    let t = PI / 6.0;
    let d = DVec3::new(t.sin(), 0.0, t.cos());
    for (what, origin) in [
        ("through the centre", -15.0 * d),
        ("within ulps of it", -15.0 * d + DVec3::new(0.0, 3e-16, 0.0)),
    ] {
        let ray = Ray::with_range(origin, d, 0.0, 30.0);
        let theta = |tie| -> Vec<u32> {
            let grid = g(tie);
            let scalar: Vec<u32> = voxels(&grid, ray, Kernel::Scalar)
                .iter()
                .map(|v| v[1])
                .collect();
            for &kernel in Kernel::ALL.iter().filter(|k| k.is_double()) {
                let csr = grid.batch().kernel(kernel).walk_csr(&[ray; 9][..]);
                assert_eq!(
                    csr.visits_of(8),
                    &grid.walk_vec(&ray).unwrap()[..],
                    "{what}, {kernel}"
                );
            }
            scalar
        };
        // Four shells in, four out (radial 0 is one visit across the centre... split by
        // the jump of theta there).
        assert_eq!(
            theta(BoundaryTie::Above),
            [5, 5, 5, 5, 1, 1, 1, 1],
            "{what}"
        );
        assert_eq!(
            theta(BoundaryTie::Below),
            [4, 4, 4, 4, 0, 0, 0, 0],
            "{what}"
        );
    }
}

#[test]
fn off_the_boundaries_the_rules_agree() {
    // Lines that cross the boundaries, and a line near a coordinate plane but not in it
    // (its side exact): the same walk under both rules, bit for bit.
    for convention in [Convention::Seed, Convention::Physics] {
        let polar = match convention {
            Convention::Seed => Edges::uniform(0.0, TAU, 8),
            Convention::Physics => Edges::uniform(0.0, PI, 4),
        };
        let g = |tie| grid(convention, polar.clone(), Edges::uniform(0.0, TAU, 4), tie);
        for ray in [
            Ray::with_range(
                DVec3::new(-13.0, -12.0, -11.0),
                DVec3::new(1.0, 1.1, 0.9),
                0.0,
                30.0,
            ),
            Ray::with_range(DVec3::new(-15.0, 1e-150, 1e-150), DVec3::X, 0.0, 30.0),
        ] {
            let (a, b) = (g(BoundaryTie::Above), g(BoundaryTie::Below));
            assert_eq!(
                a.walk_vec(&ray).unwrap(),
                b.walk_vec(&ray).unwrap(),
                "{convention:?} {ray:?}"
            );
        }
    }
}

#[test]
fn the_rules_by_name() {
    for &tie in BoundaryTie::ALL {
        assert_eq!(tie.name().parse::<BoundaryTie>(), Ok(tie));
    }
    assert_eq!(BoundaryTie::default(), BoundaryTie::Above);
    let err = "sideways".parse::<BoundaryTie>().unwrap_err();
    assert_eq!(
        err.to_string(),
        "unknown boundary tie 'sideways' (expected above or below)"
    );
}

#[test]
fn projections_follow_the_rule_with_every_kernel() {
    // An orthographic view along z of 9 x 9 pixels: the middle column's lines run in the
    // plane x = 0, parallel to the phi fans' axis, in the half-planes at pi / 2 (y > 0)
    // and 3 pi / 2 (edges 1 and 3 of 4); the middle row's in y = 0 (edges 0 and 2). A
    // field of one value per phi bin tells the rules apart there.
    use spherical_traversal::{Camera, Sum};
    let camera = Camera::orthographic(DVec3::Z).size(9, 9);
    let field: Vec<f64> = (0..4 * 3 * 4).map(|k| 1.0 + (k % 4) as f64).collect();
    let images = [BoundaryTie::Above, BoundaryTie::Below].map(|tie| {
        let grid = grid(
            Convention::Physics,
            Edges::uniform(0.0, PI, 3),
            Edges::uniform(0.0, TAU, 4),
            tie,
        );
        let scalar = grid
            .projection(camera)
            .kernel(Kernel::Scalar)
            .render(&Sum(&field[..]))
            .unwrap();
        for &kernel in Kernel::ALL {
            let image = grid
                .projection(camera)
                .kernel(kernel)
                .render(&Sum(&field[..]))
                .unwrap();
            let worst = image
                .pixels()
                .iter()
                .zip(scalar.pixels())
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            let bound = if kernel.is_double() { 1e-12 } else { 2e-5 } * 20.0;
            assert!(worst <= bound, "{tie:?} {kernel}: {worst:e}");
        }
        scalar
    });
    let [above, below] = &images;
    for row in 0..9 {
        for col in 0..9 {
            // The image's right is -x: the middle column is x = 0 (phi pi / 2 above the
            // centre row, 3 pi / 2 below it), the middle row y = 0 (phi pi right of the
            // centre, 0, the lowest edge, left of it); the centre pixel's line is the axis
            // itself (phi 0).
            let lying = (col == 4 && row != 4) || (row == 4 && col > 4);
            let differ = above.get(row, col) != below.get(row, col);
            assert_eq!(differ, lying, "pixel {row}, {col}");
        }
    }
}
