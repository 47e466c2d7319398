"""Single and batch walks: equal to each other, to the Rust program bit for bit, and
every bad input an error."""

import pickle
import subprocess

import numpy as np
import pytest

import spherical_traversal as st

F64_KERNELS = ["auto", "scalar", "f64x4", "f64x8"]


def physics_grid():
    radial = np.concatenate([[0.2], np.geomspace(0.25, 1.0, 12)])
    return st.SphericalGrid(radial, (0.0, np.pi, 9), (0.0, 2 * np.pi, 16))


def random_rays(n, seed=7):
    """Rays aimed at the grid: origins on a sphere of radius 2 (a fifth inside, radius 0.6),
    directions towards a random point near the centre."""
    rng = np.random.default_rng(seed)
    u = rng.normal(size=(n, 3))
    origins = 2.0 * u / np.linalg.norm(u, axis=1, keepdims=True)
    origins[: n // 5] *= 0.3
    targets = rng.uniform(-0.8, 0.8, size=(n, 3))
    return origins, targets - origins


def test_walk_many_equals_walk_ray_by_ray():
    grid = physics_grid()
    origins, directions = random_rays(300)
    for kernel in F64_KERNELS:
        many = grid.walk_many(origins, directions, kernel=kernel, threads=2)
        assert many.errors == []
        for i in range(len(origins)):
            one = grid.walk(origins[i], directions[i])
            rows = slice(many.indptr[i], many.indptr[i + 1])
            assert np.array_equal(many.index[rows], one.index), (kernel, i)
            assert np.array_equal(many.t_enter[rows], one.t_enter), (kernel, i)
            assert np.array_equal(many.t_exit[rows], one.t_exit), (kernel, i)


def test_csr_shapes_and_dtypes():
    grid = physics_grid()
    origins, directions = random_rays(50)
    many = grid.walk_many(origins, directions)
    m = many.indptr[-1]
    assert many.indptr.shape == (51,) and many.indptr.dtype == np.int64 and many.indptr[0] == 0
    assert np.all(np.diff(many.indptr) >= 0)
    assert many.index.shape == (m, 3) and many.index.dtype == np.uint32
    assert many.t_enter.shape == many.t_exit.shape == (m,)
    assert many.t_enter.dtype == many.t_exit.dtype == np.float64
    assert np.all(many.t_exit > many.t_enter)
    assert np.all(many.index < np.array(grid.shape))


def chords(many):
    """Each ray's length inside the grid: the sum of its visits' lengths."""
    total = np.concatenate([[0.0], np.cumsum(many.t_exit - many.t_enter)])
    return total[many.indptr[1:]] - total[many.indptr[:-1]]


def test_f32_kernels_are_close_to_the_reference():
    grid = physics_grid()
    origins, directions = random_rays(300)
    want = grid.walk_many(origins, directions, kernel="scalar")
    for kernel in ["f32x8", "f32x16"]:
        got = grid.walk_many(origins, directions, kernel=kernel)
        # Voxel lists may differ at near-ties; chords agree to the f32 bound.
        assert np.allclose(chords(got), chords(want), rtol=1e-4, atol=1e-5), kernel
        same = np.diff(got.indptr) == np.diff(want.indptr)
        assert same.mean() > 0.9, kernel


def test_inputs_of_any_dtype_and_layout_give_the_same_walks():
    grid = physics_grid()
    origins, directions = random_rays(64)
    want = grid.walk_many(origins, directions)
    strided = np.repeat(origins, 2, axis=0)[::2]
    fortran = np.asfortranarray(directions)
    assert not strided.flags.c_contiguous and not fortran.flags.c_contiguous
    got = grid.walk_many(strided, fortran)
    assert all(np.array_equal(a, b) for a, b in zip(got[:4], want[:4]))
    # float32 inputs are the same numbers in float64.
    o32, d32 = origins.astype(np.float32), directions.astype(np.float32)
    got = grid.walk_many(o32, d32)
    want = grid.walk_many(o32.astype(np.float64), d32.astype(np.float64))
    assert all(np.array_equal(a, b) for a, b in zip(got[:4], want[:4]))


def test_misaligned_arrays_give_the_same_walks_and_grids(misaligned):
    grid = physics_grid()
    origins, directions = random_rays(64)
    want = grid.walk_many(origins, directions)
    got = grid.walk_many(misaligned(origins), misaligned(directions), misaligned(np.zeros(64)))
    assert all(np.array_equal(a, b) for a, b in zip(got[:4], want[:4]))
    one = grid.walk(misaligned(origins[3]), misaligned(directions[3]))
    assert all(np.array_equal(a, b) for a, b in zip(one, grid.walk(origins[3], directions[3])))
    copy = st.SphericalGrid(misaligned(grid.radial_edges), (0.0, np.pi, 9), (0.0, 2 * np.pi, 16))
    assert np.array_equal(copy.radial_edges, grid.radial_edges)


def test_one_vector_and_per_ray_times_broadcast():
    grid = physics_grid()
    origins, _ = random_rays(20)
    t_end = np.linspace(0.5, 3.0, 20)
    many = grid.walk_many(origins, [0.1, 0.2, -1.0], t_begin=0.25, t_end=t_end)
    for i in range(20):
        one = grid.walk(origins[i], [0.1, 0.2, -1.0], 0.25, t_end[i])
        rows = slice(many.indptr[i], many.indptr[i + 1])
        assert np.array_equal(many.t_exit[rows], one.t_exit)


def test_bad_rays_are_listed_and_the_others_walked():
    grid = physics_grid()
    origins, directions = random_rays(8)
    t_begin, t_end = np.zeros(8), np.full(8, np.inf)
    origins[1, 0] = np.nan
    directions[3] = np.inf
    directions[4] = 0.0
    t_begin[5], t_end[5] = 2.0, 1.0
    t_begin[6] = np.nan
    many = grid.walk_many(origins, directions, t_begin=t_begin, t_end=t_end)
    assert [i for i, _ in many.errors] == [1, 3, 4, 5, 6]
    messages = dict(many.errors)
    assert "origin" in messages[1] and "direction" in messages[3]
    assert "zero" in messages[4] and "t_end" in messages[5] and "t_begin" in messages[6]
    for i in range(8):
        count = many.indptr[i + 1] - many.indptr[i]
        if i in messages:
            assert count == 0
        else:
            assert count == len(grid.walk(origins[i], directions[i]).index)


@pytest.mark.parametrize(
    "origins, directions, t_end, message",
    [
        (np.zeros((4, 2)), np.ones((4, 3)), np.inf, "origins must have shape"),
        (np.zeros((4, 3)), np.ones((5, 3)), np.inf, "directions has 5 rays"),
        (np.zeros((4, 3)), np.ones((4, 3)), np.ones(3), "t_end has 3 rays"),
        (np.zeros((4, 3)), np.ones((4, 3)), np.ones((4, 1)), "t_end must be a number"),
    ],
)
def test_bad_batch_shapes_raise_value_error(origins, directions, t_end, message):
    with pytest.raises(ValueError, match=message):
        physics_grid().walk_many(origins, directions, t_end=t_end)


def test_bad_single_rays_and_options_raise_value_error():
    grid = physics_grid()
    with pytest.raises(ValueError, match="origin must be finite"):
        grid.walk([np.nan, 0, 0], [1, 0, 0])
    with pytest.raises(ValueError, match="direction must have 3 elements"):
        grid.walk([0, 0, 0], [1, 0])
    with pytest.raises(ValueError, match="unknown kernel"):
        grid.walk_many(np.zeros((1, 3)), [1, 0, 0], kernel="f16x32")


@pytest.mark.parametrize(
    "args, kwargs, message",
    [
        (((1.0, 0.0, 4),), {}, "strictly increasing"),
        (([0.0, 0.5, 0.4],), {}, "strictly increasing"),
        (((0.0, 1.0, 4), (0.0, 4.0, 3)), {}, "polar"),
        (((0.0, 1.0, 4),), {"convention": "cartesian"}, "unknown convention"),
        (((0.0, 1.0, 4),), {"center": (0.0, np.inf, 0.0)}, "centre|center"),
        (("edges",), {}, "edges"),
    ],
)
def test_bad_grids_raise_value_error(args, kwargs, message):
    with pytest.raises(ValueError, match=message):
        st.SphericalGrid(*args, **kwargs)


def test_grids_pickle():
    grid = st.SphericalGrid(
        [0.1, 0.3, 1.0], (0.0, np.pi, 4), None, center=(1.0, 2.0, 3.0), convention="physics"
    )
    copy = pickle.loads(pickle.dumps(grid))
    assert isinstance(copy, st.SphericalGrid)
    assert copy.shape == grid.shape == (2, 4, 1) and copy.center == (1.0, 2.0, 3.0)
    for name in ["radial_edges", "polar_edges", "azimuthal_edges"]:
        assert np.array_equal(getattr(copy, name), getattr(grid, name))
    one, two = grid.walk([-1, 2, 3], [1, 0, 0.01]), copy.walk([-1, 2, 3], [1, 0, 0.01])
    assert all(np.array_equal(a, b) for a, b in zip(one, two))


def test_walks_equal_the_rust_command_line(rust_program):
    grid = physics_grid()
    origins, directions = random_rays(200)
    edges = ",".join(repr(float(e)) for e in grid.radial_edges)
    lines = "".join(
        " ".join(repr(float(x)) for x in (*o, *d, 0.0)) + " inf\n"
        for o, d in zip(origins, directions)
    )
    out = subprocess.run(
        [*rust_program("walk"), "--convention", "physics", "--radial-edges", edges,
         "--polar", f"0,{np.pi!r},9", "--azimuthal", f"0,{2 * np.pi!r},16"],
        input=lines, capture_output=True, text=True, check=True,
    ).stdout.splitlines()
    many = grid.walk_many(origins, directions)
    assert len(out) == len(origins)
    for i, line in enumerate(out):
        visits = [v.split(",") for v in line.split()]
        rows = slice(many.indptr[i], many.indptr[i + 1])
        assert many.index[rows].tolist() == [[int(x) for x in v[:3]] for v in visits]
        assert many.t_enter[rows].tolist() == [float(v[3]) for v in visits]
        assert many.t_exit[rows].tolist() == [float(v[4]) for v in visits]


def test_batch_visits_are_read_only_views_that_keep_their_buffer():
    grid = physics_grid()
    origins, directions = random_rays(40)
    many = grid.walk_many(origins, directions)
    want = [a.copy() for a in many[1:4]]
    index, t_enter, t_exit = many.index, many.t_enter, many.t_exit
    del many, grid
    for a in (index, t_enter, t_exit):
        assert not a.flags.writeable
        with pytest.raises(ValueError):
            a.flags.writeable = True
    with pytest.raises(ValueError):
        t_enter[0] = 1.0
    # The arrays still read the visits after the result that made them is gone.
    assert all(np.array_equal(a, b) for a, b in zip((index, t_enter, t_exit), want))
    assert np.array_equal(np.ascontiguousarray(index), want[0])


def longest_pause_of_python_while(call):
    """Runs ``call`` in a thread and returns (its duration, the longest time this thread's
    Python loop waited between two iterations meanwhile)."""
    import threading
    import time

    done = threading.Event()
    span = {}

    def work():
        start = time.perf_counter()
        call()
        span["call"] = time.perf_counter() - start
        done.set()

    worker = threading.Thread(target=work)
    last, longest = time.perf_counter(), 0.0
    worker.start()
    while not done.is_set():
        now = time.perf_counter()
        longest, last = max(longest, now - last), now
    worker.join()
    return span["call"], longest


def test_the_interpreter_is_released_while_rays_are_walked():
    grid = st.SphericalGrid((0.0, 1.0, 64), (0.0, np.pi, 64), (0.0, 2 * np.pi, 64))
    origins, directions = random_rays(40_000)
    field = np.ones(grid.shape)
    for call in (
        lambda: grid.walk_many(origins, directions, threads=1),
        lambda: grid.project(field, size=(384, 384), threads=1),
    ):
        duration, pause = longest_pause_of_python_while(call)
        # Holding the interpreter, the call would stop this thread for all of its duration.
        assert duration > 0.05 and pause < duration / 3, (duration, pause)
