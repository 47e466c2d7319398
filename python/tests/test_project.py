"""Projections: analytic images, every kernel against the reference, bit for bit against
the Rust program, and every bad camera or field an error."""

import subprocess

import numpy as np
import pytest

import spherical_traversal as st


def impact(size, extent):
    """Each pixel centre's distance from the line through the image's centre, ``(PY, PX)``."""
    (px, py), (w, h) = size, extent
    u = (np.arange(px) + 0.5 - px / 2) * (w / px)
    v = (py / 2 - np.arange(py) - 0.5) * (h / py)
    return np.hypot(u[None, :], v[:, None])


def chord(r, b):
    """The length of a line at distance ``b`` from the centre inside radius ``r``."""
    return 2 * np.sqrt(np.maximum(r * r - b * b, 0.0))


def hollow_grid():
    return st.SphericalGrid(np.geomspace(0.1, 1.0, 10), (0.0, np.pi, 6), (0.0, 2 * np.pi, 12))


@pytest.mark.parametrize("view", [(0, 0, 1), (1, 2, 3), (0, 0, -1), (1, 0, 0)])
@pytest.mark.parametrize("kernel", ["scalar", "f64x8"])
def test_a_uniform_ball_gives_its_chords(view, kernel):
    grid = st.SphericalGrid((0.0, 1.0, 8), (0.0, np.pi, 5), (0.0, 2 * np.pi, 7))
    image = grid.project(np.ones(grid.shape), view=view, size=(33, 31), kernel=kernel)
    assert image.shape == (31, 33) and image.dtype == np.float64
    # The default extent is the grid's diameter, square.
    assert np.allclose(image, chord(1.0, impact((33, 31), (2, 2))), rtol=0, atol=1e-12)


def test_a_shell_field_gives_the_sum_over_shells():
    grid = hollow_grid()
    edges = grid.radial_edges
    values = np.arange(1.0, len(edges))
    field = np.broadcast_to(values[:, None, None], grid.shape)
    size, extent = (40, 40), (2.2, 2.2)
    image = grid.project(field, view=(0.3, -1, 0.2), size=size, extent=extent)
    b = impact(size, extent)
    want = sum(v * (chord(edges[k + 1], b) - chord(edges[k], b)) for k, v in enumerate(values))
    assert np.allclose(image, want, rtol=0, atol=1e-12)
    # Max is the outermost shell's value where a line hits, min that of the deepest
    # shell it reaches; both NaN where it misses.
    hit = b < 1.0
    deepest = np.clip(np.searchsorted(edges, b) - 1, 0, len(values) - 1)
    for integrator, want in [("max", values[-1]), ("min", values[deepest])]:
        got = grid.project(field, view=(0.3, -1, 0.2), size=size, extent=extent,
                           integrator=integrator)
        assert np.array_equal(got[hit], np.broadcast_to(want, b.shape)[hit]), integrator
        assert np.all(np.isnan(got[~hit])), integrator


def test_emission_absorption_of_a_uniform_sphere():
    grid = st.SphericalGrid((0.0, 2.0, 6), (0.0, np.pi, 4), (0.0, 2 * np.pi, 8))
    j, k = 3.0, 0.7
    image = grid.project(np.full(grid.shape, j), view=(1, 1, 1), size=(25, 25),
                         integrator="emission-absorption", absorption=np.full(grid.shape, k))
    length = chord(2.0, impact((25, 25), (4, 4)))
    assert np.allclose(image, j / k * -np.expm1(-k * length), rtol=1e-13, atol=1e-15)


def random_field(grid, seed, dtype=np.float64):
    return np.random.default_rng(seed).uniform(0.0, 1.0, grid.shape).astype(dtype)


def test_every_kernel_against_the_reference():
    grid = hollow_grid()
    field = random_field(grid, 1)
    kwargs = dict(view=(1, -2, 0.5), size=(24, 20))
    want = grid.project(field, kernel="scalar", **kwargs)
    for kernel in ["f64x4", "f64x8"]:
        assert np.array_equal(grid.project(field, kernel=kernel, **kwargs), want), kernel
    # auto is f64-runs for orthographic images: within 1e-12 of the largest pixel.
    for kernel in ["auto", "f64-runs"]:
        got = grid.project(field, kernel=kernel, **kwargs)
        assert np.allclose(got, want, rtol=0, atol=1e-12 * want.max()), kernel
    for kernel in ["f32x8", "f32x16", "f32-runs"]:
        got = grid.project(field, kernel=kernel, **kwargs)
        assert np.allclose(got, want, rtol=0, atol=2e-5 * want.max()), kernel
    assert np.array_equal(grid.project(field, threads=1, **kwargs),
                          grid.project(field, **kwargs))


def test_fields_of_any_layout_and_float32(misaligned):
    grid = hollow_grid()
    field = random_field(grid, 2)
    want = grid.project(field, size=(16, 16))
    fortran = np.asfortranarray(field)
    transposed = np.ascontiguousarray(field.transpose(2, 1, 0)).transpose(2, 1, 0)
    for f in (fortran, transposed, field.tolist(), misaligned(field)):
        assert np.array_equal(grid.project(f, size=(16, 16)), want)
    # A float32 field is used as float32: the same numbers as float64 give the same image.
    f32 = field.astype(np.float32)
    assert np.array_equal(
        grid.project(f32, size=(16, 16)), grid.project(f32.astype(np.float64), size=(16, 16))
    )


def rust_image(rust_program, tmp_path, grid, field, absorption, *options):
    """The image of the Rust `project` command line with the scalar kernel at 24 x 18
    pixels, for `field` (and `absorption`, if any) on `grid` (`hollow_grid()`) and `options`."""
    np.save(tmp_path / "field.npy", field)
    args = [
        *rust_program("project"), "--convention", "physics",
        "--radial-edges", ",".join(repr(float(e)) for e in grid.radial_edges),
        "--polar", f"0,{np.pi!r},6", "--azimuthal", f"0,{2 * np.pi!r},12",
        "--field", tmp_path / "field.npy", "--size", "24x18", "--kernel", "scalar",
        "--raw", tmp_path / "image.npy", *options,
    ]
    if absorption is not None:
        np.save(tmp_path / "kappa.npy", absorption)
        args += ["--absorption", tmp_path / "kappa.npy"]
    subprocess.run([str(a) for a in args], check=True, capture_output=True)
    return np.load(tmp_path / "image.npy")


@pytest.mark.parametrize("integrator", ["sum", "mean", "max", "min", "emission-absorption"])
@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_images_equal_the_rust_command_line(rust_program, tmp_path, integrator, dtype):
    grid = hollow_grid()
    field, kappa = random_field(grid, 3, dtype), random_field(grid, 4, dtype)
    absorption = kappa if integrator == "emission-absorption" else None
    want = rust_image(rust_program, tmp_path, grid, field, absorption,
                      "--integrator", integrator, "--view", "1,-2,0.5", "--up", "0,0,1",
                      "--look-at", "0.1,0,0", "--extent", "2,1.5")
    got = grid.project(field, view=(1, -2, 0.5), up=(0, 0, 1), look_at=(0.1, 0, 0),
                       extent=(2, 1.5), size=(24, 18), integrator=integrator,
                       absorption=absorption, kernel="scalar")
    assert np.array_equal(got, want, equal_nan=True)


def test_emission_absorption_stops_as_the_rust_command_line_does(rust_program, tmp_path):
    grid = hollow_grid()
    field, kappa = random_field(grid, 5), 20.0 * random_field(grid, 6)
    want = rust_image(rust_program, tmp_path, grid, field, kappa,
                      "--integrator", "emission-absorption", "--stop-below", "0.01",
                      "--view", "1,-2,0.5")
    kwargs = dict(view=(1, -2, 0.5), size=(24, 18), integrator="emission-absorption",
                  absorption=kappa, kernel="scalar")
    got = grid.project(field, stop_below=0.01, **kwargs)
    assert np.array_equal(got, want)
    # The lines that stopped left out at most the cutoff times the largest source f / k.
    full = grid.project(field, **kwargs)
    assert np.any(got != full)
    assert np.all((got <= full) & (full - got <= 0.01 * np.max(field / kappa)))


@pytest.mark.parametrize(
    "change, message",
    [
        (dict(field=np.ones((10, 6, 11))), r"field has shape \(10, 6, 11\)"),
        (dict(field=np.ones(720)), "field has shape"),
        (dict(field=np.full((9, 6, 12), np.nan)), "field"),
        (dict(integrator="emission-absorption"), "needs an absorption field"),
        (dict(absorption=np.ones((9, 6, 12))), "only for emission-absorption"),
        (dict(integrator="emission-absorption", absorption=-np.ones((9, 6, 12))), "absorption"),
        (dict(stop_below=0.5), "only for emission-absorption"),
        (dict(integrator="emission-absorption", absorption=np.ones((9, 6, 12)), stop_below=1.5),
         "cutoff"),
        (dict(integrator="emission-absorption", absorption=np.ones((9, 6, 12)),
              stop_below=np.nan), "cutoff"),
        (dict(integrator="median"), "unknown integrator"),
        (dict(kernel="gpu"), "unknown kernel"),
        (dict(view=(0, 0, 0)), "view"),
        (dict(view=(0, 1, 0), up=(0, 2, 0)), "up"),
        (dict(extent=0.0), "extent"),
        (dict(extent=(1, 2, 3)), "extent"),
        (dict(size=(0, 8)), "pixels|size"),
        (dict(look_at=(np.inf, 0, 0)), "finite"),
        (dict(eye=(0, 0, 5), view=(0, 0, 1)), "view is for orthographic cameras"),
        (dict(eye=(0, 0, 5), extent=2.0), "extent is for orthographic cameras"),
        (dict(fov_y=0.5), "fov_y is for pinhole cameras"),
        (dict(eye=(0, 0, 5), fov_y=np.pi), "field of view"),
        (dict(eye=(0, 0, 5), fov_y=0.0), "field of view"),
        (dict(eye=(0, 0, np.nan)), "finite"),
        (dict(eye=(0, 0)), "eye must have 3 elements"),
        (dict(eye=(0, 0, 0), look_at=(0, 0, 0)), "view"),
    ],
)
def test_bad_projections_raise_value_error(change, message):
    grid = hollow_grid()
    kwargs = dict(field=np.ones(grid.shape), size=(8, 8))
    kwargs.update(change)
    with pytest.raises(ValueError, match=message):
        grid.project(**kwargs)


def test_voxel_sum_counts_each_visit_once():
    # Four shells, no angular bins: a line at distance b in shell k visits shells k+1..3
    # twice (in and out) and shell k once.
    grid = st.SphericalGrid((0.0, 1.0, 4))
    size, extent = (16, 16), (2.0, 2.0)
    image = grid.project(np.ones(grid.shape), view=(2, 1, -1), size=size, extent=extent,
                         integrator="voxel-sum")
    b = impact(size, extent)
    k = np.floor(b * 4)
    assert np.array_equal(image, np.where(b < 1, 2 * (4 - k) - 1, 0.0))
    with pytest.raises(ValueError, match="field value at offset 2 is not finite"):
        grid.project(np.array([1.0, 1.0, np.inf, 1.0]).reshape(4, 1, 1), integrator="voxel-sum")


def pinhole_reference(grid, field, eye, look_at, fov_y, size):
    """The pinhole image by SPEC section 6's camera written out here, each pixel's ray
    walked with ``walk_many`` and ``field * dl`` added up along it."""
    eye, look_at = np.asarray(eye, float), np.asarray(look_at, float)
    (px, py) = size
    view = (look_at - eye) / np.linalg.norm(look_at - eye)
    right = np.cross(view, (0.0, 1.0, 0.0))
    right /= np.linalg.norm(right)
    up = np.cross(right, view)
    h = 2 * np.tan(fov_y / 2)
    w = h * px / py
    u = (np.arange(px) + 0.5 - px / 2) * (w / px)
    v = (py / 2 - np.arange(py) - 0.5) * (h / py)
    points = view + u[None, :, None] * right + v[:, None, None] * up
    directions = (points / np.linalg.norm(points, axis=-1, keepdims=True)).reshape(-1, 3)
    walks = grid.walk_many(eye, directions, kernel="scalar")
    assert not walks.errors
    dl = walks.t_exit - walks.t_enter
    values = field[tuple(walks.index.T)] * dl
    sums = np.add.reduceat(np.append(values, 0.0), walks.indptr[:-1])
    sums[walks.indptr[:-1] == walks.indptr[1:]] = 0.0
    return sums.reshape(py, px)


@pytest.mark.parametrize(
    "eye, look_at, fov_y",
    [
        ((0.3, -0.2, 0.1), (1.0, 0.5, 0.2), 1.2),  # inside the grid, looking outwards
        ((0.0, -0.6, 0.05), (0.0, 0.0, 0.0), 1.6),  # inside, across the hollow core
        ((0.4, -3.0, 1.0), (0.0, 0.0, 0.0), None),  # outside, the default field of view
    ],
)
def test_pinhole_images_are_the_cameras_rays_walked(eye, look_at, fov_y):
    grid = hollow_grid()
    field = random_field(grid, 7)
    kwargs = dict(eye=eye, look_at=look_at, size=(20, 14))
    if fov_y is not None:
        kwargs["fov_y"] = fov_y
    want = pinhole_reference(grid, field, eye, look_at, fov_y or np.radians(30.0), (20, 14))
    assert np.count_nonzero(want) > 100
    for kernel in ["scalar", "f64x8", "auto"]:
        got = grid.project(field, kernel=kernel, **kwargs)
        assert np.allclose(got, want, rtol=0, atol=1e-12 * want.max()), kernel
    got = grid.project(field, kernel="f32x8", **kwargs)
    assert np.allclose(got, want, rtol=0, atol=2e-5 * want.max())


def test_pinhole_images_equal_the_rust_program(rust_program, tmp_path):
    grid = hollow_grid()
    field = random_field(grid, 8)
    want = rust_image(rust_program, tmp_path, grid, field, None, "--eye", "0.3,-0.2,0.1",
                      "--look-at", "1,0.5,0.2", "--fov", "100", "--up", "0,0,1")
    got = grid.project(field, eye=(0.3, -0.2, 0.1), look_at=(1, 0.5, 0.2), up=(0, 0, 1),
                       fov_y=np.radians(100.0), size=(24, 18), kernel="scalar")
    assert np.allclose(got, want, rtol=0, atol=1e-12 * want.max())
    assert np.count_nonzero(want) > 200


def test_every_integrator_is_documented_and_rendered():
    grid = hollow_grid()
    field = random_field(grid, 9)
    doc = st.SphericalGrid.project.__doc__
    for name in st.INTEGRATORS:
        assert f'``"{name}"``' in doc, name
        absorption = field if name == "emission-absorption" else None
        image = grid.project(field, integrator=name, absorption=absorption, size=(8, 8))
        assert np.nanmax(image) > 0, name
    with pytest.raises(ValueError, match="expected one of: " + ", ".join(st.INTEGRATORS)):
        grid.project(field, integrator="median")
