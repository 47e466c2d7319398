"""Projections in image tiles on a Dask cluster of two worker processes: equal to the
single call bit for bit."""

import numpy as np
import pytest

pytest.importorskip("dask")
distributed = pytest.importorskip("distributed")

import spherical_traversal as st  # noqa: E402
from spherical_traversal import dask as st_dask  # noqa: E402


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    )
    with distributed.Client(cluster) as c:
        yield c
    cluster.close()


def scene():
    grid = st.SphericalGrid(np.geomspace(0.1, 1.0, 17), (0.0, np.pi, 8), (0.0, 2 * np.pi, 16))
    rng = np.random.default_rng(9)
    return grid, rng.uniform(0, 1, grid.shape), rng.uniform(0, 2, grid.shape).astype(np.float32)


def test_without_a_cluster_dasks_local_scheduler_runs_the_tiles():
    # Before the cluster fixture: no client is current.
    with pytest.raises(ValueError):
        distributed.get_client()
    grid, field, _ = scene()
    kwargs = dict(view=(0, 1, 1), size=(37, 29), integrator="max")
    # Edges off the 16-pixel tiles at this size: the default f64 kernel is exact anyway.
    assert st_dask.tile_edges(37, 4) == [0, 9, 18, 28, 37]
    want = grid.project(field, **kwargs)
    assert np.array_equal(st_dask.project(grid, field, tiles=(4, 3), **kwargs), want, equal_nan=True)


@pytest.mark.parametrize("kernel", ["auto", "f32x16"])
def test_tiles_on_a_cluster_equal_the_single_call(client, kernel):
    grid, field, kappa = scene()
    kwargs = dict(view=(1, -2, 0.5), size=(100, 70), kernel=kernel)
    want = grid.project(field, **kwargs)
    got = st_dask.project(grid, field, tiles=(3, 2), client=client, **kwargs)
    assert got.shape == (70, 100)
    assert np.array_equal(got, want)
    # Emission-absorption with its second field, and the current client found by itself.
    kwargs["integrator"] = "emission-absorption"
    want = grid.project(field, absorption=kappa, **kwargs)
    assert np.array_equal(st_dask.project(grid, field, absorption=kappa, **kwargs), want)


def test_tile_edges():
    assert st_dask.tile_edges(512, 4) == [0, 128, 256, 384, 512]
    assert st_dask.tile_edges(100, 3) == [0, 32, 64, 100]
    assert st_dask.tile_edges(5, 5) == [0, 1, 2, 3, 4, 5]
    with pytest.raises(ValueError, match="cannot split"):
        st_dask.tile_edges(4, 5)


def test_windows_are_made_by_project():
    grid, field, _ = scene()
    with pytest.raises(ValueError, match="windows"):
        st_dask.project(grid, field, window=((0, 1), (0, 1)))
