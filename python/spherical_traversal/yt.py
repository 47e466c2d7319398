"""Off-axis projections and straight sightlines of yt datasets with spherical cells.

yt's own plots raise ``NotImplementedError`` for spherical data, its
``yt.off_axis_projection`` treats ``(r, theta, phi)`` as ``(x, y, z)`` (a unit ball of
density 1 projects to about 1 at its centre, where the column is 2), and its ``ds.ray``
walks a straight line in ``(r, theta, phi)``, an arc in space. This module's
``off_axis_projection`` and ``ray`` have yt's names and arguments and walk the spherical
cells themselves, block by block: datasets with ``spherical``, ``geographic`` and
``internal_geographic`` geometry.
"""

from __future__ import annotations

import numpy as np

from . import _yt_blocks as read
from ._yt_blocks import code_length

__all__ = ["Ray", "off_axis_projection", "ray"]

_METHODS = ("integrate", "sum", "mip")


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


def _dataset(data_source):
    """The dataset and its blocks as pieces to walk; a data object that selects no cell
    raises ``ValueError``."""
    ds, source, blocks = read.blocks(data_source)
    layout = read.Layout(ds, source)
    if not blocks:
        raise ValueError("the data object selects no cells")
    return ds, read.pieces(blocks, layout, source)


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
    """Projects ``item`` of a yt dataset with spherical cells along ``normal_vector``: yt's
    ``off_axis_projection``, walking the dataset's spherical cells.

    ``data_source`` is a dataset (or a data object of one) with ``spherical``,
    ``geographic`` or ``internal_geographic`` geometry (any axis order), made of one block
    or many (each a sector of shells, possibly with a hollow core; cells covered by finer
    blocks are left out). ``center`` is the image's centre in Cartesian coordinates (code
    length, or an array with units), ``width`` the image's width (a number, ``(number,
    unit)``, or up to three values: width, height and a depth that is ignored, every line
    being integrated through the whole dataset), ``resolution`` an int or ``(nx, ny)``,
    ``north_vector`` the image's up (default: yt's choice).

    ``method``: ``"integrate"`` (the column ``sum f dl``, in the field's units times length;
    with ``weight``, ``sum f w dl / sum w dl``), ``"sum"`` (the values of the cells each line
    passes, added up without lengths) or ``"mip"`` (their maximum). Returns an ``ImageArray``
    of shape ``(nx, ny)`` indexed as yt's: ``[i, j]`` with ``i`` along yt's east vector and
    ``j`` along north; lines that miss the dataset are 0 (NaN for ``mip`` and weighted
    integrals). ``kernel`` and ``threads`` are as in ``SphericalGrid.project``.
    """
    from yt.data_objects.image_array import ImageArray

    ds, pieces = _dataset(data_source)
    if method not in _METHODS:
        raise ValueError(f"method must be one of {_METHODS}, got {method!r}")
    if weight is not None and method != "integrate":
        raise ValueError("a weight is only for method='integrate'")
    center = code_length(ds, center, "center")
    if center.shape != (3,):
        raise ValueError(f"center must be a 3-vector, got {center!r}")
    width = np.atleast_1d(code_length(ds, width, "width"))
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
    if method == "mip":
        # Cells left out (covered by finer blocks, or outside the data object) take the
        # smallest value kept anywhere, so that they never win a line that meets a kept
        # cell; a line meeting none is NaN (the mask's own maximum along it is 0).
        fields = [piece.values(item) for piece in pieces]
        kept = [f[piece.mask] for (f, _), piece in zip(fields, pieces) if piece.mask.any()]
        floor = min((k.min() for k in kept), default=0.0)
        hit = None
        for piece, (field, units) in zip(pieces, fields):
            grid = piece.grid()
            image = grid.project(np.where(piece.mask, field, floor), integrator="max", **camera)
            met = grid.project(piece.mask.astype(np.float64), integrator="max", **camera)
            total = image if total is None else np.fmax(total, image)
            hit = met if hit is None else np.fmax(hit, met)
        total = np.where(hit > 0, total, np.nan)
    else:
        for piece in pieces:
            grid, mask = piece.grid(), piece.mask
            field, units = piece.values(item)
            if weight is not None:
                w = piece.values(weight)[0] * mask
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


class Ray:
    """The cells a straight segment passes in a yt dataset with spherical cells, in order
    along it: what yt's ``ds.ray`` gives, for the straight line.

    ``ray[field]`` is the field's value in each cell (any field yt has on the blocks,
    ``("index", "r")`` and the other cell coordinates included), ``ray["t"]`` where the
    segment enters each cell and ``ray["dts"]`` the fraction of the segment inside it (both
    as fractions of the segment, from 0 at ``start_point`` to 1 at ``end_point``), so that
    ``(ray[field] * ray["dts"]).sum() * ray.length`` is the field's column along the
    segment. ``len(ray)`` is the number of cells.
    """

    def __init__(self, ds, start, end, pieces, cells):
        self.ds = ds
        self.start_point = ds.arr(start, "code_length")
        """The segment's start, Cartesian, in code length."""
        self.end_point = ds.arr(end, "code_length")
        """Its end."""
        self.vec = self.end_point - self.start_point
        """``end_point - start_point``."""
        self.length = ds.quan(float(np.linalg.norm(end - start)), "code_length")
        """The segment's length, in code length."""
        t_enter = np.concatenate([t for _, t, _ in cells])
        order = np.argsort(t_enter, kind="stable")
        self._t_enter = t_enter[order]
        self._t_exit = np.concatenate([t for _, _, t in cells])[order]
        rank = np.empty_like(order)
        rank[order] = np.arange(len(order))
        bounds = np.cumsum([0] + [len(t) for _, t, _ in cells])
        # For each piece: where its cells go along the ray, and their indices on its grid.
        self._cells = [
            (piece, rank[lo:hi], tuple(index.astype(np.intp).T))
            for piece, (index, _, _), lo, hi in zip(pieces, cells, bounds[:-1], bounds[1:])
        ]
        self._fields = {}

    def __len__(self):
        return len(self._t_enter)

    def __getitem__(self, key):
        if key == "t":
            return self.ds.arr(self._t_enter.copy(), "dimensionless")
        if key == "dts":
            return self.ds.arr(self._t_exit - self._t_enter, "dimensionless")
        if key not in self._fields:
            out, units = np.empty(len(self)), None
            for piece, rows, index in self._cells:
                if len(rows) or units is None:
                    # A ray of no cells still checks the field and takes its units.
                    values, units = piece.values(key)
                    out[rows] = values[index]
            self._fields[key] = self.ds.arr(out, units)
        return self._fields[key]

    def __repr__(self):
        return (f"Ray({self.start_point!r} -> {self.end_point!r}, {len(self)} cells, "
                f"length {self.length!r})")


def _covered(starts, ends, a, b):
    """How much of each ``[a, b]`` the disjoint sorted intervals ``[starts, ends]`` cover."""
    if len(starts) == 0:
        return np.zeros_like(a)
    before = np.concatenate([[0.0], np.cumsum(ends - starts)])

    def up_to(x):
        i = np.searchsorted(starts, x, side="right") - 1
        inside = np.clip(x - starts[np.maximum(i, 0)], 0.0, (ends - starts)[np.maximum(i, 0)])
        return np.where(i < 0, 0.0, before[np.maximum(i, 0)] + inside)

    return up_to(b) - up_to(a)


def ray(data_source, start_point, end_point):
    """The cells of the straight segment from ``start_point`` to ``end_point`` (Cartesian,
    code length or arrays with units) in a yt dataset with spherical cells, in order along
    it, as a ``Ray`` (yt's ``ds.ray``, whose segment is a line in ``(r, theta, phi)``).

    Datasets and refusals are ``off_axis_projection``'s. Where blocks overlap, each stretch
    of the segment takes the finest cell covering it (cells covered by finer blocks are left
    out); a stretch in a boundary shared by two blocks (the segment lying in it) takes the
    cell of one of them, finer first. Stretches of no length (the segment touching a cell)
    are left out; parts outside the dataset have no cells.
    """
    ds, pieces = _dataset(data_source)
    start = code_length(ds, start_point, "start_point")
    end = code_length(ds, end_point, "end_point")
    if start.shape != (3,) or end.shape != (3,):
        raise ValueError(f"start_point and end_point must be 3-vectors, got "
                         f"{start_point!r} and {end_point!r}")
    if np.array_equal(start, end):
        raise ValueError(f"start_point and end_point are the same point, {start_point!r}")
    found = []
    for piece in pieces:
        walk = piece.grid().walk(start, end - start, 0.0, 1.0)
        keep = piece.mask[tuple(walk.index.T)] & (walk.t_exit > walk.t_enter)
        found.append((walk.index[keep], walk.t_enter[keep], walk.t_exit[keep]))
    return Ray(ds, start, end, pieces, _finest(found, [piece.level for piece in pieces]))


def _finest(found, levels):
    """``found`` (each piece's ``(index, t_enter, t_exit)``) without the cells whose stretch
    is more than half covered by cells of pieces before them, finer pieces first: where two
    pieces' cells cover one stretch (the segment lying in a boundary between them), one is
    kept."""
    starts, ends = np.empty(0), np.empty(0)
    out = list(found)
    for p in sorted(range(len(found)), key=lambda p: -levels[p]):
        index, t_enter, t_exit = found[p]
        fresh = _covered(starts, ends, t_enter, t_exit) < 0.5 * (t_exit - t_enter)
        out[p] = (index[fresh], t_enter[fresh], t_exit[fresh])
        starts = np.concatenate([starts, t_enter[fresh]])
        ends = np.concatenate([ends, t_exit[fresh]])
        order = np.argsort(starts, kind="stable")
        starts, ends = starts[order], ends[order]
    return out
