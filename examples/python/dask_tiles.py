"""A projection split into image tiles on a Dask cluster (here a local one of two worker
processes; pass a scheduler address to use a real cluster), put together into one image.

    python examples/python/dask_tiles.py [SCHEDULER_ADDRESS]
"""

import sys
import time

import numpy as np
from distributed import Client, LocalCluster

import spherical_traversal as st
from spherical_traversal import dask as st_dask

if __name__ == "__main__":
    grid = st.SphericalGrid(np.geomspace(0.05, 1.0, 129), (0.0, np.pi, 64), (0.0, 2 * np.pi, 128))
    rng = np.random.default_rng(1)
    r = np.sqrt(grid.radial_edges[1:] * grid.radial_edges[:-1])
    density = (r[:, None, None] ** -2 * rng.lognormal(0.0, 0.5, grid.shape)).astype(np.float32)
    kwargs = dict(view=(1.0, 0.4, 0.6), size=(1024, 1024), kernel="f32x16")
    if len(sys.argv) > 1:
        client = Client(sys.argv[1])
    else:
        client = Client(LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None))
    with client:
        start = time.perf_counter()
        image = st_dask.project(grid, density, tiles=(4, 4), client=client, **kwargs)
        tiled = time.perf_counter() - start
    start = time.perf_counter()
    single = grid.project(density, **kwargs)
    one = time.perf_counter() - start
    assert np.array_equal(image, single)
    print(f"16 tiles on the cluster: {tiled:.2f} s; one call here: {one:.2f} s; equal bit for bit")
