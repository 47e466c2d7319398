"""A straight sightline through a spherical yt dataset: its cells, in order, and the column
density along it, against the exact column (yt's own ds.ray walks an arc here).

    python examples/python/yt_sightline.py

The dataset: a wind whose density is the shell average of r^-2 on 64 log-spaced shells
around a hollow core (the usual grid of winds), made with yt.load_uniform_grid(...,
geometry="spherical", cell_widths=...).
"""

import numpy as np
import yt

from spherical_traversal.yt import ray

yt.set_log_level(40)
radial = np.geomspace(0.1, 1.0, 65)
inner, outer = radial[:-1], radial[1:]
shell = 3 * (outer - inner) / (outer**3 - inner**3)  # the mean of r^-2 over each shell
shape = (64, 32, 48)
edges = [radial, np.linspace(0, np.pi, 33), np.linspace(0, 2 * np.pi, 49)]
ds = yt.load_uniform_grid(
    {"density": (np.broadcast_to(shell[:, None, None], shape).copy(), "g/cm**3")}, shape,
    bbox=np.array([[e[0], e[-1]] for e in edges]), geometry="spherical", length_unit="au",
    cell_widths=[np.diff(e) for e in edges],
)

# From x = -1 au to x = 1 au, passing the star at 0.3 au.
sightline = ray(ds, ([-1.0, 0.3, 0.05], "au"), ([1.0, 0.3, 0.05], "au"))
column = ((sightline["gas", "density"] * sightline["dts"]).sum() * sightline.length).to("g/cm**2")

b = np.hypot(0.3, 0.05)
half = np.sqrt(np.maximum(radial**2 - b * b, 0.0))  # half the chord inside each sphere
exact = ds.quan(np.sum(shell * 2 * np.diff(half)), "g/cm**3*au").to("g/cm**2")

print(f"{len(sightline)} cells over {sightline.length.to('au')}, nearest the star at "
      f"r = {sightline['index', 'r'].min().to('au'):.4f}")
print("first cells: t =", np.round(sightline["t"][:3].d, 5), " dts =",
      np.round(sightline["dts"][:3].d, 5))
print(f"column density {column:.12g}")
print(f"exact          {exact:.12g}")
print(f"relative difference {abs(float(column / exact) - 1):.1e}")
