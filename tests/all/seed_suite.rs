//! The seed's own test suite, ported: the 39 cases of `cpp/cython/tests/
//! test_walk_spherical_volume.py` in the seed's repository
//! (github.com/spherical-volume-rendering/svr-algorithm, commit 284094e; each case names
//! its test and the line it starts on), their inputs and expected voxel lists run through
//! our seed-compatible function. 38 give the seed's lists; one is a defect of the seed and
//! asserts our answer (SPEC section 4).

use spherical_traversal::walk_spherical_volume;
use std::f64::consts::{PI, TAU};

/// What a case expects of the walk.
enum Expect {
    /// The seed indices, as the suite lists them: radial, polar, azimuthal.
    Voxels(&'static [u32], &'static [u32], &'static [u32]),
    /// No voxel.
    Miss,
    /// The walk never steps to radial voxel 0 (outside the sphere, in seed numbering).
    NoRadialZero,
}

/// One case: the suite's inputs (`min_bound` is `[0, 0, 0]` in all of them).
struct Case {
    name: &'static str,
    line: u32,
    origin: [f64; 3],
    direction: [f64; 3],
    center: [f64; 3],
    max_bound: [f64; 3],
    sections: [usize; 3],
    times: [f64; 2],
    expect: Expect,
}

/// The case where the seed is wrong: the ray starts at `t_begin = 5` at (2, -1, 0), on the
/// azimuthal edge at angle 0 (the plane z = 0), and moves into z < 0, the last azimuthal
/// bin (3). The seed keeps bin 0 for the whole walk; the voxel of an interval is that of
/// its interior points (SPEC section 2), so ours is 3 throughout.
const DEFECT: &str = "ray_begins_within_sphere_and_begin_time_is_not_zero";

/// Our azimuthal voxels in [`DEFECT`].
const DEFECT_AZIMUTHAL: [u32; 4] = [3, 3, 3, 3];

const CASES: &[Case] = &[
    Case {
        name: "ray_does_not_enter_sphere",
        line: 26,
        origin: [3.0, 3.0, 3.0],
        direction: [-2.0, -1.3, 1.0],
        center: [15.0, 15.0, 15.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 8, 4],
        times: [0.0, 15.0],
        expect: Expect::Miss,
    },
    Case {
        name: "ray_does_not_enter_sphere_tangential_hit",
        line: 43,
        origin: [-10.0, -10.0, 0.0],
        direction: [0.0, 1.0, 0.0],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 8, 4],
        times: [0.0, 15.0],
        expect: Expect::Miss,
    },
    Case {
        name: "sphere_center_at_origin",
        line: 61,
        origin: [-13.0, -13.0, -13.0],
        direction: [1.0, 1.0, 1.0],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 4, 4],
        times: [0.0, 30.0],
        expect: Expect::Voxels(
            &[1, 2, 3, 4, 4, 3, 2, 1],
            &[2, 2, 2, 2, 0, 0, 0, 0],
            &[2, 2, 2, 2, 0, 0, 0, 0],
        ),
    },
    Case {
        name: "sphere_center_not_at_origin",
        line: 81,
        origin: [-11.0, -11.0, -11.0],
        direction: [1.0, 1.0, 1.0],
        center: [2.0, 2.0, 2.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 4, 4],
        times: [0.0, 30.0],
        expect: Expect::Voxels(
            &[1, 2, 3, 4, 4, 3, 2, 1],
            &[2, 2, 2, 2, 0, 0, 0, 0],
            &[2, 2, 2, 2, 0, 0, 0, 0],
        ),
    },
    Case {
        name: "ray_begins_within_sphere",
        line: 101,
        origin: [-3.0, 4.0, 5.0],
        direction: [1.0, -1.0, -1.0],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 4, 4],
        times: [0.0, 30.0],
        expect: Expect::Voxels(
            &[2, 3, 4, 4, 4, 4, 3, 2, 1],
            &[1, 1, 1, 0, 3, 3, 3, 3, 3],
            &[1, 1, 1, 0, 0, 3, 3, 3, 3],
        ),
    },
    Case {
        name: "ray_begins_within_sphere_and_begin_time_is_not_zero",
        line: 121,
        origin: [-3.0, 4.0, 5.0],
        direction: [1.0, -1.0, -1.0],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 4, 4],
        times: [5.0, 30.0],
        expect: Expect::Voxels(&[4, 3, 2, 1], &[3, 3, 3, 3], &[0, 0, 0, 0]),
    },
    Case {
        name: "ray_ends_within_sphere",
        line: 141,
        origin: [13.0, -15.0, 16.0],
        direction: [-1.5, 1.2, -1.5],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 4, 4],
        times: [0.0, 10.0],
        expect: Expect::Voxels(&[1, 2, 2, 3], &[3, 3, 2, 2], &[0, 0, 1, 1]),
    },
    Case {
        name: "ray_begins_and_ends_within_sphere",
        line: 161,
        origin: [-3.0, 4.0, 5.0],
        direction: [1.0, -1.0, -1.0],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 4, 4],
        times: [0.0, 5.0],
        expect: Expect::Voxels(&[2, 3, 4, 4, 4], &[1, 1, 1, 0, 3], &[1, 1, 1, 0, 0]),
    },
    Case {
        name: "ray_begins_and_ends_within_sphere_not_centered_at_origin",
        line: 181,
        origin: [-1.0, 7.0, 7.0],
        direction: [1.0, -1.0, -1.0],
        center: [2.0, 3.0, 2.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 4, 4],
        times: [0.0, 5.0],
        expect: Expect::Voxels(&[2, 3, 4, 4, 4], &[1, 1, 1, 0, 3], &[1, 1, 1, 0, 0]),
    },
    Case {
        name: "ray_slight_offset_in_XY_plane",
        line: 201,
        origin: [-13.0, -13.0, -13.0],
        direction: [1.0, 1.5, 1.0],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 4, 4],
        times: [0.0, 30.0],
        expect: Expect::Voxels(
            &[1, 2, 2, 3, 2, 2, 1],
            &[2, 2, 1, 1, 1, 0, 0],
            &[2, 2, 2, 2, 2, 0, 0],
        ),
    },
    Case {
        name: "ray_direction_travels_along_X_axis",
        line: 222,
        origin: [-15.0, 0.0, 0.0],
        direction: [1.0, 0.0, 0.0],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 8, 4],
        times: [0.0, 30.0],
        expect: Expect::Voxels(
            &[1, 2, 3, 4, 4, 3, 2, 1],
            &[3, 3, 3, 3, 0, 0, 0, 0],
            &[1, 1, 1, 1, 0, 0, 0, 0],
        ),
    },
    Case {
        name: "ray_direction_travels_along_Y_axis",
        line: 242,
        origin: [0.0, -15.0, 0.0],
        direction: [0.0, 1.0, 0.0],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 8, 4],
        times: [0.0, 30.0],
        expect: Expect::Voxels(
            &[1, 2, 3, 4, 4, 3, 2, 1],
            &[5, 5, 5, 5, 1, 1, 1, 1],
            &[0, 0, 0, 0, 0, 0, 0, 0],
        ),
    },
    Case {
        name: "ray_direction_travels_along_Z_axis",
        line: 262,
        origin: [0.0, 0.0, -15.0],
        direction: [0.0, 0.0, 1.0],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 8, 4],
        times: [0.0, 30.0],
        expect: Expect::Voxels(
            &[1, 2, 3, 4, 4, 3, 2, 1],
            &[0, 0, 0, 0, 0, 0, 0, 0],
            &[2, 2, 2, 2, 0, 0, 0, 0],
        ),
    },
    Case {
        name: "ray_parallel_to_XY_plane",
        line: 282,
        origin: [-15.0, -15.0, 0.0],
        direction: [1.0, 1.0, 0.0],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 4, 4],
        times: [0.0, 30.0],
        expect: Expect::Voxels(
            &[1, 2, 3, 4, 4, 3, 2, 1],
            &[2, 2, 2, 2, 0, 0, 0, 0],
            &[1, 1, 1, 1, 0, 0, 0, 0],
        ),
    },
    Case {
        name: "ray_parallel_to_XZ_plane",
        line: 302,
        origin: [-15.0, 0.0, -15.0],
        direction: [1.0, 0.0, 1.0],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 4, 4],
        times: [0.0, 30.0],
        expect: Expect::Voxels(
            &[1, 2, 3, 4, 4, 3, 2, 1],
            &[1, 1, 1, 1, 0, 0, 0, 0],
            &[2, 2, 2, 2, 0, 0, 0, 0],
        ),
    },
    Case {
        name: "ray_parallel_to_YZ_plane",
        line: 322,
        origin: [0.0, -15.0, -15.0],
        direction: [0.0, 1.0, 1.0],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 4, 4],
        times: [0.0, 30.0],
        expect: Expect::Voxels(
            &[1, 2, 3, 4, 4, 3, 2, 1],
            &[2, 2, 2, 2, 0, 0, 0, 0],
            &[2, 2, 2, 2, 0, 0, 0, 0],
        ),
    },
    Case {
        name: "ray_dir_neg_Y_positive_XZ",
        line: 342,
        origin: [-13.0, 17.0, -15.0],
        direction: [1.0, -1.2, 1.3],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 4, 4],
        times: [0.0, 30.0],
        expect: Expect::Voxels(
            &[1, 2, 3, 3, 4, 4, 3, 3, 2, 1],
            &[1, 1, 1, 1, 1, 0, 0, 3, 3, 3],
            &[2, 2, 2, 1, 1, 0, 0, 0, 0, 0],
        ),
    },
    Case {
        name: "ray_dir_neg_Z_positive_XY",
        line: 362,
        origin: [-13.0, -12.0, 15.3],
        direction: [1.4, 2.0, -1.3],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 4, 4],
        times: [0.0, 30.0],
        expect: Expect::Voxels(&[1, 1, 2, 2, 1], &[2, 1, 1, 0, 0], &[1, 1, 1, 0, 0]),
    },
    Case {
        name: "ray_dir_neg_X_positive_YZ",
        line: 382,
        origin: [13.0, -15.0, -15.0],
        direction: [-1.0, 1.0, 1.0],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 4, 4],
        times: [0.0, 30.0],
        expect: Expect::Voxels(
            &[1, 2, 3, 3, 4, 4, 3, 2, 1],
            &[3, 3, 3, 2, 2, 1, 1, 1, 1],
            &[3, 3, 3, 2, 2, 1, 1, 1, 1],
        ),
    },
    Case {
        name: "ray_dir_neg_XYZ",
        line: 402,
        origin: [15.0, 12.0, 15.0],
        direction: [-1.4, -2.0, -1.3],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 4, 4],
        times: [0.0, 30.0],
        expect: Expect::Voxels(&[1, 1, 2, 1, 1], &[0, 3, 3, 3, 2], &[0, 0, 0, 0, 1]),
    },
    Case {
        name: "odd_number_angular_sections",
        line: 422,
        origin: [-15.0, -15.0, -15.0],
        direction: [1.0, 1.0, 1.3],
        center: [0.0, 0.0, 0.0],
        max_bound: [9.0, TAU, TAU],
        sections: [4, 3, 4],
        times: [0.0, 30.0],
        expect: Expect::Voxels(
            &[1, 2, 2, 3, 2, 1],
            &[1, 1, 1, 1, 0, 0],
            &[2, 2, 1, 1, 0, 0],
        ),
    },
    Case {
        name: "odd_number_azimuthal_sections",
        line: 442,
        origin: [-15.0, -15.0, -15.0],
        direction: [1.0, 1.0, 1.0],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 4, 3],
        times: [0.0, 30.0],
        expect: Expect::Voxels(
            &[1, 2, 3, 4, 4, 3, 2, 1],
            &[2, 2, 2, 2, 0, 0, 0, 0],
            &[1, 1, 1, 1, 0, 0, 0, 0],
        ),
    },
    Case {
        name: "large_number_of_radial_sections",
        line: 462,
        origin: [-15.0, -15.0, -15.0],
        direction: [1.0, 1.0, 1.0],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, TAU],
        sections: [40, 4, 4],
        times: [0.0, 30.0],
        expect: Expect::Voxels(
            &[
                1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23,
                24, 25, 26, 27, 28, 29, 30, 31, 32, 33, 34, 35, 36, 37, 38, 39, 40, 40, 39, 38, 37,
                36, 35, 34, 33, 32, 31, 30, 29, 28, 27, 26, 25, 24, 23, 22, 21, 20, 19, 18, 17, 16,
                15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1,
            ],
            &[
                2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2,
                2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
                0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
            ],
            &[
                2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2,
                2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
                0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
            ],
        ),
    },
    Case {
        name: "large_number_of_angular_sections",
        line: 492,
        origin: [-15.0, -15.0, -15.0],
        direction: [1.0, 1.0, 1.0],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 40, 4],
        times: [0.0, 30.0],
        expect: Expect::Voxels(
            &[1, 2, 3, 4, 4, 3, 2, 1],
            &[24, 24, 24, 24, 4, 4, 4, 4],
            &[2, 2, 2, 2, 0, 0, 0, 0],
        ),
    },
    Case {
        name: "large_number_of_azimuthal_sections",
        line: 512,
        origin: [-15.0, -15.0, -15.0],
        direction: [1.0, 1.0, 1.0],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 4, 40],
        times: [0.0, 30.0],
        expect: Expect::Voxels(
            &[1, 2, 3, 4, 4, 3, 2, 1],
            &[2, 2, 2, 2, 0, 0, 0, 0],
            &[24, 24, 24, 24, 4, 4, 4, 4],
        ),
    },
    Case {
        name: "time_begins_is_not_zero",
        line: 532,
        origin: [-15.0, 15.0, 15.0],
        direction: [1.0, -1.0, -1.0],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 4, 4],
        times: [0.01, 50.0],
        expect: Expect::Voxels(
            &[1, 2, 3, 4, 4, 3, 2, 1],
            &[1, 1, 1, 1, 3, 3, 3, 3],
            &[1, 1, 1, 1, 3, 3, 3, 3],
        ),
    },
    Case {
        name: "ray_begins_in_outermost_radius_and_ends_within_sphere",
        line: 552,
        origin: [-4.0, -4.0, -6.0],
        direction: [1.3, 1.0, 1.0],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 4, 4],
        times: [0.0, 4.3],
        expect: Expect::Voxels(
            &[1, 2, 3, 3, 4, 4],
            &[2, 2, 2, 3, 3, 0],
            &[2, 2, 2, 3, 3, 3],
        ),
    },
    Case {
        name: "ray_begins_at_sphere_origin",
        line: 572,
        origin: [0.0, 0.0, 0.0],
        direction: [-1.5, 1.2, -1.5],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 4, 4],
        times: [0.0, 30.0],
        expect: Expect::Voxels(&[4, 3, 2, 1], &[1, 1, 1, 1], &[2, 2, 2, 2]),
    },
    Case {
        name: "ray_begins_past_sphere_origin_one",
        line: 592,
        origin: [-3.0, 2.4, -3.0],
        direction: [-1.5, 1.2, -1.5],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 4, 4],
        times: [0.0, 30.0],
        expect: Expect::Voxels(&[3, 2, 1], &[1, 1, 1], &[2, 2, 2]),
    },
    Case {
        name: "ray_begins_past_sphere_origin_two",
        line: 612,
        origin: [-4.5, 3.6, -4.5],
        direction: [-1.5, 1.2, -1.5],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 4, 4],
        times: [0.0, 30.0],
        expect: Expect::Voxels(&[2, 1], &[1, 1], &[2, 2]),
    },
    Case {
        name: "ray_begins_past_sphere_origin_three",
        line: 632,
        origin: [-6.0, 4.8, -6.0],
        direction: [-1.5, 1.2, -1.5],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 4, 4],
        times: [0.0, 30.0],
        expect: Expect::Voxels(&[1], &[1], &[2]),
    },
    Case {
        name: "ray_begins_past_sphere_origin_four",
        line: 652,
        origin: [-7.5, 6.0, -7.5],
        direction: [-1.5, 1.2, -1.5],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 4, 4],
        times: [0.0, 30.0],
        expect: Expect::Voxels(&[], &[], &[]),
    },
    Case {
        name: "ray_tangential_hit",
        line: 673,
        origin: [-5.0, 0.0, 10.0],
        direction: [0.0, 0.0, -1.0],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 4, 4],
        times: [0.0, 30.0],
        expect: Expect::Voxels(&[1, 2, 2, 1], &[1, 1, 1, 1], &[1, 1, 2, 2]),
    },
    Case {
        name: "ray_tangential_hit_two",
        line: 693,
        origin: [-2.5, 0.0, 10.0],
        direction: [0.0, 0.0, -1.0],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 4, 4],
        times: [0.0, 30.0],
        expect: Expect::Voxels(
            &[1, 2, 3, 3, 2, 1],
            &[1, 1, 1, 1, 1, 1],
            &[1, 1, 1, 2, 2, 2],
        ),
    },
    Case {
        name: "tangential_hit_no_double_intersection_with_same_voxel",
        line: 713,
        origin: [-2.5, 0.0, 10.0],
        direction: [0.0, 0.0, -1.0],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 1, 1],
        times: [0.0, 30.0],
        expect: Expect::Voxels(&[1, 2, 3, 2, 1], &[0, 0, 0, 0, 0], &[0, 0, 0, 0, 0]),
    },
    Case {
        name: "nearly_tangential_hit",
        line: 733,
        origin: [-5.01, 0.0, 10.0],
        direction: [0.0, 0.0, -1.0],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, TAU],
        sections: [4, 4, 4],
        times: [0.0, 30.0],
        expect: Expect::Voxels(&[1, 2, 2, 1], &[1, 1, 1, 1], &[1, 1, 2, 2]),
    },
    Case {
        name: "upper_hemisphere_hit",
        line: 753,
        origin: [-11.0, 2.0, 1.0],
        direction: [1.0, 0.0, 0.0],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, PI],
        sections: [4, 8, 4],
        times: [0.0, 35.0],
        expect: Expect::Voxels(
            &[1, 2, 3, 3, 4, 4, 4, 4, 3, 3, 2, 1],
            &[3, 3, 3, 2, 2, 2, 1, 1, 1, 0, 0, 0],
            &[3, 3, 3, 3, 3, 2, 1, 0, 0, 0, 0, 0],
        ),
    },
    Case {
        name: "upper_hemisphere_miss",
        line: 773,
        origin: [-5.0, -5.0, -5.0],
        direction: [1.0, 0.0, 0.0],
        center: [0.0, 0.0, 0.0],
        max_bound: [10.0, TAU, PI],
        sections: [4, 8, 4],
        times: [0.0, 35.0],
        expect: Expect::Miss,
    },
    Case {
        name: "avoid_ray_stepping_to_radial_voxel_zero",
        line: 790,
        origin: [-984.375, 250.0, -10001.0],
        direction: [0.0, 0.0, 1.0],
        center: [0.0, 0.0, 0.0],
        max_bound: [10000.0, TAU, PI],
        sections: [128, 128, 128],
        times: [0.0, 30000.0],
        expect: Expect::NoRadialZero,
    },
];

#[test]
fn the_seed_suites_cases() {
    assert_eq!(CASES.len(), 39);
    for case in CASES {
        let what = format!("test_{} (line {})", case.name, case.line);
        let voxels = walk_spherical_volume(
            case.origin,
            case.direction,
            [0.0; 3],
            case.max_bound,
            case.sections[0],
            case.sections[1],
            case.sections[2],
            case.center,
            case.times[0],
            case.times[1],
        )
        .unwrap_or_else(|e| panic!("{what}: {e}"));
        let column = |k: usize| voxels.iter().map(|v| v[k]).collect::<Vec<u32>>();
        match case.expect {
            Expect::Voxels(radial, polar, azimuthal) => {
                assert_eq!(column(0), radial, "{what}: radial");
                assert_eq!(column(1), polar, "{what}: polar");
                if case.name == DEFECT {
                    assert_eq!(azimuthal, [0, 0, 0, 0], "{what}: the seed's list");
                    assert_eq!(column(2), DEFECT_AZIMUTHAL, "{what}: azimuthal");
                } else {
                    assert_eq!(column(2), azimuthal, "{what}: azimuthal");
                }
            }
            Expect::Miss => assert!(voxels.is_empty(), "{what}: {voxels:?}"),
            Expect::NoRadialZero => {
                // The suite checks the entry at index 2 (`voxels[voxels[0].size - 1]`);
                // none is 0 here, and the walk crosses the sphere.
                assert!(voxels.len() > 100, "{what}: {} voxels", voxels.len());
                assert!(voxels.iter().all(|v| (1..=128).contains(&v[0])), "{what}");
            }
        }
    }
}
