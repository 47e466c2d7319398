"""Off-axis projections of yt datasets with spherical geometry.

yt's own plots raise ``NotImplementedError`` for spherical data, and its
``yt.off_axis_projection`` treats ``(r, theta, phi)`` as ``(x, y, z)``: a unit ball of
density 1 projects to about 1 at its centre, where the column is 2. This module's
``off_axis_projection`` has yt's name and arguments and walks the spherical cells
themselves, block by block.
"""

from __future__ import annotations

import numpy as np

from . import SphericalGrid

__all__ = ["off_axis_projection"]

_METHODS = ("integrate", "sum", "mip")


def _code_length(ds, value, name):
    """``value`` (numbers in code units, ``(number, unit)``, or an array with units) in code
    length, as float64."""
    if isinstance(value, tuple) and len(value) == 2 and isinstance(value[1], str):
        value = ds.quan(value[0], value[1])
    if hasattr(value, "units"):
        return np.asarray(value.to("code_length").d, dtype=np.float64)
    out = np.asarray(value, dtype=np.float64)
    if not np.all(np.isfinite(out)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return out


def _orientation(normal_vector, north_vector):
    """The unit line of sight and the image's up, as yt's ``Orientation`` chooses them."""
    normal = np.asarray(normal_vector, dtype=np.float64)
    length = np.linalg.norm(normal)
    if normal.shape != (3,) or not np.isfinite(length) or length == 0:
        raise ValueError(f"normal_vector must be a non-zero 3-vector, got {normal_vector!r}")
    normal = normal / length
    if north_vector is None:
        vecs = np.identity(3)
        ax = np.cross(normal, vecs).sum(axis=1).argmax()
        east = np.cross(vecs[ax], normal)
        north = np.cross(normal, east)
    else:
        north = np.asarray(north_vector, dtype=np.float64)
        if north.shape != (3,) or not np.all(np.isfinite(north)):
            raise ValueError(f"north_vector must be a finite 3-vector, got {north_vector!r}")
        north = north - np.dot(north, normal) * normal
        if np.linalg.norm(north) <= 1e-12 * np.linalg.norm(north_vector):
            raise ValueError("normal_vector and north_vector cannot be aligned")
    return normal, north / np.linalg.norm(north)


def _edges(block, axes):
    """The block's cell edges on each of ``axes`` (yt's ``(r, theta, phi)``): uniform from its
    extent and cell count, or from its ``cell_widths`` where yt stretches its cells (the
    stream frontend's ``cell_widths=`` and Athena++'s non-uniform meshes). Checked against
    the cell centres and widths yt itself gives every cell: a block whose cells are not
    what these edges say raises ``ValueError`` instead of being projected on an assumption.
    Uniform axes are ``(lo, hi, n)`` tuples, stretched ones arrays of edges."""
    lo, hi = block.LeftEdge.d, block.RightEdge.d
    shape = tuple(int(n) for n in block.ActiveDimensions)
    widths = getattr(block, "cell_widths", None)
    out = []
    for k, axis in enumerate(axes):
        extent = float(hi[k] - lo[k])
        tol = 1e-10 * max(abs(float(lo[k])), abs(float(hi[k])), extent)
        if widths is None:
            edges = np.linspace(lo[k], hi[k], shape[k] + 1)
            out.append((float(lo[k]), float(hi[k]), shape[k]))
        else:
            w = np.asarray(widths[k], dtype=np.float64)
            if w.shape != (shape[k],) or not np.all(w > 0):
                raise ValueError(
                    f"block {block.id}: its {axis} cell widths {w.shape} do not give "
                    f"{shape[k]} cells of positive width"
                )
            edges = float(lo[k]) + np.concatenate([[0.0], np.cumsum(w)])
            if abs(edges[-1] - hi[k]) > tol:
                raise ValueError(
                    f"block {block.id}: its {axis} cell widths add up to "
                    f"{edges[-1] - lo[k]!r}, its extent is {extent!r}"
                )
            edges[0], edges[-1] = lo[k], hi[k]
            out.append(edges)
        centres = 0.5 * (edges[:-1] + edges[1:])
        line = [np.newaxis] * 3
        line[k] = slice(None)
        for name, want in ((axis, centres), (f"d{axis}", np.diff(edges))):
            got = np.asarray(block["index", name].d, dtype=np.float64)
            if got.shape != shape or np.max(np.abs(got - want[tuple(line)])) > tol:
                raise ValueError(
                    f"block {block.id}: yt's {name} of its cells is not that of cells "
                    f"between its edges on {axis} (a layout this helper does not understand)"
                )
    return out


_AXES = ("r", "theta", "phi")


def _edge_array(axis):
    """An axis of ``_edges`` as an array of edges."""
    if isinstance(axis, tuple):
        lo, hi, n = axis
        return np.linspace(lo, hi, n + 1)
    return np.asarray(axis)


def _pieces(blocks):
    """``(edges, values, mask)`` for each grid to project: ``values(name)`` gives the field
    ``name`` on it as ``(array, units)``. One piece per block; or, where the blocks cover none
    of each other's cells and tile a product of edges (a dataset split into blocks, as
    ``nprocs=`` splits it), one piece for them all, so that a line lying in a plane between
    two blocks (each block's top edge is closed) is walked once, not once per block."""
    pieces = [(_edges(block, _AXES), block, mask) for block, mask in blocks]
    if len(pieces) > 1 and all(np.all(mask) for _, _, mask in pieces):
        tiled = _tiled(pieces)
        if tiled is not None:
            return [tiled]

    def values_of(block):
        def values(name):
            values = block[name]
            return np.asarray(values.d, dtype=np.float64), values.units

        return values

    return [(edges, values_of(block), mask) for edges, block, mask in pieces]


def _tiled(pieces):
    """The blocks of ``pieces`` as one piece, if their edges tile a product of edges (every
    block's edges a run of the union's on each axis, every cell of the product in exactly
    one block); else None."""
    arrays = [[_edge_array(axis) for axis in edges] for edges, _, _ in pieces]
    union = [np.unique(np.concatenate([a[k] for a in arrays])) for k in range(3)]
    boxes = []
    for a in arrays:
        box = []
        for k in range(3):
            start = int(np.searchsorted(union[k], a[k][0]))
            stop = start + len(a[k]) - 1
            if stop >= len(union[k]) or not np.array_equal(union[k][start:stop + 1], a[k]):
                return None
            box.append(slice(start, stop))
        boxes.append(tuple(box))
    shape = tuple(len(u) - 1 for u in union)
    cover = np.zeros(shape, dtype=np.int64)
    for box in boxes:
        cover[box] += 1
    if not np.all(cover == 1):
        return None

    def values(name):
        out = np.empty(shape)
        units = None
        for box, (_, block, _) in zip(boxes, pieces):
            v = block[name]
            out[box], units = v.d, v.units
        return out, units

    return list(union), values, np.ones(shape, dtype=bool)


def _blocks(data_source):
    """``(grid, mask)`` for every block: ``mask`` is False where a finer block covers a cell."""
    source = data_source.all_data() if hasattr(data_source, "all_data") else data_source
    return source.ds, list(source.blocks)


def off_axis_projection(
    data_source,
    center,
    normal_vector,
    width,
    resolution,
    item,
    weight=None,
    north_vector=None,
    method="integrate",
    kernel="auto",
    threads=None,
):
    """Projects ``item`` of a spherical yt dataset along ``normal_vector``: yt's
    ``off_axis_projection``, walking the dataset's spherical cells.

    ``data_source`` is a dataset (or a data object of one) with ``geometry="spherical"``
    and yt's axis order ``(r, theta, phi)``, made of one block or many (each a sector of
    shells, possibly with a hollow core; cells covered by finer blocks are left out).
    ``center`` is the image's centre in Cartesian coordinates (code length, or an array
    with units), ``width`` the image's width (a number, ``(number, unit)``, or up to three
    values: width, height and a depth that is ignored, every line being integrated through
    the whole dataset), ``resolution`` an int or ``(nx, ny)``, ``north_vector`` the image's
    up (default: yt's choice).

    ``method``: ``"integrate"`` (the column ``sum f dl``, in the field's units times length;
    with ``weight``, ``sum f w dl / sum w dl``), ``"sum"`` (the values of the cells each line
    passes, added up without lengths) or ``"mip"`` (their maximum). Returns an ``ImageArray``
    of shape ``(nx, ny)`` indexed as yt's: ``[i, j]`` with ``i`` along yt's east vector and
    ``j`` along north; lines that miss the dataset are 0 (NaN for ``mip`` and weighted
    integrals). ``kernel`` and ``threads`` are as in ``SphericalGrid.project``.
    """
    from yt.data_objects.image_array import ImageArray

    ds, blocks = _blocks(data_source)
    if str(ds.geometry) != "spherical":
        raise ValueError(f"the dataset's geometry is {ds.geometry!s}, not spherical")
    if tuple(ds.coordinates.axis_order) != ("r", "theta", "phi"):
        raise ValueError(f"axis order {ds.coordinates.axis_order} is not (r, theta, phi)")
    if method not in _METHODS:
        raise ValueError(f"method must be one of {_METHODS}, got {method!r}")
    if weight is not None and method != "integrate":
        raise ValueError("a weight is only for method='integrate'")
    center = _code_length(ds, center, "center")
    if center.shape != (3,):
        raise ValueError(f"center must be a 3-vector, got {center!r}")
    width = np.atleast_1d(_code_length(ds, width, "width"))
    if width.shape not in ((1,), (2,), (3,)):
        raise ValueError(f"width must be a number or up to three numbers, got {width!r}")
    extent = (float(width[0]), float(width[1] if len(width) > 1 else width[0]))
    nx, ny = (resolution, resolution) if np.isscalar(resolution) else tuple(resolution)
    normal, north = _orientation(normal_vector, north_vector)
    camera = dict(
        view=normal, up=north, look_at=center, extent=extent, size=(int(nx), int(ny)),
        kernel=kernel, threads=threads,
    )

    integrator = {"integrate": "sum", "sum": "voxel-sum", "mip": "max"}[method]
    total = weights = None
    units = None
    for edges, values, mask in _pieces(blocks):
        grid = SphericalGrid(*edges, convention="physics")
        field, units = values(item)
        if method == "mip":
            # Covered cells never win: they take the block's smallest value.
            field = np.where(mask, field, field.min())
            image = grid.project(field, integrator="max", **camera)
            total = image if total is None else np.fmax(total, image)
            continue
        if weight is not None:
            w = values(weight)[0] * mask
            field = field * w
            image_w = grid.project(w, integrator="sum", **camera)
            weights = image_w if weights is None else weights + image_w
        image = grid.project(field * mask, integrator=integrator, **camera)
        total = image if total is None else total + image

    if weight is not None:
        with np.errstate(invalid="ignore", divide="ignore"):
            total = np.where(weights > 0, total / weights, np.nan)
    image = ds.arr(total[::-1, ::-1].T.copy(), units)
    if method == "integrate" and weight is None:
        image = image * ds.quan(1.0, "code_length").in_units(ds.unit_system["length"])
    return ImageArray(
        image, units=image.units, registry=ds.unit_registry, info={"imtype": "rendering"}
    )
