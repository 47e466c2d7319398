"""The seed document's worked example, through the drop-in for its Cython function.

    python examples/python/seed_example.py
"""

import numpy as np

import spherical_traversal as st

ray_origin = np.array([-13.0, -13.0, -13.0])
ray_direction = np.array([1.0, 1.0, 1.0])
sphere_center = np.array([0.0, 0.0, 0.0])
sphere_max_radius = 10.0
num_radial_sections = num_polar_sections = num_azimuthal_sections = 4
min_bound = np.array([0.0, 0.0, 0.0])
max_bound = np.array([sphere_max_radius, 2 * np.pi, 2 * np.pi])
t_begin, t_end = 0.0, 30.0

voxels, t_enter, t_exit = st.walk_spherical_volume(
    ray_origin, ray_direction, min_bound, max_bound, num_radial_sections,
    num_polar_sections, num_azimuthal_sections, sphere_center, t_begin, t_end,
    return_times=True,
)
# Expected voxels: [[1, 2, 2], [2, 2, 2], [3, 2, 2], [4, 2, 2],
#                   [4, 0, 0], [3, 0, 0], [2, 0, 0], [1, 0, 0]]
for voxel, t0, t1 in zip(voxels.tolist(), t_enter, t_exit):
    print(voxel, f"t = {t0:.6f} .. {t1:.6f}")
