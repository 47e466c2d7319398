"""The seed's own test suite, ported: the 39 cases of its Python suite (inputs and expected
voxel lists, cited in ``tests/data/seed_suite.txt``, which the Rust port reads too) run
through ``walk_spherical_volume``. 38 give the seed's lists; one is a defect of the seed and
asserts our answer (docs/SPEC.md section 4)."""

from pathlib import Path
from typing import NamedTuple, Tuple, Union

import numpy as np
import pytest

import spherical_traversal as st

DATA = Path(__file__).resolve().parents[2] / "tests" / "data" / "seed_suite.txt"


class Case(NamedTuple):
    name: str
    line: int
    origin: Tuple[float, ...]
    direction: Tuple[float, ...]
    center: Tuple[float, ...]
    max_bound: Tuple[float, ...]
    sections: Tuple[int, ...]
    times: Tuple[float, ...]
    # (radial, polar, azimuthal) seed indices as the suite lists them; None for no voxel;
    # "no-radial-zero" for the walk that must never step to radial voxel 0.
    expect: Union[None, str, Tuple[list, list, list]]


def _case(line: str) -> Case:
    f = line.split(" | ")
    assert len(f) == 8, line
    name, number = f[0].split()
    floats = lambda s: tuple(float(v) for v in s.split())
    if f[7] == "miss":
        expect = None
    elif f[7] == "no-radial-zero":
        expect = f[7]
    else:
        expect = tuple([int(v) for v in part.split(",") if v.strip()] for part in f[7].split("/"))
    return Case(name, int(number), floats(f[1]), floats(f[2]), floats(f[3]), floats(f[4]),
                tuple(int(v) for v in f[5].split()), floats(f[6]), expect)


CASES = [_case(l) for l in DATA.read_text().splitlines() if l.strip() and not l.startswith("#")]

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
    elif case.expect == "no-radial-zero":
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
