"""Projections split into image tiles computed on a Dask cluster: the way to use more
than one machine for one image."""

from __future__ import annotations

import numpy as np

__all__ = ["project", "tile_edges"]

# Tile edges on multiples of this many pixels keep every kernel's pixels exactly those of
# a whole render (the library walks an image in tiles of 16 x 16 pixels).
_ALIGN = 16


def tile_edges(pixels, tiles):
    """``tiles + 1`` edges splitting ``pixels`` into nearly equal parts on multiples of 16
    pixels where the image is large enough (else on any pixel)."""
    if tiles < 1 or tiles > pixels:
        raise ValueError(f"cannot split {pixels} pixels into {tiles} tiles")
    edges = np.linspace(0, pixels, tiles + 1)
    aligned = np.round(edges / _ALIGN).astype(int) * _ALIGN
    aligned[-1] = pixels
    if np.all(np.diff(aligned) > 0):
        return [int(e) for e in aligned]
    return [int(e) for e in np.round(edges).astype(int)]


def _tile(grid, field, absorption, window, kwargs):
    return grid.project(field, absorption=absorption, window=window, **kwargs)


def project(grid, field, *, tiles=(4, 4), client=None, absorption=None, **kwargs):
    """``grid.project(field, ...)`` in ``tiles = (columns, rows)`` image tiles, each a task on
    a Dask cluster, put together into one ``(PY, PX)`` image equal to the single call's.

    ``client`` is a ``dask.distributed.Client`` (default: the current one, or Dask's local
    scheduler when there is none). The grid and fields are sent to the workers once; every
    other keyword is ``SphericalGrid.project``'s. Each task uses its worker's threads
    (``threads``, default all its cores).
    """
    import dask

    if "window" in kwargs:
        raise ValueError("project makes the windows itself; pass the whole image's size")
    px, py = kwargs.get("size", (512, 512))
    cols, rows = tile_edges(px, tiles[0]), tile_edges(py, tiles[1])
    if client is None:
        try:
            from distributed import get_client

            client = get_client()
        except (ImportError, ValueError):
            client = None
    windows = [
        ((rows[j], rows[j + 1]), (cols[i], cols[i + 1]))
        for j in range(len(rows) - 1)
        for i in range(len(cols) - 1)
    ]
    if client is not None:
        grid_f, field_f, absorption_f = client.scatter(
            [grid, field, absorption], broadcast=True, hash=False
        )
        futures = [
            client.submit(_tile, grid_f, field_f, absorption_f, w, kwargs, pure=False)
            for w in windows
        ]
        parts = client.gather(futures)
    else:
        task = dask.delayed(_tile, pure=True)
        parts = dask.compute(*[task(grid, field, absorption, w, kwargs) for w in windows])
    image = np.empty((py, px))
    for ((r0, r1), (c0, c1)), part in zip(windows, parts):
        image[r0:r1, c0:c1] = part
    return image
