"""yt datasets and closed forms shared by the yt tests."""

import numpy as np
import yt

yt.set_log_level(50)
BBOX = np.array([[0.0, 1.0], [0.0, np.pi], [0.0, 2 * np.pi]])
SHAPE = (16, 8, 16)
DENSITY = ("gas", "density")


def chord(r, b):
    """The length of a line at distance ``b`` from the centre inside a ball of radius ``r``."""
    return 2 * np.sqrt(np.maximum(r * r - b * b, 0.0))


def impact(n, width):
    """Distances of an n x n image's pixel centres from its centre (width across)."""
    u = (np.arange(n) + 0.5 - n / 2) * (width / n)
    return np.hypot(u[:, None], u[None, :])


def uniform_ball(length_unit="cm", bbox=BBOX, density=None):
    data = {"density": (np.ones(SHAPE) if density is None else density, "g/cm**3")}
    return yt.load_uniform_grid(
        data, SHAPE, bbox=bbox, geometry="spherical", length_unit=length_unit
    )


def blocks(splits, density, bbox=BBOX):
    """The dataset of ``density`` on SHAPE cut into ``splits`` pieces per axis, level 0."""
    edges = [np.linspace(lo, hi, n + 1) for (lo, hi), n in zip(bbox, SHAPE)]
    cuts = [np.linspace(0, n, s + 1).astype(int) for n, s in zip(SHAPE, splits)]
    grids = []
    for i in range(splits[0]):
        for j in range(splits[1]):
            for k in range(splits[2]):
                lo = [cuts[0][i], cuts[1][j], cuts[2][k]]
                hi = [cuts[0][i + 1], cuts[1][j + 1], cuts[2][k + 1]]
                grids.append(dict(
                    left_edge=[edges[a][lo[a]] for a in range(3)],
                    right_edge=[edges[a][hi[a]] for a in range(3)],
                    level=0,
                    dimensions=[hi[a] - lo[a] for a in range(3)],
                    density=(density[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]], "g/cm**3"),
                ))
    return yt.load_amr_grids(grids, SHAPE, bbox=bbox, geometry="spherical", length_unit="cm")


def stretched(density, edges, nprocs=1):
    """A stream dataset on cells between ``edges`` (r, theta, phi), from ``cell_widths``."""
    shape = density.shape
    bbox = np.array([[e[0], e[-1]] for e in edges])
    return yt.load_uniform_grid(
        {"density": (density, "g/cm**3")}, shape, bbox=bbox, geometry="spherical",
        length_unit="cm", nprocs=nprocs, cell_widths=[np.diff(e) for e in edges],
    )
