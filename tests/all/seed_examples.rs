//! The two worked examples of the seed document, through the seed-compatible function and
//! through the native API.

use spherical_traversal::walk_spherical_volume;
use std::f64::consts::TAU;
use test_support::{SEED_EXAMPLES, seed_document_grid};

#[test]
fn first_example_through_seed_function() {
    let voxels = walk_spherical_volume(
        [-13.0, -13.0, -13.0],
        [1.0, 1.0, 1.0],
        [0.0, 0.0, 0.0],
        [10.0, TAU, TAU],
        4,
        4,
        4,
        [0.0, 0.0, 0.0],
        0.0,
        30.0,
    )
    .unwrap();
    assert_eq!(voxels, SEED_EXAMPLES[0].voxels);
}

#[test]
fn second_example_through_seed_function() {
    let voxels = walk_spherical_volume(
        [-15.0, 15.0, 15.0],
        [1.0, -1.0, -1.0],
        [0.0, 0.0, 0.0],
        [10.0, TAU, TAU],
        4,
        4,
        4,
        [0.0, 0.0, 0.0],
        0.01,
        30.0,
    )
    .unwrap();
    assert_eq!(voxels, SEED_EXAMPLES[1].voxels);
}

/// Native indexing: innermost shell 0; times are the analytic shell crossings.
#[test]
fn first_example_through_native_api() {
    let grid = seed_document_grid();
    let ray = SEED_EXAMPLES[0].ray();
    let visits = grid.walk_vec(&ray).unwrap();
    let idx: Vec<[u32; 3]> = visits.iter().map(|v| v.index.to_array()).collect();
    assert_eq!(
        idx,
        [
            [3, 2, 2],
            [2, 2, 2],
            [1, 2, 2],
            [0, 2, 2],
            [0, 0, 0],
            [1, 0, 0],
            [2, 0, 0],
            [3, 0, 0]
        ]
    );
    // Closest approach at t = 13 (the centre); shell r is crossed at 13 -/+ r / sqrt(3).
    let s3 = 3f64.sqrt();
    let expected = [
        13.0 - 10.0 / s3,
        13.0 - 7.5 / s3,
        13.0 - 5.0 / s3,
        13.0 - 2.5 / s3,
        13.0,
        13.0 + 2.5 / s3,
        13.0 + 5.0 / s3,
        13.0 + 7.5 / s3,
        13.0 + 10.0 / s3,
    ];
    for (i, v) in visits.iter().enumerate() {
        approx::assert_relative_eq!(v.t_enter, expected[i], max_relative = 1e-15);
        approx::assert_relative_eq!(v.t_exit, expected[i + 1], max_relative = 1e-15);
    }
    for pair in visits.windows(2) {
        assert_eq!(pair[0].t_exit, pair[1].t_enter);
    }
}

#[test]
fn second_example_through_native_api() {
    let grid = seed_document_grid();
    let ray = SEED_EXAMPLES[1].ray();
    let visits = grid.walk_vec(&ray).unwrap();
    let seed: Vec<[u32; 3]> = visits.iter().map(|v| v.index.to_seed(4)).collect();
    assert_eq!(seed, SEED_EXAMPLES[1].voxels);
    // Through the centre at t = 15; total chord 20 / sqrt(3).
    let chord: f64 = visits.last().unwrap().t_exit - visits[0].t_enter;
    approx::assert_relative_eq!(chord, 20.0 / 3f64.sqrt(), max_relative = 4.0 * f64::EPSILON);
    assert_eq!(visits[4].t_enter, 15.0);
}
