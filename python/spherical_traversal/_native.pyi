"""Type stubs of the extension module; the documented API, and its defaults, are the package's.

``tests/test_package.py`` checks that every function and method here has the extension
module's parameters, in order, with its defaults.
"""

from typing import Any, List, Optional, Sequence, Tuple, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

KERNELS: List[str]
INTEGRATORS: List[str]

Axis = Union[Tuple[float, float, int], ArrayLike]

def walk_spherical_volume(
    ray_origin: ArrayLike,
    ray_direction: ArrayLike,
    min_bound: ArrayLike,
    max_bound: ArrayLike,
    num_radial_sections: int,
    num_polar_sections: int,
    num_azimuthal_sections: int,
    sphere_center: ArrayLike,
    t_begin: float,
    t_end: float,
    return_times: bool = False,
    boundary_tie: str = "below",
) -> Union[NDArray[np.int64], Tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]]: ...

class SphericalGrid:
    def __new__(
        cls,
        radial: Axis,
        polar: Optional[Axis] = None,
        azimuthal: Optional[Axis] = None,
        center: Optional[ArrayLike] = None,
        convention: str = "physics",
        boundary_tie: str = "above",
    ) -> "SphericalGrid": ...
    @property
    def shape(self) -> Tuple[int, int, int]: ...
    @property
    def convention(self) -> str: ...
    @property
    def boundary_tie(self) -> str: ...
    @property
    def center(self) -> Tuple[float, float, float]: ...
    @property
    def radial_edges(self) -> NDArray[np.float64]: ...
    @property
    def polar_edges(self) -> NDArray[np.float64]: ...
    @property
    def azimuthal_edges(self) -> NDArray[np.float64]: ...
    def walk(
        self, origin: ArrayLike, direction: ArrayLike, t_begin: float, t_end: float
    ) -> Tuple[NDArray[np.uint32], NDArray[np.float64], NDArray[np.float64]]: ...
    def walk_many(
        self,
        origins: ArrayLike,
        directions: ArrayLike,
        t_begin: Union[float, ArrayLike],
        t_end: Union[float, ArrayLike],
        kernel: str,
        threads: Optional[int],
    ) -> Tuple[Any, ...]: ...
    def project(
        self,
        field: ArrayLike,
        view: Optional[Sequence[float]],
        up: Optional[Sequence[float]],
        look_at: Optional[Sequence[float]],
        extent: Union[float, Tuple[float, float], None],
        size: Tuple[int, int],
        integrator: str,
        absorption: Optional[ArrayLike],
        kernel: str,
        threads: Optional[int],
        window: Optional[Tuple[Tuple[int, int], Tuple[int, int]]],
        stop_below: float,
        eye: Optional[Sequence[float]],
        fov_y: Optional[float],
    ) -> NDArray[np.float64]: ...
