"""yt datasets with spherical cells, read as grids of this package.

Each block of a dataset becomes a piece: its cell edges on the grid's ``(r, theta, phi)``
(physics convention, centred on the origin), mapped from the dataset's own axes by yt's
definitions for its geometry, and its fields in that order. Every block's edges are checked
against the cells yt itself describes; whatever is not understood raises ``ValueError``.
"""

from __future__ import annotations

from typing import Callable, List, NamedTuple, Tuple

import numpy as np

from . import SphericalGrid


def code_length(ds, value, name):
    """``value`` (numbers in code units, ``(number, unit)``, or an array with units) in code
    length, as float64."""
    if isinstance(value, tuple) and len(value) == 2 and isinstance(value[1], str):
        value = ds.arr(value[0], value[1])
    if hasattr(value, "units"):
        # Through the dataset's registry: arrays made outside it (unyt's, yt's own
        # YTArray) know no code_length.
        value = ds.arr(np.asarray(value.d if hasattr(value, "d") else value), str(value.units))
        out = np.asarray(value.to("code_length").d, dtype=np.float64)
    else:
        out = np.asarray(value, dtype=np.float64)
    if not np.all(np.isfinite(out)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return out


class Axis(NamedTuple):
    """One of the grid's axes, read from one of the dataset's."""

    source: str
    """yt's axis (``r``, ``latitude``, ``depth``, ...)."""
    coordinate: Callable[[np.ndarray], np.ndarray]
    """The grid's coordinate (r, theta or phi) of yt's coordinate on that axis."""
    decreasing: bool
    """Whether the grid's coordinate decreases as yt's increases (its cells in reverse)."""


def _same(x):
    return x


def _colatitude(latitude):
    # yt's theta of a latitude in degrees; (90 - lat) / 180 keeps the poles at 0 and pi exactly.
    return (90.0 - latitude) / 180.0 * np.pi


def _longitude(longitude):
    return longitude / 180.0 * np.pi


# yt's names for its geometries' radial offset, what it means, and what yt takes without it.
_RADIUS_PARAMETERS = {
    "geographic": ("surface_height", "the radius of altitude 0", "0, the ground at the centre"),
    "internal_geographic": (
        "outer_radius",
        "the radius of depth 0",
        "the domain's largest depth, that depth at the centre",
    ),
}


def _radius_parameter(ds, source, geometry):
    """yt's radial offset of a geographic dataset (``ds.surface_height`` or
    ``ds.outer_radius``) in code length: refused where the dataset sets none (yt would fall
    back on a guess) or where the data object's field parameter says otherwise."""
    name, meaning, fallback = _RADIUS_PARAMETERS[geometry]
    value = getattr(ds, name, None)
    if value is None:
        raise ValueError(
            f"a {geometry} dataset's radius needs ds.{name} ({meaning}) and this one sets "
            f"none: set it, e.g. ds.{name} = ds.quan(6371, 'km') (yt's fallback, "
            f"{fallback}, is not assumed)"
        )
    if not hasattr(value, "units"):
        raise ValueError(
            f"ds.{name} must be a length with units, as yt's cell radii need "
            f"(e.g. ds.quan(6371, 'km')), got {value!r}"
        )
    out = float(code_length(ds, value, f"ds.{name}"))
    given = source.get_field_parameter(name) if hasattr(source, "get_field_parameter") else None
    if given is not None and float(code_length(ds, given, name)) != out:
        raise ValueError(
            f"the data object's field parameter {name} ({given!r}) is not ds.{name} "
            f"({value!r}), from which yt's cells take their radius: set ds.{name} instead"
        )
    return out


class Layout:
    """How a dataset's blocks map onto the grid's ``(r, theta, phi)``: yt's axis for each,
    by yt's definitions for the geometry (``spherical``: the same axes; ``geographic``:
    ``r = altitude + surface_height``, ``theta = 90 - latitude`` and ``phi = longitude`` in
    degrees; ``internal_geographic``: ``r = outer_radius - depth``)."""

    def __init__(self, ds, source):
        geometry = str(ds.geometry)
        if geometry == "spherical":
            axes = (Axis("r", _same, False), Axis("theta", _same, False),
                    Axis("phi", _same, False))
        elif geometry in _RADIUS_PARAMETERS:
            offset = _radius_parameter(ds, source, geometry)
            if geometry == "geographic":
                radial = Axis("altitude", lambda altitude: altitude + offset, False)
            else:
                radial = Axis("depth", lambda depth: offset - depth, True)
            axes = (radial, Axis("latitude", _colatitude, True),
                    Axis("longitude", _longitude, False))
        else:
            raise ValueError(
                f"the dataset's geometry is {geometry}: only spherical, geographic and "
                "internal_geographic datasets are read"
            )
        order = tuple(ds.coordinates.axis_order)
        if sorted(order) != sorted(axis.source for axis in axes):
            raise ValueError(f"axis order {order} is not a {geometry} dataset's")
        self.geometry = geometry
        self.axes = axes
        self.source_index = tuple(order.index(axis.source) for axis in axes)
        self._flips = tuple(k for k, axis in enumerate(axes) if axis.decreasing)

    def to_grid(self, values):
        """A block's array (yt's axis order) in the grid's ``(r, theta, phi)`` order."""
        out = np.transpose(values, self.source_index)
        return np.flip(out, self._flips) if self._flips else out


def _in_code_units(values):
    """A yt index field as float64: lengths in code length, angles as yt gives them."""
    if not values.units.is_dimensionless:
        values = values.to("code_length")
    return np.asarray(values.d, dtype=np.float64)


def edges(block, layout):
    """The block's cell edges on the grid's ``(r, theta, phi)``: uniform from its extent and
    cell count, or from its ``cell_widths`` where yt stretches its cells (the stream
    frontend's ``cell_widths=`` and Athena++'s non-uniform meshes). Checked against the
    centre and width yt itself gives every cell on each of its axes: a block whose cells are
    not what these edges say raises ``ValueError`` instead of being projected on an
    assumption. Uniform axes are ``(lo, hi, n)`` tuples, stretched ones arrays of edges."""
    from yt.data_objects.index_subobjects.grid_patch import AMRGridPatch

    if not isinstance(block, AMRGridPatch):
        raise ValueError(
            f"the dataset's blocks are {type(block).__name__}, not grid patches of cells "
            "between edges (the datasets this helper reads)"
        )
    lo, hi = block.LeftEdge.d, block.RightEdge.d
    shape = tuple(int(n) for n in block.ActiveDimensions)
    widths = getattr(block, "cell_widths", None)
    out = []
    for axis, k in zip(layout.axes, layout.source_index):
        name = axis.source
        extent = float(hi[k] - lo[k])
        tol = 1e-10 * max(abs(float(lo[k])), abs(float(hi[k])), extent)
        if widths is None:
            native = np.linspace(lo[k], hi[k], shape[k] + 1)
        else:
            w = np.asarray(widths[k], dtype=np.float64)
            if w.shape != (shape[k],) or not np.all(w > 0):
                raise ValueError(
                    f"block {block.id}: its {name} cell widths {w.shape} do not give "
                    f"{shape[k]} cells of positive width"
                )
            native = float(lo[k]) + np.concatenate([[0.0], np.cumsum(w)])
            if abs(native[-1] - hi[k]) > tol:
                raise ValueError(
                    f"block {block.id}: its {name} cell widths add up to "
                    f"{native[-1] - lo[k]!r}, its extent is {extent!r}"
                )
            native[0], native[-1] = lo[k], hi[k]
        centres = 0.5 * (native[:-1] + native[1:])
        line = [np.newaxis] * 3
        line[k] = slice(None)
        for field, want in ((name, centres), (f"d{name}", np.diff(native))):
            got = _in_code_units(block["index", field])
            if got.shape != shape or np.max(np.abs(got - want[tuple(line)])) > tol:
                raise ValueError(
                    f"block {block.id}: yt's {field} of its cells is not that of cells "
                    f"between its edges on {name} (a layout this helper does not understand)"
                )
        ends = axis.coordinate(np.array([lo[k], hi[k]], dtype=np.float64))
        if widths is None:
            out.append((float(ends.min()), float(ends.max()), shape[k]))
        else:
            mapped = axis.coordinate(native)
            out.append(mapped[::-1] if axis.decreasing else mapped)
    if out[0][0] < 0:
        raise ValueError(
            f"block {block.id}: its cells reach radius {out[0][0]!r}, below the centre "
            f"(yt's radius of its {layout.axes[0].source})"
        )
    return out


def edge_array(axis):
    """An axis of ``edges`` as an array of edges."""
    if isinstance(axis, tuple):
        lo, hi, n = axis
        return np.linspace(lo, hi, n + 1)
    return np.asarray(axis)


class Piece(NamedTuple):
    """A grid to walk: one block, or blocks tiling a product of edges."""

    edges: List
    """The grid's ``(r, theta, phi)`` edges, as ``SphericalGrid`` takes them."""
    values: Callable[[object], Tuple[np.ndarray, object]]
    """``values(name)``: the field ``name`` on the grid's cells, ``(array, units)``."""
    mask: np.ndarray
    """False where a finer block covers the cell (or the data object leaves it out)."""
    level: int
    """Its blocks' refinement level, the finest where several."""

    def grid(self):
        """The piece as a ``SphericalGrid``."""
        return SphericalGrid(*self.edges, convention="physics")


def blocks(data_source):
    """The dataset and ``(grid, mask)`` for every block of ``data_source`` (a dataset or a
    data object): ``mask`` is False where a finer block covers a cell."""
    source = data_source.all_data() if hasattr(data_source, "all_data") else data_source
    return source.ds, source, list(source.blocks)


def _reader(block, layout, source):
    """``values(name)`` of ``block``: the field in the grid's order and its units, computed
    with the data object's field parameters (as yt's own ``blocks`` does)."""
    parameters = getattr(source, "field_parameters", None) or {}

    def values(name):
        if parameters and hasattr(block, "_field_parameter_state"):
            with block._field_parameter_state(parameters):
                v = block[name]
        else:
            v = block[name]
        return np.asarray(layout.to_grid(v.d), dtype=np.float64), v.units

    return values


def pieces(block_list, layout, source=None):
    """The pieces of ``block_list`` (``(grid, mask)`` pairs) on ``layout``: one per block;
    or, where the blocks cover none of each other's cells and tile a product of edges (a
    dataset split into blocks, as ``nprocs=`` splits it), one for them all, so that a line
    lying in a plane between two blocks (each block's top edge is closed) is walked once,
    not once per block."""
    read = [
        (edges(block, layout), _reader(block, layout, source), layout.to_grid(mask), block)
        for block, mask in block_list
    ]
    if len(read) > 1 and all(np.all(mask) for _, _, mask, _ in read):
        tiled = _tiled(read)
        if tiled is not None:
            return [tiled]
    return [
        Piece(edges, values, mask, int(block.Level)) for edges, values, mask, block in read
    ]


def _merged(values, tol):
    """The sorted distinct values of ``values``, those within ``tol`` of the one before
    taken as that one (blocks' shared edges, computed apart, differ by ulps)."""
    values = np.sort(values)
    keep = np.concatenate([[True], np.diff(values) > tol])
    return values[keep]


def _tiled(read):
    """The blocks of ``read`` as one piece, if their edges tile a product of edges (every
    block's edges a run of the union's on each axis, to within ``1e-10`` of the union's
    extent, every cell of the product in exactly one block); else None."""
    arrays = [[edge_array(axis) for axis in edges] for edges, _, _, _ in read]
    union, tols = [], []
    for k in range(3):
        every = np.concatenate([a[k] for a in arrays])
        tols.append(1e-10 * float(np.max(np.abs(every))))
        union.append(_merged(every, tols[k]))
    boxes = []
    for a in arrays:
        box = []
        for k, tol in enumerate(tols):
            start = int(np.argmin(np.abs(union[k] - a[k][0])))
            stop = start + len(a[k]) - 1
            if stop >= len(union[k]) or np.max(np.abs(union[k][start:stop + 1] - a[k])) > tol:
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
        for box, (_, block_values, _, _) in zip(boxes, read):
            out[box], units = block_values(name)
        return out, units

    level = max(int(block.Level) for _, _, _, block in read)
    return Piece(list(union), values, np.ones(shape, dtype=bool), level)
