"""A spherical yt dataset projected off-axis, which yt's own plots cannot do, to a PNG.

    python examples/python/yt_projection.py [OUT.png]

The dataset: a wind of density r^-2 with a dense equatorial disc with two spiral arms, on 64
shells around a hollow core, made with yt.load_uniform_grid(..., geometry="spherical").
"""

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import yt  # noqa: E402

from spherical_traversal.yt import off_axis_projection  # noqa: E402

yt.set_log_level(40)
shape = (64, 48, 96)
r = np.linspace(0.1, 1.0, shape[0] + 1)
theta = np.linspace(0.0, np.pi, shape[1] + 1)
phi = np.linspace(0.0, 2 * np.pi, shape[2] + 1)
rc = (0.5 * (r[1:] + r[:-1]))[:, None, None]
thc = (0.5 * (theta[1:] + theta[:-1]))[None, :, None]
phc = (0.5 * (phi[1:] + phi[:-1]))[None, None, :]
disc = 50 * np.exp(-(((thc - np.pi / 2) / 0.08) ** 2)) * (1 + 0.5 * np.cos(2 * phc - 6 * np.log(rc)))
density = rc**-2 * (1 + disc)
ds = yt.load_uniform_grid(
    {"density": (density, "g/cm**3")}, shape, geometry="spherical", length_unit="au",
    bbox=np.array([[0.1, 1.0], [0.0, np.pi], [0.0, 2 * np.pi]]),
)
image = off_axis_projection(ds, [0, 0, 0], [0.3, 1.0, 0.45], 2.1, 512, ("gas", "density"))
print(f"column density {float(image.min()):.3g} .. {float(image.max()):.3g} {image.units}")
out = sys.argv[1] if len(sys.argv) > 1 else "yt_projection.png"
plt.imsave(out, np.log10(np.maximum(image.d.T[::-1], image.d.max() * 1e-4)), cmap="inferno")
print(f"wrote {out}")
