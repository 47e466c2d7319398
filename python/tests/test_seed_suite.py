"""The seed's own test suite, ported: the 39 cases of ``cpp/cython/tests/
test_walk_spherical_volume.py`` in the seed's repository
(github.com/spherical-volume-rendering/svr-algorithm, commit 284094e; each case names its
test and the line it starts on), their inputs and expected voxel lists run through
``walk_spherical_volume``. 38 give the seed's lists; one is a defect of the seed and
asserts our answer (docs/SPEC.md section 4)."""

from typing import NamedTuple, Optional, Tuple, Union

import numpy as np
import pytest

import spherical_traversal as st


class Case(NamedTuple):
    name: str
    line: int
    origin: Tuple[float, float, float]
    direction: Tuple[float, float, float]
    center: Tuple[float, float, float]
    max_bound: Tuple[float, float, float]
    sections: Tuple[int, int, int]
    times: Tuple[float, float]
    # (radial, polar, azimuthal) seed indices as the suite lists them; None for no voxel;
    # "no radial zero" for the walk that must never step to radial voxel 0.
    expect: Union[None, str, Tuple[list, list, list]]


CASES = [
    Case("ray_does_not_enter_sphere", 26, (3.0, 3.0, 3.0), (-2.0, -1.3, 1.0), (15.0, 15.0, 15.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 8, 4), (0.0, 15.0),
         None),
    Case("ray_does_not_enter_sphere_tangential_hit", 43, (-10.0, -10.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 8, 4), (0.0, 15.0),
         None),
    Case("sphere_center_at_origin", 61, (-13.0, -13.0, -13.0), (1.0, 1.0, 1.0), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 4, 4), (0.0, 30.0),
         ([1, 2, 3, 4, 4, 3, 2, 1], [2, 2, 2, 2, 0, 0, 0, 0], [2, 2, 2, 2, 0, 0, 0, 0])),
    Case("sphere_center_not_at_origin", 81, (-11.0, -11.0, -11.0), (1.0, 1.0, 1.0), (2.0, 2.0, 2.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 4, 4), (0.0, 30.0),
         ([1, 2, 3, 4, 4, 3, 2, 1], [2, 2, 2, 2, 0, 0, 0, 0], [2, 2, 2, 2, 0, 0, 0, 0])),
    Case("ray_begins_within_sphere", 101, (-3.0, 4.0, 5.0), (1.0, -1.0, -1.0), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 4, 4), (0.0, 30.0),
         ([2, 3, 4, 4, 4, 4, 3, 2, 1], [1, 1, 1, 0, 3, 3, 3, 3, 3], [1, 1, 1, 0, 0, 3, 3, 3, 3])),
    Case("ray_begins_within_sphere_and_begin_time_is_not_zero", 121, (-3.0, 4.0, 5.0), (1.0, -1.0, -1.0), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 4, 4), (5.0, 30.0),
         ([4, 3, 2, 1], [3, 3, 3, 3], [0, 0, 0, 0])),
    Case("ray_ends_within_sphere", 141, (13.0, -15.0, 16.0), (-1.5, 1.2, -1.5), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 4, 4), (0.0, 10.0),
         ([1, 2, 2, 3], [3, 3, 2, 2], [0, 0, 1, 1])),
    Case("ray_begins_and_ends_within_sphere", 161, (-3.0, 4.0, 5.0), (1.0, -1.0, -1.0), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 4, 4), (0.0, 5.0),
         ([2, 3, 4, 4, 4], [1, 1, 1, 0, 3], [1, 1, 1, 0, 0])),
    Case("ray_begins_and_ends_within_sphere_not_centered_at_origin", 181, (-1.0, 7.0, 7.0), (1.0, -1.0, -1.0), (2.0, 3.0, 2.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 4, 4), (0.0, 5.0),
         ([2, 3, 4, 4, 4], [1, 1, 1, 0, 3], [1, 1, 1, 0, 0])),
    Case("ray_slight_offset_in_XY_plane", 201, (-13.0, -13.0, -13.0), (1.0, 1.5, 1.0), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 4, 4), (0.0, 30.0),
         ([1, 2, 2, 3, 2, 2, 1], [2, 2, 1, 1, 1, 0, 0], [2, 2, 2, 2, 2, 0, 0])),
    Case("ray_direction_travels_along_X_axis", 222, (-15.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 8, 4), (0.0, 30.0),
         ([1, 2, 3, 4, 4, 3, 2, 1], [3, 3, 3, 3, 0, 0, 0, 0], [1, 1, 1, 1, 0, 0, 0, 0])),
    Case("ray_direction_travels_along_Y_axis", 242, (0.0, -15.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 8, 4), (0.0, 30.0),
         ([1, 2, 3, 4, 4, 3, 2, 1], [5, 5, 5, 5, 1, 1, 1, 1], [0, 0, 0, 0, 0, 0, 0, 0])),
    Case("ray_direction_travels_along_Z_axis", 262, (0.0, 0.0, -15.0), (0.0, 0.0, 1.0), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 8, 4), (0.0, 30.0),
         ([1, 2, 3, 4, 4, 3, 2, 1], [0, 0, 0, 0, 0, 0, 0, 0], [2, 2, 2, 2, 0, 0, 0, 0])),
    Case("ray_parallel_to_XY_plane", 282, (-15.0, -15.0, 0.0), (1.0, 1.0, 0.0), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 4, 4), (0.0, 30.0),
         ([1, 2, 3, 4, 4, 3, 2, 1], [2, 2, 2, 2, 0, 0, 0, 0], [1, 1, 1, 1, 0, 0, 0, 0])),
    Case("ray_parallel_to_XZ_plane", 302, (-15.0, 0.0, -15.0), (1.0, 0.0, 1.0), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 4, 4), (0.0, 30.0),
         ([1, 2, 3, 4, 4, 3, 2, 1], [1, 1, 1, 1, 0, 0, 0, 0], [2, 2, 2, 2, 0, 0, 0, 0])),
    Case("ray_parallel_to_YZ_plane", 322, (0.0, -15.0, -15.0), (0.0, 1.0, 1.0), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 4, 4), (0.0, 30.0),
         ([1, 2, 3, 4, 4, 3, 2, 1], [2, 2, 2, 2, 0, 0, 0, 0], [2, 2, 2, 2, 0, 0, 0, 0])),
    Case("ray_dir_neg_Y_positive_XZ", 342, (-13.0, 17.0, -15.0), (1.0, -1.2, 1.3), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 4, 4), (0.0, 30.0),
         ([1, 2, 3, 3, 4, 4, 3, 3, 2, 1], [1, 1, 1, 1, 1, 0, 0, 3, 3, 3], [2, 2, 2, 1, 1, 0, 0, 0, 0, 0])),
    Case("ray_dir_neg_Z_positive_XY", 362, (-13.0, -12.0, 15.3), (1.4, 2.0, -1.3), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 4, 4), (0.0, 30.0),
         ([1, 1, 2, 2, 1], [2, 1, 1, 0, 0], [1, 1, 1, 0, 0])),
    Case("ray_dir_neg_X_positive_YZ", 382, (13.0, -15.0, -15.0), (-1.0, 1.0, 1.0), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 4, 4), (0.0, 30.0),
         ([1, 2, 3, 3, 4, 4, 3, 2, 1], [3, 3, 3, 2, 2, 1, 1, 1, 1], [3, 3, 3, 2, 2, 1, 1, 1, 1])),
    Case("ray_dir_neg_XYZ", 402, (15.0, 12.0, 15.0), (-1.4, -2.0, -1.3), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 4, 4), (0.0, 30.0),
         ([1, 1, 2, 1, 1], [0, 3, 3, 3, 2], [0, 0, 0, 0, 1])),
    Case("odd_number_angular_sections", 422, (-15.0, -15.0, -15.0), (1.0, 1.0, 1.3), (0.0, 0.0, 0.0),
         (9.0, 2 * np.pi, 2 * np.pi), (4, 3, 4), (0.0, 30.0),
         ([1, 2, 2, 3, 2, 1], [1, 1, 1, 1, 0, 0], [2, 2, 1, 1, 0, 0])),
    Case("odd_number_azimuthal_sections", 442, (-15.0, -15.0, -15.0), (1.0, 1.0, 1.0), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 4, 3), (0.0, 30.0),
         ([1, 2, 3, 4, 4, 3, 2, 1], [2, 2, 2, 2, 0, 0, 0, 0], [1, 1, 1, 1, 0, 0, 0, 0])),
    Case("large_number_of_radial_sections", 462, (-15.0, -15.0, -15.0), (1.0, 1.0, 1.0), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, 2 * np.pi), (40, 4, 4), (0.0, 30.0),
         ([1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32, 33, 34, 35, 36, 37, 38, 39, 40, 40, 39, 38, 37, 36, 35, 34, 33, 32, 31, 30, 29, 28, 27, 26, 25, 24, 23, 22, 21, 20, 19, 18, 17, 16, 15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1], [2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0], [2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0])),
    Case("large_number_of_angular_sections", 492, (-15.0, -15.0, -15.0), (1.0, 1.0, 1.0), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 40, 4), (0.0, 30.0),
         ([1, 2, 3, 4, 4, 3, 2, 1], [24, 24, 24, 24, 4, 4, 4, 4], [2, 2, 2, 2, 0, 0, 0, 0])),
    Case("large_number_of_azimuthal_sections", 512, (-15.0, -15.0, -15.0), (1.0, 1.0, 1.0), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 4, 40), (0.0, 30.0),
         ([1, 2, 3, 4, 4, 3, 2, 1], [2, 2, 2, 2, 0, 0, 0, 0], [24, 24, 24, 24, 4, 4, 4, 4])),
    Case("time_begins_is_not_zero", 532, (-15.0, 15.0, 15.0), (1.0, -1.0, -1.0), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 4, 4), (0.01, 50.0),
         ([1, 2, 3, 4, 4, 3, 2, 1], [1, 1, 1, 1, 3, 3, 3, 3], [1, 1, 1, 1, 3, 3, 3, 3])),
    Case("ray_begins_in_outermost_radius_and_ends_within_sphere", 552, (-4.0, -4.0, -6.0), (1.3, 1.0, 1.0), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 4, 4), (0.0, 4.3),
         ([1, 2, 3, 3, 4, 4], [2, 2, 2, 3, 3, 0], [2, 2, 2, 3, 3, 3])),
    Case("ray_begins_at_sphere_origin", 572, (0.0, 0.0, 0.0), (-1.5, 1.2, -1.5), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 4, 4), (0.0, 30.0),
         ([4, 3, 2, 1], [1, 1, 1, 1], [2, 2, 2, 2])),
    Case("ray_begins_past_sphere_origin_one", 592, (-3.0, 2.4, -3.0), (-1.5, 1.2, -1.5), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 4, 4), (0.0, 30.0),
         ([3, 2, 1], [1, 1, 1], [2, 2, 2])),
    Case("ray_begins_past_sphere_origin_two", 612, (-4.5, 3.6, -4.5), (-1.5, 1.2, -1.5), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 4, 4), (0.0, 30.0),
         ([2, 1], [1, 1], [2, 2])),
    Case("ray_begins_past_sphere_origin_three", 632, (-6.0, 4.8, -6.0), (-1.5, 1.2, -1.5), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 4, 4), (0.0, 30.0),
         ([1], [1], [2])),
    Case("ray_begins_past_sphere_origin_four", 652, (-7.5, 6.0, -7.5), (-1.5, 1.2, -1.5), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 4, 4), (0.0, 30.0),
         ([], [], [])),
    Case("ray_tangential_hit", 673, (-5.0, 0.0, 10.0), (0.0, 0.0, -1.0), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 4, 4), (0.0, 30.0),
         ([1, 2, 2, 1], [1, 1, 1, 1], [1, 1, 2, 2])),
    Case("ray_tangential_hit_two", 693, (-2.5, 0.0, 10.0), (0.0, 0.0, -1.0), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 4, 4), (0.0, 30.0),
         ([1, 2, 3, 3, 2, 1], [1, 1, 1, 1, 1, 1], [1, 1, 1, 2, 2, 2])),
    Case("tangential_hit_no_double_intersection_with_same_voxel", 713, (-2.5, 0.0, 10.0), (0.0, 0.0, -1.0), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 1, 1), (0.0, 30.0),
         ([1, 2, 3, 2, 1], [0, 0, 0, 0, 0], [0, 0, 0, 0, 0])),
    Case("nearly_tangential_hit", 733, (-5.01, 0.0, 10.0), (0.0, 0.0, -1.0), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, 2 * np.pi), (4, 4, 4), (0.0, 30.0),
         ([1, 2, 2, 1], [1, 1, 1, 1], [1, 1, 2, 2])),
    Case("upper_hemisphere_hit", 753, (-11.0, 2.0, 1.0), (1.0, 0.0, 0.0), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, np.pi), (4, 8, 4), (0.0, 35.0),
         ([1, 2, 3, 3, 4, 4, 4, 4, 3, 3, 2, 1], [3, 3, 3, 2, 2, 2, 1, 1, 1, 0, 0, 0], [3, 3, 3, 3, 3, 2, 1, 0, 0, 0, 0, 0])),
    Case("upper_hemisphere_miss", 773, (-5.0, -5.0, -5.0), (1.0, 0.0, 0.0), (0.0, 0.0, 0.0),
         (10.0, 2 * np.pi, np.pi), (4, 8, 4), (0.0, 35.0),
         None),
    Case("avoid_ray_stepping_to_radial_voxel_zero", 790, (-984.375, 250.0, -10001.0), (0.0, 0.0, 1.0), (0.0, 0.0, 0.0),
         (10000.0, 2 * np.pi, np.pi), (128, 128, 128), (0.0, 30000.0),
         "no radial zero"),
]

# The case where the seed is wrong: the ray starts at t_begin = 5 at (2, -1, 0), on the
# azimuthal edge at angle 0 (the plane z = 0), and moves into z < 0, the last azimuthal bin
# (3). The seed keeps bin 0 for the whole walk; the voxel of an interval is that of its
# interior points (SPEC section 2), so ours is 3 throughout.
DEFECT = "ray_begins_within_sphere_and_begin_time_is_not_zero"
DEFECT_AZIMUTHAL = [3, 3, 3, 3]


def test_the_suite_has_39_cases():
    assert len(CASES) == 39 and len({c.name for c in CASES}) == 39


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_the_seed_suites_case(case: Case):
    voxels = st.walk_spherical_volume(
        np.array(case.origin), np.array(case.direction), np.zeros(3),
        np.array(case.max_bound), *case.sections, np.array(case.center), *case.times,
    )
    assert voxels.dtype == np.int64 and voxels.shape[1:] == (3,)
    if case.expect is None:
        assert voxels.size == 0
    elif case.expect == "no radial zero":
        # The suite checks the entry at index 2 (``voxels[voxels[0].size - 1]``); none is 0
        # here, and the walk crosses the sphere.
        assert len(voxels) > 100 and np.all((voxels[:, 0] >= 1) & (voxels[:, 0] <= 128))
    else:
        radial, polar, azimuthal = case.expect
        assert voxels[:, 0].tolist() == radial
        assert voxels[:, 1].tolist() == polar
        if case.name == DEFECT:
            assert azimuthal == [0, 0, 0, 0]
            assert voxels[:, 2].tolist() == DEFECT_AZIMUTHAL
        else:
            assert voxels[:, 2].tolist() == azimuthal


def test_the_half_open_rule_by_keyword():
    # Along the x axis, 8 polar sections: the seed's rule puts the line's first half (in the
    # half-plane at pi) in polar bin 3, the half-open rule in bin 4.
    args = ([-15.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0, 0, 0], [10, 2 * np.pi, 2 * np.pi], 4, 8, 4,
            [0, 0, 0], 0.0, 30.0)
    assert st.walk_spherical_volume(*args)[:, 1].tolist() == [3] * 4 + [0] * 4
    above = st.walk_spherical_volume(*args, boundary_tie="above")
    assert above[:, 1].tolist() == [4] * 4 + [0] * 4
    with pytest.raises(ValueError, match="unknown boundary tie 'sideways'"):
        st.walk_spherical_volume(*args, boundary_tie="sideways")


def test_grids_take_the_rule_and_keep_it_when_pickled():
    import pickle

    grid = st.SphericalGrid((0.0, 10.0, 4), (0.0, 2 * np.pi, 8), (0.0, 2 * np.pi, 4),
                            convention="seed", boundary_tie="below")
    assert grid.boundary_tie == "below"
    assert st.SphericalGrid((0.0, 1.0, 2)).boundary_tie == "above"
    copy = pickle.loads(pickle.dumps(grid))
    assert copy.boundary_tie == "below" and isinstance(copy, st.SphericalGrid)
    walk = copy.walk([-15.0, 0.0, 0.0], [1.0, 0.0, 0.0])
    assert walk.index[:, 1].tolist() == [3] * 4 + [0] * 4
    with pytest.raises(ValueError, match="unknown boundary tie"):
        st.SphericalGrid((0.0, 1.0, 2), boundary_tie="up")
