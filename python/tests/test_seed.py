"""The seed document's function: its two worked examples exactly, and its errors."""

import numpy as np
import pytest

import spherical_traversal as st

BOUNDS = (np.array([0.0, 0.0, 0.0]), np.array([10.0, 2 * np.pi, 2 * np.pi]))
CENTER = np.array([0.0, 0.0, 0.0])


def seed_walk(origin, direction, t_begin, t_end, **kw):
    return st.walk_spherical_volume(
        np.array(origin), np.array(direction), *BOUNDS, 4, 4, 4, CENTER, t_begin, t_end, **kw
    )


def test_first_example():
    voxels = seed_walk([-13.0, -13.0, -13.0], [1.0, 1.0, 1.0], 0.0, 30.0)
    assert voxels.dtype == np.int64
    assert voxels.tolist() == [
        [1, 2, 2], [2, 2, 2], [3, 2, 2], [4, 2, 2],
        [4, 0, 0], [3, 0, 0], [2, 0, 0], [1, 0, 0],
    ]


def test_second_example():
    voxels = seed_walk([-15.0, 15.0, 15.0], [1.0, -1.0, -1.0], 0.01, 30.0)
    assert voxels.tolist() == [
        [1, 1, 1], [2, 1, 1], [3, 1, 1], [4, 1, 1],
        [4, 3, 3], [3, 3, 3], [2, 3, 3], [1, 3, 3],
    ]


def test_times_are_the_shells_crossings():
    voxels, t_enter, t_exit = seed_walk(
        [-15.0, 15.0, 15.0], [1.0, -1.0, -1.0], 0.01, 30.0, return_times=True
    )
    assert len(voxels) == len(t_enter) == len(t_exit) == 8
    assert np.array_equal(t_exit[:-1], t_enter[1:])
    # The ray passes the centre at t = 15 and crosses the shells of radius 10, 7.5, 5,
    # 2.5 at 15 -+ r / sqrt(3).
    radii = np.array([10.0, 7.5, 5.0, 2.5])
    crossings = np.concatenate([15 - radii / np.sqrt(3), [15.0], 15 + radii[::-1] / np.sqrt(3)])
    assert np.allclose(np.concatenate([t_enter, t_exit[-1:]]), crossings, rtol=1e-15)
    assert t_enter[4] == 15.0


def test_lists_are_accepted_as_vectors():
    voxels = st.walk_spherical_volume(
        [-13, -13, -13], [1, 1, 1], [0, 0, 0], [10, 2 * np.pi, 2 * np.pi],
        4, 4, 4, [0, 0, 0], 0.0, 30.0,
    )
    assert len(voxels) == 8


def test_a_miss_is_an_empty_array():
    voxels = seed_walk([-13.0, 13.0, -13.0], [1.0, 0.0, 0.0], 0.0, 30.0)
    assert voxels.shape == (0, 3)


@pytest.mark.parametrize(
    "origin, direction, t_begin, t_end, message",
    [
        ([np.nan, 0, 0], [1, 0, 0], 0.0, 1.0, "origin"),
        ([0, 0, 0], [np.inf, 0, 0], 0.0, 1.0, "direction"),
        ([0, 0, 0], [0, 0, 0], 0.0, 1.0, "zero"),
        ([0, 0, 0], [1, 0, 0], 2.0, 1.0, "t_end"),
        ([0, 0, 0], [1, 0, 0], np.nan, 1.0, "t_begin"),
    ],
)
def test_bad_rays_raise_value_error(origin, direction, t_begin, t_end, message):
    with pytest.raises(ValueError, match=message):
        seed_walk(origin, direction, t_begin, t_end)


@pytest.mark.parametrize(
    "lo, hi, n, message",
    [
        ([0, 0, 0], [10, 2 * np.pi, 2 * np.pi], 0, "at least one bin"),
        ([5, 0, 0], [1, 2 * np.pi, 2 * np.pi], 4, "increasing"),
        ([-1, 0, 0], [10, 2 * np.pi, 2 * np.pi], 4, "negative"),
        ([0, 0, 0], [10, 7.0, 2 * np.pi], 4, "polar"),
        ([0, 0, 0], [np.nan, 2 * np.pi, 2 * np.pi], 4, "finite"),
    ],
)
def test_bad_grids_raise_value_error(lo, hi, n, message):
    with pytest.raises(ValueError, match=message):
        st.walk_spherical_volume([-13.0] * 3, [1.0] * 3, lo, hi, n, 4, 4, [0, 0, 0], 0.0, 30.0)


def test_vectors_need_three_elements():
    with pytest.raises(ValueError, match="ray_origin must have 3 elements"):
        seed_walk([0.0, 0.0], [1.0, 0.0, 0.0], 0.0, 1.0)
