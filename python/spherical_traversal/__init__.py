"""Rays through spherical-coordinate voxel grids: walks and projections from NumPy.

- ``walk_spherical_volume``: the seed document's function, a drop-in for its Cython one.
- ``SphericalGrid``: a grid of radial shells x polar sections x azimuthal sections, with
  ``walk`` (one ray), ``walk_many`` (a batch, on all cores) and ``project`` (an image of a
  field integrated along lines of sight, parallel or from an eye).
- ``KERNELS`` and ``INTEGRATORS``: the names ``kernel=`` and ``integrator=`` take.

Bad input raises ``ValueError`` with the library's message; the interpreter is released
while rays are walked.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, List, NamedTuple, Tuple

import numpy as np

from . import _cpu

if TYPE_CHECKING:
    from . import _native
else:
    # The module compiled for this CPU's level where the wheel has one.
    _native = importlib.import_module(_cpu.module_name(), __name__)
KERNELS = _native.KERNELS
INTEGRATORS = _native.INTEGRATORS
walk_spherical_volume = _native.walk_spherical_volume

__all__ = ["INTEGRATORS", "KERNELS", "SphericalGrid", "Walk", "WalkMany", "walk_spherical_volume"]


class Walk(NamedTuple):
    """One ray's visits, in order along the ray."""

    index: np.ndarray
    """``(m, 3)`` uint32: ``(radial, polar, azimuthal)`` bin of each visit, radial 0 innermost."""
    t_enter: np.ndarray
    """``(m,)`` float64: where the ray enters each voxel (ray parameter ``t``)."""
    t_exit: np.ndarray
    """``(m,)`` float64: where it leaves."""


class WalkMany(NamedTuple):
    """Many rays' visits in compressed sparse rows: ray ``i``'s are ``indptr[i]:indptr[i + 1]``."""

    indptr: np.ndarray
    """``(n + 1,)`` int64 offsets into the visit arrays, starting at 0."""
    index: np.ndarray
    """``(m, 3)`` uint32: each visit's ``(radial, polar, azimuthal)`` bin."""
    t_enter: np.ndarray
    """``(m,)`` float64."""
    t_exit: np.ndarray
    """``(m,)`` float64."""
    errors: List[Tuple[int, str]]
    """``(ray, message)`` for every invalid ray (which has no visits), in ray order."""


class SphericalGrid(_native.SphericalGrid):
    """A spherical grid: radial shells x polar sections x azimuthal sections around ``center``.

    ``SphericalGrid(radial, polar=None, azimuthal=None, center=None, convention="physics",
    boundary_tie="above")``

    Each axis is an array of strictly increasing edges or a tuple ``(lo, hi, n)`` (``n`` an
    int) of ``n`` uniform bins; ``polar`` and ``azimuthal`` default to one bin over their
    whole range. ``convention="physics"``: polar angle theta from +z in ``[0, pi]``, azimuth
    phi from +x towards +y in ``[0, 2 pi)`` (yt's spherical geometry); ``"seed"``: the seed
    document's angles. ``boundary_tie`` is the bin of a ray lying in an angular boundary (a
    fan's half-plane, the equatorial plane, a cone through the centre): ``"above"`` it, the
    half-open rule every point follows, or ``"below"`` it, the seed's rule (which
    ``walk_spherical_volume`` follows unless given ``boundary_tie="above"``). Fields on the
    grid have shape ``grid.shape``, ``(n_radial, n_polar, n_azimuthal)``. Grids pickle.
    """

    __slots__ = ()

    def walk(self, origin, direction, t_begin=0.0, t_end=np.inf) -> Walk:
        """The voxels of the ray ``origin + t * direction``, ``t`` in ``[t_begin, t_end]``."""
        return Walk(*super().walk(origin, direction, t_begin, t_end))

    def walk_many(
        self, origins, directions, t_begin=0.0, t_end=np.inf, kernel="auto", threads=None
    ) -> WalkMany:
        """Walks many rays on ``threads`` threads (None: every core).

        ``origins`` and ``directions`` have shape ``(n, 3)`` (either may be one ``(3,)``
        vector for every ray); ``t_begin`` and ``t_end`` are numbers or ``(n,)`` arrays.
        ``kernel`` is one of ``KERNELS``: ``"auto"`` and the ``f64`` kernels give the scalar
        walker's visits bit for bit; ``f32x8`` and ``f32x16`` are faster, within the
        documented ``f32`` bound (``f64-runs`` and ``f32-runs``, built for images, walk as
        the packets of their precision).
        """
        return WalkMany(
            *super().walk_many(origins, directions, t_begin, t_end, kernel, threads)
        )

    def project(
        self,
        field,
        view=None,
        up=None,
        look_at=None,
        extent=None,
        size=(512, 512),
        integrator="sum",
        absorption=None,
        kernel="auto",
        threads=None,
        window=None,
        stop_below=0.0,
        eye=None,
        fov_y=None,
    ) -> np.ndarray:
        """An image of ``field`` integrated along every pixel's line of sight: ``(PY, PX)`` float64.

        ``field`` (and ``absorption``) have shape ``grid.shape``; ``float32`` arrays are used as
        they are, every other dtype as float64. The orthographic camera looks along ``view``
        (any length; default ``(0, 0, 1)``); ``up`` (default +y, or +x when the view is along
        y) sets the image's vertical; ``look_at`` (default the grid's centre) is the centre of
        the image, ``extent`` its world width and height (a number for a square; default the
        grid's outer diameter), ``size = (PX, PY)`` its pixels. Row 0 is at the top.

        With ``eye`` the camera is a pinhole one: every pixel sees the half-line from ``eye``
        through its point of an image plane facing ``look_at``, ``fov_y`` radians (default 30
        degrees) from the image's top edge to its bottom; ``view`` and ``extent`` are then
        not taken. ``eye`` may lie inside the grid (a view from within a disc, or from a
        planet's surface).

        ``integrator``, one of ``INTEGRATORS``, with ``dl`` the world length of each visit of
        the line:
        ``"sum"`` (the column, ``sum f dl``; 0 off the grid), ``"mean"`` (``sum f dl / sum
        dl``), ``"max"``, ``"min"`` (over the voxels the line passes; NaN off the grid), or
        ``"emission-absorption"`` (front to back: ``I += T f (1 - exp(-k dl)) / k``, ``T *=
        exp(-k dl)``, ``k`` the ``absorption`` field, at least 0), or ``"voxel-sum"`` (the
        values of the voxels the line visits added up without their lengths, yt's
        ``method="sum"``; with an ``f64`` kernel, as ``"auto"`` is).

        ``window=((row_start, row_stop), (col_start, col_stop))`` renders only those pixels
        of the image, each exactly as in the whole image (with every kernel when the edges
        are multiples of 16, with the ``f64`` kernels anywhere): ``spherical_traversal.dask``
        splits an image this way.

        ``stop_below`` (emission-absorption only, in ``[0, 1]``): a line stops once its
        transmittance ``T`` falls below it, leaving out at most ``T`` times the largest
        ``f / k`` behind; 0 (the default) runs every line to its end, exactly.

        ``kernel``, one of ``KERNELS``: ``"auto"`` is ``"f64-runs"`` for orthographic cameras
        and pinhole cameras outside the grid (each line's crossings in closed form, merged
        in lanes: within ``1e-12`` of the largest pixel of the scalar walker's image, the
        same voxels); ``"f32-runs"`` is the fastest (within ``2e-5``); ``"scalar"``,
        ``"f64x4"`` and ``"f64x8"`` give the scalar walker's image bit for bit. Pinhole
        cameras inside the grid take the packets of the kernel's precision.
        """
        return super().project(
            field, view, up, look_at, extent, size, integrator, absorption, kernel, threads,
            window, stop_below, eye, fov_y,
        )
