"""Straight sightlines through yt datasets with spherical cells: against closed forms
(a diameter, a chord through a hollow core, stretched cells), against
``SphericalGrid.walk`` of the same line, and through blocks and refined patches."""

import numpy as np
import pytest

yt = pytest.importorskip("yt")
from spherical_traversal import SphericalGrid  # noqa: E402
from spherical_traversal.yt import off_axis_projection, ray  # noqa: E402
from yt_datasets import (  # noqa: E402
    BBOX, DENSITY, SHAPE, chord, impact, stretched, uniform_ball,
)


def contiguous(r, gaps=()):
    """Whether each cell of ``r`` starts where the one before ends (to rounding), but for
    the cells listed in ``gaps``."""
    t, dts = r["t"].d, r["dts"].d
    jumps = t[1:] - (t[:-1] + dts[:-1])
    return np.all(np.delete(np.abs(jumps), list(gaps)) < 1e-14) and np.all(dts > 0)


def test_a_diameter_passes_the_centre():
    ball = yt.load_uniform_grid({"density": (np.ones((16, 8, 8)), "g/cm**3")}, (16, 8, 8),
                                bbox=BBOX, geometry="spherical", length_unit="cm")
    r = ray(ball, [0.9, 0, 0], [-0.9, 0, 0])
    assert r.length.to("cm").d == pytest.approx(1.8, abs=1e-15)
    assert r["t"][0] == 0 and contiguous(r)
    assert r["dts"].sum() == pytest.approx(1.0, abs=1e-14)
    assert str(r["dts"].units) == "dimensionless" and str(r[DENSITY].units) == "g/cm**3"
    # Out through the shells to the innermost one, where it passes r = 0, and back.
    radii = r["index", "r"].d
    assert radii.min() == 1 / 32 and radii[0] == radii[-1] == 29 / 32
    assert np.all(np.diff(radii[: len(radii) // 2]) < 0)
    column = (r[DENSITY] * r["dts"]).sum() * r.length
    assert column.to("g/cm**2").d == pytest.approx(1.8, abs=1e-14)
    # yt's own ray takes the points as (r, theta, phi) and walks a line in those: an arc.
    arc = ball.ray([0.9, np.pi / 2, 0], [0.9, np.pi / 2, np.pi])
    assert np.all(arc["index", "r"].d > 0.9)


def test_a_chord_through_a_hollow_core():
    bbox = BBOX.copy()
    bbox[0] = [0.5, 1.0]
    edges = np.linspace(0.5, 1.0, 17)
    mid = 0.5 * (edges[1:] + edges[:-1])
    density = np.broadcast_to(mid[:, None, None], SHAPE).copy()
    r = ray(uniform_ball(bbox=bbox, density=density), [-1.2, 0.3, 0.1], [1.2, 0.3, 0.1])
    b = np.hypot(0.3, 0.1)
    length = r.length.d
    # One gap, across the core: the segment is in the shells along chord(1) - chord(0.5).
    t, dts = r["t"].d, r["dts"].d
    gap = int(np.argmax(t[1:] - t[:-1] - dts[:-1]))
    assert contiguous(r, gaps=[gap])
    assert t[gap + 1] - t[gap] - dts[gap] == pytest.approx(chord(0.5, b) / length, abs=1e-14)
    assert t[0] == pytest.approx((1.2 - chord(1.0, b) / 2) / length, abs=1e-14)
    assert dts.sum() * length == pytest.approx(chord(1.0, b) - chord(0.5, b), abs=1e-13)
    column = (r[DENSITY].d * dts).sum() * length
    want = sum(mid[k] * (chord(edges[k + 1], b) - chord(edges[k], b)) for k in range(16))
    assert column == pytest.approx(want, abs=1e-13)


def test_stretched_cells_are_entered_where_the_line_crosses_their_edges():
    # A line parallel to the z axis at distance b: it crosses the sphere of radius e at
    # z = +-sqrt(e^2 - b^2) and the cone theta at z = b / tan(theta).
    radial = np.geomspace(0.1, 1.0, 9)
    polar = np.array([0.0, 0.3, 0.8, 1.2, np.pi / 2, 2.0, 2.9, np.pi])
    ds = stretched(np.ones((8, 7, 4)), [radial, polar, np.linspace(0, 2 * np.pi, 5)])
    b, phi = 0.35, 0.3
    start, end = [b * np.cos(phi), b * np.sin(phi), -1.5], [b * np.cos(phi), b * np.sin(phi), 1.5]
    r = ray(ds, start, end)
    rim = np.sqrt(1 - b * b)
    spheres = np.sqrt(radial[radial > b] ** 2 - b * b)
    cones = b * np.cos(polar[1:-1]) / np.sin(polar[1:-1])
    z = np.unique(np.concatenate([-spheres, spheres, cones[np.abs(cones) < rim]]))
    assert z[0] == -rim and z[-1] == rim
    assert np.allclose(r["t"].d, (z[:-1] + 1.5) / 3, rtol=0, atol=1e-14)
    assert np.allclose(r["dts"].d, np.diff(z) / 3, rtol=0, atol=1e-14)
    # Each cell's yt coordinates are those of the cell around the stretch's middle.
    middle = 0.5 * (z[1:] + z[:-1])
    shell = np.searchsorted(radial, np.hypot(b, middle)) - 1
    section = np.searchsorted(polar, np.arctan2(b, middle)) - 1
    assert np.allclose(r["index", "r"].d, 0.5 * (radial[shell] + radial[shell + 1]))
    assert np.allclose(r["index", "theta"].d, 0.5 * (polar[section] + polar[section + 1]))
    assert np.allclose(r["index", "dr"].d, np.diff(radial)[shell])


@pytest.mark.parametrize("nprocs", [1, 4])
def test_the_walk_of_the_same_line(nprocs):
    rng = np.random.default_rng(8)
    density = rng.uniform(0.5, 1.5, (16, 8, 8))
    polar = np.concatenate([np.linspace(0, 1.0, 5), np.geomspace(1.2, np.pi, 4)])
    edges = [np.geomspace(0.1, 1.0, 17), polar, np.linspace(0, 2 * np.pi, 9)]
    ds = stretched(density, edges, nprocs=nprocs)
    grid = SphericalGrid(*edges)
    visits = 0
    for _ in range(10):
        start, end = rng.uniform(-1.2, 1.2, 3), rng.uniform(-1.2, 1.2, 3)
        r = ray(ds, start, end)
        walk = grid.walk(start, end - start, 0.0, 1.0)
        assert len(r) == len(walk.index)
        visits += len(r)
        assert np.allclose(r["t"].d, walk.t_enter, rtol=0, atol=1e-15)
        assert np.allclose(r["dts"].d, walk.t_exit - walk.t_enter, rtol=0, atol=1e-15)
        assert np.array_equal(r[DENSITY].d, density[tuple(walk.index.T)])
    assert visits > 100


def refined(coarse_blocks, fine_left, fine_right):
    """The uniform ball of SHAPE at density 1 as level-0 blocks split along phi into
    ``coarse_blocks``, and one patch refined twice between ``fine_left`` and
    ``fine_right`` (on coarse cell edges) at density 2."""
    cuts = np.linspace(0, SHAPE[2], coarse_blocks + 1).astype(int)
    phi = np.linspace(0, 2 * np.pi, SHAPE[2] + 1)
    grids = []
    for lo, hi in zip(cuts[:-1], cuts[1:]):
        dims = (SHAPE[0], SHAPE[1], hi - lo)
        grids.append(dict(left_edge=[0, 0, phi[lo]], right_edge=[1, np.pi, phi[hi]], level=0,
                          dimensions=dims, density=(np.ones(dims), "g/cm**3")))
    steps = (BBOX[:, 1] - BBOX[:, 0]) / np.array(SHAPE) / 2
    dims = tuple(int(round(n)) for n in (np.array(fine_right) - fine_left) / steps)
    grids.append(dict(left_edge=fine_left, right_edge=fine_right, level=1, dimensions=dims,
                      density=(np.full(dims, 2.0), "g/cm**3")))
    return yt.load_amr_grids(grids, SHAPE, bbox=BBOX, geometry="spherical", length_unit="cm",
                             refine_by=2)


def test_a_refined_patch_gives_its_finer_cells():
    # The patch 0.5 < r < 1, theta < pi/2, phi < pi: the line at z = 0.2 and y = 0.3 is in
    # it wherever r > 0.5.
    ds = refined(1, [0.5, 0.0, 0.0], [1.0, np.pi / 2, np.pi])
    r = ray(ds, [-1.1, 0.3, 0.2], [1.1, 0.3, 0.2])
    b = np.hypot(0.3, 0.2)
    assert contiguous(r)
    assert r["dts"].d.sum() * r.length.d == pytest.approx(chord(1.0, b), abs=1e-13)
    middle = -1.1 + 2.2 * (r["t"].d + 0.5 * r["dts"].d)
    inside = np.hypot(b, middle) > 0.5
    assert inside.any() and (~inside).any()
    assert np.array_equal(r["index", "dr"].d, np.where(inside, 1 / 32, 1 / 16))
    assert np.array_equal(r[DENSITY].d, np.where(inside, 2.0, 1.0))


def test_a_line_in_a_plane_between_blocks_is_walked_once():
    # Two level-0 halves (0 < phi < pi and pi < phi < 2 pi) and a patch away from the line
    # (so that the blocks are not read as one grid): the line lies in the plane y = 0,
    # the halves' boundary, and each of its stretches is in one cell.
    ds = refined(2, [0.5, 0.0, 0.0], [1.0, np.pi / 8, np.pi / 2])
    r = ray(ds, [-1.0, 0.0, 0.2], [1.0, 0.0, 0.2])
    assert contiguous(r)
    assert r["dts"].d.sum() * r.length.d == pytest.approx(chord(1.0, 0.2), abs=1e-13)
    assert np.all(r[DENSITY].d == 1.0)


def test_an_internal_geographic_diameter_reaches_the_centre():
    ds = yt.load_uniform_grid(
        {"density": (np.ones((8, 8, 16)), "g/cm**3")}, (8, 8, 16),
        bbox=np.array([[-90.0, 90.0], [-180.0, 180.0], [0.0, 1.0]]),
        geometry="internal_geographic", length_unit="cm",
    )
    ds.outer_radius = ds.quan(1.0, "cm")
    direction = np.array([0.6, 0.48, 0.64])  # a unit vector
    r = ray(ds, -direction, direction)
    depth = r["index", "depth"].d
    assert depth.max() == 1 - 1 / 32 and depth[0] == depth[-1] == 1 / 32
    assert r["dts"].d.sum() == pytest.approx(1.0, abs=1e-14) and contiguous(r)


def test_bad_rays_are_refused():
    ds = uniform_ball()
    with pytest.raises(ValueError, match="same point"):
        ray(ds, [0.1, 0, 0], [0.1, 0, 0])
    with pytest.raises(ValueError, match="3-vectors"):
        ray(ds, [0.1, 0], [0.1, 0, 1])
    with pytest.raises(ValueError, match="finite"):
        ray(ds, [np.nan, 0, 0], [0.1, 0, 1])
    cartesian = yt.load_uniform_grid({"density": (np.ones((4, 4, 4)), "g/cm**3")}, (4, 4, 4))
    with pytest.raises(ValueError, match="geometry is cartesian"):
        ray(cartesian, [0, 0, 0], [1, 1, 1])
    # A segment outside the dataset has no cells.
    assert len(ray(ds, [2, 2, 2], [3, 3, 3])) == 0
    assert ray(ds, [2, 2, 2], [3, 3, 3])[DENSITY].shape == (0,)
    nothing = ds.cut_region(ds.all_data(), ["obj['gas', 'density'] > 5"])
    with pytest.raises(ValueError, match="selects no cells"):
        ray(nothing, [0, 0, 0], [1, 1, 1])


def test_a_data_objects_cells_alone():
    # A region of yt's (r, theta, phi): the shells 0.5 < r < 1, as a hollow ball.
    ds = uniform_ball()
    shells = ds.region([0.75, np.pi / 2, np.pi], [0.5, 0.0, 0.0], [1.0, np.pi, 2 * np.pi])
    r = ray(shells, [-1.2, 0.3, 0.1], [1.2, 0.3, 0.1])
    b = np.hypot(0.3, 0.1)
    assert r["dts"].d.sum() * r.length.d == pytest.approx(chord(1.0, b) - chord(0.5, b),
                                                          abs=1e-13)
    assert r["index", "r"].d.min() > 0.5
    image = off_axis_projection(shells, [0, 0, 0], [0.2, 0.1, 1], 2.2, 16, DENSITY)
    bs = impact(16, 2.2)
    assert np.allclose(image.d, chord(1.0, bs) - chord(0.5, bs), rtol=0, atol=1e-12)


def test_points_with_units_from_outside_the_dataset():
    ds = uniform_ball(length_unit="km")
    start, end = yt.YTArray([-1e5, 0.0, 0.0], "cm"), yt.YTArray([1e5, 0.0, 0.0], "cm")
    r = ray(ds, start, end)
    assert r.length.to("km").d == pytest.approx(2.0, abs=1e-12)
    assert r["dts"].d.sum() == pytest.approx(1.0, abs=1e-14)


def test_a_ray_of_no_cells_knows_its_fields():
    r = ray(uniform_ball(), [2, 2, 2], [3, 3, 3])
    assert len(r) == 0 and str(r[DENSITY].units) == "g/cm**3"
    with pytest.raises(yt.utilities.exceptions.YTFieldNotFound):
        r["gas", "densty"]
