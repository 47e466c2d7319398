"""yt datasets with spherical geometry: off-axis projections against analytic images, and
split into blocks (sectors, refined patches) against one block."""

import numpy as np
import pytest

yt = pytest.importorskip("yt")
from spherical_traversal.yt import off_axis_projection  # noqa: E402
from yt_datasets import (  # noqa: E402
    BBOX, DENSITY, SHAPE, blocks, chord, impact, stretched, uniform_ball,
)


def test_a_unit_ball_where_yts_own_projection_is_wrong():
    ds = uniform_ball()
    ours = off_axis_projection(ds, [0, 0, 0], [0.3, 0.2, 1], 2.2, 21, DENSITY)
    assert ours.shape == (21, 21) and str(ours.units) == "g/cm**2"
    assert np.allclose(ours.d, chord(1.0, impact(21, 2.2)), rtol=0, atol=1e-12)
    assert ours[10, 10].d == pytest.approx(2.0, abs=1e-12)
    # yt's own function walks (r, theta, phi) as if it were (x, y, z).
    theirs = yt.off_axis_projection(ds, [0, 0, 0], [0.3, 0.2, 1], 2.2, 21, DENSITY)
    assert abs(theirs[10, 10].d - 2.0) > 0.5


def test_lengths_in_the_unit_systems_length():
    ours = off_axis_projection(uniform_ball("km"), [0, 0, 0], [0, 0, 1], 2.0, 9, DENSITY)
    assert str(ours.units) == "g/cm**2"
    assert ours[4, 4].d == pytest.approx(2e5, rel=1e-12)


def test_the_image_is_oriented_as_yts():
    # Density only where x > 0 (phi within a quarter turn of +x), seen along +z with north
    # +y: yt's east is north x normal = +x, the image's first index.
    phi = (np.arange(16) + 0.5) * (2 * np.pi / 16)
    density = np.broadcast_to(np.cos(phi) > 0, SHAPE).astype(float)
    ds = uniform_ball(density=density)
    image = off_axis_projection(ds, [0, 0, 0], [0, 0, 1], 2.0, 8, DENSITY, north_vector=[0, 1, 0])
    assert np.all(image[:4].d == 0) and np.all(image[4:, 3:5].d > 0)


def test_a_hollow_core_and_the_other_methods():
    bbox = BBOX.copy()
    bbox[0] = [0.5, 1.0]
    r = 0.5 + (np.arange(16) + 0.5) / 32
    density = np.broadcast_to(r[:, None, None], SHAPE).copy()
    ds = uniform_ball(bbox=bbox, density=density)
    b = impact(20, 2.4)
    edges = np.linspace(0.5, 1.0, 17)
    column = sum(r[k] * (chord(edges[k + 1], b) - chord(edges[k], b)) for k in range(16))
    image = off_axis_projection(ds, [0, 0, 0], [1, -1, 0.5], 2.4, 20, DENSITY)
    assert np.allclose(image.d, column, rtol=0, atol=1e-12)
    # mip: the outermost shell's value wherever a line passes; NaN where it misses.
    mip = off_axis_projection(ds, [0, 0, 0], [1, -1, 0.5], 2.4, 20, DENSITY, method="mip")
    assert str(mip.units) == "g/cm**3"
    assert np.all(mip.d[b < 0.99] == r[-1]) and np.all(np.isnan(mip.d[b > 1.0]))
    # Weighted by itself: sum r^2 dl / sum r dl, between the core's and the surface's r.
    weighted = off_axis_projection(
        ds, [0, 0, 0], [1, -1, 0.5], 2.4, 20, DENSITY, weight=DENSITY
    )
    hit = b < 0.99
    assert np.all((weighted.d[hit] > r[0]) & (weighted.d[hit] < r[-1]))
    assert np.all(np.isnan(weighted.d[b > 1.0]))


@pytest.mark.parametrize("core", [0.0, 0.3])
@pytest.mark.parametrize("method", ["integrate", "sum", "mip"])
def test_blocks_give_the_single_grids_image(method, core):
    density = np.random.default_rng(5).uniform(0.5, 1.5, SHAPE)
    bbox = BBOX.copy()
    bbox[0, 0] = core
    one = off_axis_projection(uniform_ball(density=density, bbox=bbox), [0.1, 0, 0], [1, 2, 3],
                              2.2, 24, DENSITY, method=method)
    many_ds = blocks((2, 2, 4), density, bbox)
    assert len(many_ds.index.grids) == 16
    many = off_axis_projection(many_ds, [0.1, 0, 0], [1, 2, 3], 2.2, 24, DENSITY, method=method)
    assert np.isnan(one.d).any() == (method == "mip") and (one.d > 0).any()
    assert many.units == one.units
    if method == "mip":
        # The same cells on every line, so the same largest value.
        assert np.array_equal(many.d, one.d, equal_nan=True)
    else:
        # Block by block, then added: the same terms, added in another order.
        assert np.allclose(many.d, one.d, rtol=1e-13, atol=1e-14)
        assert not np.array_equal(many.d, 0 * many.d)


def test_cells_under_a_refined_block_count_once():
    # A uniform ball, with the shells 0.5 < r < 1 of one octant refined twice.
    coarse = dict(left_edge=BBOX[:, 0], right_edge=BBOX[:, 1], level=0, dimensions=SHAPE,
                  density=(np.ones(SHAPE), "g/cm**3"))
    fine_dims = (16, 8, 16)
    fine = dict(left_edge=[0.5, 0.0, 0.0], right_edge=[1.0, np.pi / 2, np.pi], level=1,
                dimensions=fine_dims, density=(np.ones(fine_dims), "g/cm**3"))
    ds = yt.load_amr_grids([coarse, fine], SHAPE, bbox=BBOX, geometry="spherical",
                           length_unit="cm", refine_by=2)
    image = off_axis_projection(ds, [0, 0, 0], [0.2, 1, 0.4], 2.2, 21, DENSITY)
    assert np.allclose(image.d, chord(1.0, impact(21, 2.2)), rtol=0, atol=1e-12)


def test_bad_arguments_raise_value_error():
    ds = uniform_ball()
    with pytest.raises(ValueError, match="method"):
        off_axis_projection(ds, [0, 0, 0], [0, 0, 1], 2.0, 8, DENSITY, method="median")
    with pytest.raises(ValueError, match="weight"):
        off_axis_projection(ds, [0, 0, 0], [0, 0, 1], 2.0, 8, DENSITY, weight=DENSITY,
                            method="mip")
    with pytest.raises(ValueError, match="aligned"):
        off_axis_projection(ds, [0, 0, 0], [0, 0, 1], 2.0, 8, DENSITY, north_vector=[0, 0, 2])
    with pytest.raises(ValueError, match="normal_vector"):
        off_axis_projection(ds, [0, 0, 0], [0, 0, 0], 2.0, 8, DENSITY)
    cartesian = yt.load_uniform_grid({"density": (np.ones((4, 4, 4)), "g/cm**3")}, (4, 4, 4))
    with pytest.raises(ValueError, match="geometry is cartesian"):
        off_axis_projection(cartesian, [0.5] * 3, [0, 0, 1], 1.0, 8, DENSITY)
    # An unstructured mesh of one hexahedral cell, in spherical coordinates.
    corners = np.array([[r, t, p] for p in (0, 2 * np.pi) for r, t in
                        ((0, 0), (1, 0), (1, np.pi), (0, np.pi))])
    mesh = yt.load_hexahedral_mesh({"density": np.ones((1, 1, 1))}, np.arange(8)[None],
                                   corners, bbox=BBOX, geometry="spherical")
    with pytest.raises(ValueError, match="StreamHexahedralMesh, not grid patches"):
        off_axis_projection(mesh, [0, 0, 0], [0, 0, 1], 2.0, 8, DENSITY)


def test_log_spaced_shells_project_to_their_columns():
    # Log-spaced shells (the usual grid of winds and discs), each holding its mean of 1/r^2.
    radial = np.geomspace(0.1, 1.0, 65)
    a, b = radial[:-1], radial[1:]
    shell = 3 * (b - a) / (b**3 - a**3)
    density = np.broadcast_to(shell[:, None, None], (64, 32, 48)).copy()
    edges = [radial, np.linspace(0, np.pi, 33), np.linspace(0, 2 * np.pi, 49)]
    image = off_axis_projection(stretched(density, edges), [0, 0, 0], [0, 0, 1], 2.0, 129,
                                DENSITY)
    # Through the centre: each shell twice, along its thickness.
    assert abs(image.d[64, 64] - np.sum(2 * shell * (b - a))) <= 1e-12 * image.d[64, 64]
    # Everywhere: the sum over shells of the value times the chord through the shell.
    bs = impact(129, 2.0)
    want = sum(s * (chord(hi, bs) - chord(lo, bs)) for s, lo, hi in zip(shell, a, b))
    assert np.allclose(image.d, want, rtol=1e-12, atol=1e-14)


def test_stretched_shells_and_polar_cells_project_to_their_columns():
    # The northern hemisphere of a hollow ball, on stretched shells and polar cells whose
    # equator edge is not where uniform cells would put it (4 cells above it, 2 below).
    radial = np.geomspace(0.1, 1.0, 9)
    polar = np.array([0.0, 0.4, 0.8, 1.2, np.pi / 2, 2.4, np.pi])
    density = np.zeros((8, 6, 4))
    density[:, :4, :] = 1.0
    edges = [radial, polar, np.linspace(0, 2 * np.pi, 5)]
    image = off_axis_projection(stretched(density, edges), [0, 0, 0], [1, 0, 0], 2.2, 24,
                                DENSITY, north_vector=[0, 0, 1])
    u = (np.arange(24) + 0.5 - 12) * (2.2 / 24)
    bs = impact(24, 2.2)
    want = (chord(1.0, bs) - chord(0.1, bs)) * (u[None, :] > 0)  # [east, north]
    assert np.allclose(image.d, want, rtol=0, atol=1e-12)


def test_blocks_with_different_stretchings_give_the_single_blocks_image():
    rng = np.random.default_rng(3)
    density = rng.uniform(0.5, 1.5, (16, 8, 8))
    polar = np.concatenate([np.linspace(0, 1.0, 5), np.geomspace(1.2, np.pi, 4)])
    edges = [np.geomspace(0.1, 1.0, 17), polar, np.linspace(0, 2 * np.pi, 9)]
    one = off_axis_projection(stretched(density, edges), [0, 0, 0], [1, 2, 3], 2.2, 24, DENSITY)
    many_ds = stretched(density, edges, nprocs=4)
    widths = {tuple(np.round(g.cell_widths[0], 12)) for g in many_ds.index.grids}
    assert len(many_ds.index.grids) == 4 and len(widths) == 2
    many = off_axis_projection(many_ds, [0, 0, 0], [1, 2, 3], 2.2, 24, DENSITY)
    assert (one.d > 0).any() and np.allclose(many.d, one.d, rtol=1e-13, atol=1e-14)


def test_blocks_whose_cells_are_not_what_their_edges_say_are_refused():
    from spherical_traversal._yt_blocks import Layout, edges

    ds = stretched(np.ones((4, 4, 4)), [np.geomspace(0.1, 1, 5), np.linspace(0, np.pi, 5),
                                        np.linspace(0, 2 * np.pi, 5)])
    block = ds.index.grids[0]
    layout = Layout(ds, ds.all_data())
    edges(block, layout)  # understood

    class Wrapped:
        """The block, as a grid patch, with some of what it says changed below."""

        def __init__(self, block):
            self.block = block

        @property
        def __class__(self):  # passes for a grid patch, as the block is
            return type(self.block)

        def __getattr__(self, name):
            return getattr(self.block, name)

        def __getitem__(self, key):
            return self.block[key]

    class Shifted(Wrapped):
        """yt reports the block's theta centres a little off (a layout not read)."""

        def __getitem__(self, key):
            values = self.block[key]
            return values * (1 + 1e-6) if key == ("index", "theta") else values

    with pytest.raises(ValueError, match="theta of its cells"):
        edges(Shifted(block), layout)

    class Unstretched(Wrapped):
        """The block, but without the cell widths it was made with."""

        cell_widths = None

    with pytest.raises(ValueError, match="r of its cells"):
        edges(Unstretched(block), layout)

    class Widths(Wrapped):
        """The block, with other cell widths on r."""

        def __init__(self, block, radial):
            super().__init__(block)
            self.cell_widths = [radial] + list(block.cell_widths[1:])

    with pytest.raises(ValueError, match="r cell widths .* do not give 4 cells"):
        edges(Widths(block, np.full(3, 0.3)), layout)
    with pytest.raises(ValueError, match="r cell widths add up to"):
        edges(Widths(block, np.full(4, 0.2)), layout)


@pytest.mark.parametrize("stretch", [False, True])
def test_lines_in_a_plane_between_blocks_count_once(stretch):
    # Four blocks (two shells, two azimuthal halves), viewed along the axis with an odd
    # image: its middle row lies in the plane phi = 0 / pi between the halves, and its
    # middle pixel on the axis, in every block's edge.
    radial = np.geomspace(0.1, 1.0, 17) if stretch else np.linspace(0.1, 1.0, 17)
    edges = [radial, np.linspace(0, np.pi, 9), np.linspace(0, 2 * np.pi, 9)]
    ds = stretched(np.ones((16, 8, 8)), edges, nprocs=4)
    assert len(ds.index.grids) == 4
    image = off_axis_projection(ds, [0, 0, 0], [0, 0, 1], 2.2, 23, DENSITY)
    bs = impact(23, 2.2)
    assert np.allclose(image.d, chord(1.0, bs) - chord(0.1, bs), rtol=0, atol=1e-12)


def centres(lo, hi, n):
    return lo + (np.arange(n) + 0.5) * ((hi - lo) / n)


def atmosphere(density, surface_height=(1.0, "cm"), **keywords):
    """A geographic dataset: latitude, longitude and altitude 0 to 1 cm above a surface."""
    ds = yt.load_uniform_grid(
        {"density": (density, "g/cm**3")}, density.shape,
        bbox=np.array([[-90.0, 90.0], [-180.0, 180.0], [0.0, 1.0]]), geometry="geographic",
        length_unit="cm", **keywords,
    )
    if surface_height is not None:
        ds.surface_height = ds.quan(*surface_height)
    return ds


def test_a_geographic_atmosphere_projects_to_its_columns():
    # Altitude 0 to 1 above a surface of radius 1: the shell 1 < r < 2. Density 1, plus 1
    # north of the equator, plus 2 at longitudes 0 to 90 degrees (x > 0, y > 0).
    latitude, longitude = centres(-90, 90, 8), centres(-180, 180, 16)
    density = (1.0 + (latitude > 0)[:, None, None] + 2.0 * ((longitude > 0) & (longitude < 90))
               [None, :, None] + np.zeros((8, 16, 4)))
    image = off_axis_projection(atmosphere(density), [0, 0, 0], [1, 0, 0], 4.4, 20, DENSITY,
                                north_vector=[0, 0, 1])
    # Lines along +x: east = north x normal = +y (the first index), north = +z. Each line
    # is north of the equator or south of it all along, and half of it has x > 0.
    u = (np.arange(20) + 0.5 - 10) * 0.22
    b = impact(20, 4.4)
    shell = chord(2.0, b) - chord(1.0, b)
    assert np.allclose(image.d, shell * (1.0 + (u[None, :] > 0) + (u[:, None] > 0)), rtol=0,
                       atol=1e-12)


def test_an_internal_geographic_mantle_in_another_axis_order():
    # Depth 0 to 1 below an outer radius of 2, stored as (longitude, latitude, depth) with
    # the upper half of the depths (1.5 < r < 2) at density 1 and the lower half at 5.
    depth = centres(0.0, 1.0, 4)
    density = np.broadcast_to(np.where(depth < 0.5, 1.0, 5.0), (16, 8, 4)).copy()
    ds = yt.load_uniform_grid(
        {"density": (density, "g/cm**3")}, density.shape,
        bbox=np.array([[-180.0, 180.0], [-90.0, 90.0], [0.0, 1.0]]),
        geometry="internal_geographic", axis_order=("longitude", "latitude", "depth"),
        length_unit="cm",
    )
    ds.outer_radius = ds.quan(2.0, "cm")
    image = off_axis_projection(ds, [0, 0, 0], [1, 0.5, 0.2], 4.4, 20, DENSITY)
    b = impact(20, 4.4)
    want = (chord(2.0, b) - chord(1.5, b)) + 5.0 * (chord(1.5, b) - chord(1.0, b))
    assert np.allclose(image.d, want, rtol=0, atol=1e-12)


@pytest.mark.parametrize("geometry", ["geographic", "internal_geographic"])
def test_geographic_cells_are_where_yt_puts_them(geometry):
    # The grids' cell centres, against yt's own r, theta and phi of every cell.
    from spherical_traversal._yt_blocks import Layout, pieces

    ds = yt.load_uniform_grid(
        {"density": (np.ones((6, 8, 5)), "g/cm**3")}, (6, 8, 5),
        bbox=np.array([[-60.0, 90.0], [-180.0, 90.0], [0.5, 3.0]]), geometry=geometry,
        length_unit="km", cell_widths=[np.full(6, 25.0), np.full(8, 33.75),
                                       np.diff(np.geomspace(0.5, 3.0, 6))],
    )
    ds.surface_height = ds.outer_radius = ds.quan(6.0, "km")
    layout = Layout(ds, ds.all_data())
    (piece,) = pieces(list(ds.all_data().blocks), layout)
    grid = piece.grid()
    mids = [0.5 * (e[1:] + e[:-1]) for e in
            (grid.radial_edges, grid.polar_edges, grid.azimuthal_edges)]
    block = ds.index.grids[0]
    for k, name in enumerate(["r", "theta", "phi"]):
        want = layout.to_grid(block["index", name].d)
        line = [np.newaxis] * 3
        line[k] = slice(None)
        got = np.broadcast_to(mids[k][tuple(line)], want.shape)
        if name == "phi":
            got = np.mod(got, 2 * np.pi)  # yt's phi of a negative longitude is 360 up
        assert np.allclose(got, want, rtol=0, atol=1e-12), name


def test_geographic_datasets_without_their_radius_are_refused():
    density = np.ones((8, 16, 4))
    with pytest.raises(ValueError, match="ds.surface_height"):
        off_axis_projection(atmosphere(density, None), [0, 0, 0], [0, 0, 1], 4.4, 8, DENSITY)
    ds = atmosphere(density, None)
    ds.surface_height = 1.0
    with pytest.raises(ValueError, match="length with units"):
        off_axis_projection(ds, [0, 0, 0], [0, 0, 1], 4.4, 8, DENSITY)
    ad = atmosphere(density).all_data()
    ad.set_field_parameter("surface_height", ad.ds.quan(2.0, "cm"))
    with pytest.raises(ValueError, match="field parameter surface_height"):
        off_axis_projection(ad, [0, 0, 0], [0, 0, 1], 4.4, 8, DENSITY)
    with pytest.raises(ValueError, match="below the centre"):
        off_axis_projection(atmosphere(density, (-0.5, "cm")), [0, 0, 0], [0, 0, 1], 4.4, 8,
                            DENSITY)
    mantle = yt.load_uniform_grid(
        {"density": (density, "g/cm**3")}, density.shape,
        bbox=np.array([[-90.0, 90.0], [-180.0, 180.0], [0.0, 1.0]]),
        geometry="internal_geographic", length_unit="cm",
    )
    with pytest.raises(ValueError, match="ds.outer_radius"):
        off_axis_projection(mantle, [0, 0, 0], [0, 0, 1], 4.4, 8, DENSITY)


def test_mip_ignores_the_cells_it_leaves_out():
    # A data object's shells alone (r < 0.5 of a ball whose density is r): lines past them
    # meet no kept cell (NaN, as a miss); a refined patch's cells win over those it covers.
    r = (np.arange(16) + 0.5) / 16
    ds = uniform_ball(density=np.broadcast_to(r[:, None, None], SHAPE).copy())
    inner = ds.region([0.25, np.pi / 2, np.pi], [0.0, 0.0, 0.0], [0.5, np.pi, 2 * np.pi])
    image = off_axis_projection(inner, [0, 0, 0], [0, 0, 1], 2.2, 22, DENSITY, method="mip")
    b = impact(22, 2.2)
    assert np.all(np.isnan(image.d[(b > 0.55) & (b < 0.95)]))
    assert np.all(image.d[b < 0.45] == r[7])
    coarse = dict(left_edge=BBOX[:, 0], right_edge=BBOX[:, 1], level=0, dimensions=SHAPE,
                  density=(np.ones(SHAPE), "g/cm**3"))
    dims = (16, 8, 16)
    fine = dict(left_edge=[0.5, 0.0, 0.0], right_edge=[1.0, np.pi / 2, np.pi], level=1,
                dimensions=dims, density=(np.full(dims, 0.2), "g/cm**3"))
    ds = yt.load_amr_grids([coarse, fine], SHAPE, bbox=BBOX, geometry="spherical",
                           length_unit="cm", refine_by=2)
    image = off_axis_projection(ds, [0, 0, 0], [1, 0, 0], 2.0, 20, DENSITY, method="mip",
                                north_vector=[0, 0, 1])
    u = (np.arange(20) + 0.5 - 10) * 0.1  # east +y, north +z
    y, z = np.meshgrid(u, u, indexing="ij")
    # Lines at y, z > 0 with 0.87 < hypot(y, z) < 0.95 stay in the patch (r > 0.5, y > 0,
    # z > 0) all through the ball.
    only_patch = (y > 0.1) & (z > 0.1) & (np.hypot(y, z) > 0.87) & (np.hypot(y, z) < 0.95)
    assert only_patch.any() and np.all(image.d[only_patch] == 0.2)


def test_blocks_whose_shared_edges_differ_by_rounding_are_read_as_one_grid():
    # One block of six shells beside two of three, their edges from np.linspace: the
    # r = 0.3 edge differs by an ulp between them. A line in the plane between the blocks
    # is walked once.
    def block(lo, hi, dims):
        return dict(left_edge=lo, right_edge=hi, level=0, dimensions=dims,
                    density=(np.ones(dims), "g/cm**3"))

    bbox = np.array([[0.1, 0.7], [0, np.pi], [0, 2 * np.pi]])
    ds = yt.load_amr_grids(
        [block([0.1, 0, 0], [0.7, np.pi, np.pi], (6, 8, 8)),
         block([0.1, 0, np.pi], [0.4, np.pi, 2 * np.pi], (3, 8, 8)),
         block([0.4, 0, np.pi], [0.7, np.pi, 2 * np.pi], (3, 8, 8))],
        (6, 8, 16), bbox=bbox, geometry="spherical", length_unit="cm",
    )
    assert np.linspace(0.1, 0.7, 7)[2] != np.linspace(0.1, 0.4, 4)[2]
    image = off_axis_projection(ds, [0, 0, 0], [0, 0, 1], 1.54, 23, DENSITY)
    bs = impact(23, 1.54)
    assert np.allclose(image.d, chord(0.7, bs) - chord(0.1, bs), rtol=0, atol=1e-12)


def test_fields_take_the_data_objects_field_parameters():
    ds = uniform_ball()

    def scaled(field, data):
        return data["gas", "density"] * data.get_field_parameter("scale", 1.0)

    ds.add_field(("gas", "scaled"), scaled, sampling_type="cell", units="g/cm**3")
    ad = ds.all_data()
    ad.set_field_parameter("scale", 3.0)
    image = off_axis_projection(ad, [0, 0, 0], [0, 0, 1], 2.0, 9, ("gas", "scaled"))
    assert image[4, 4].d == pytest.approx(6.0, abs=1e-12)


def test_a_data_object_of_no_cells_is_refused():
    ds = uniform_ball()
    nothing = ds.cut_region(ds.all_data(), ["obj['gas', 'density'] > 5"])
    with pytest.raises(ValueError, match="selects no cells"):
        off_axis_projection(nothing, [0, 0, 0], [0, 0, 1], 2.0, 8, DENSITY)
