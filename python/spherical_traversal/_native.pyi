"""Type stubs of the extension module; the documented API is the package's."""

from typing import Any, List, Optional, Sequence, Tuple, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

KERNELS: List[str]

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
) -> Union[NDArray[np.int64], Tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]]: ...

class SphericalGrid:
    def __new__(
        cls,
        radial: Axis,
        polar: Optional[Axis] = None,
        azimuthal: Optional[Axis] = None,
        center: Optional[ArrayLike] = None,
        convention: str = "physics",
    ) -> "SphericalGrid": ...
    @property
    def shape(self) -> Tuple[int, int, int]: ...
    @property
    def convention(self) -> str: ...
    @property
    def center(self) -> Tuple[float, float, float]: ...
    @property
    def radial_edges(self) -> NDArray[np.float64]: ...
    @property
    def polar_edges(self) -> NDArray[np.float64]: ...
    @property
    def azimuthal_edges(self) -> NDArray[np.float64]: ...
    def walk(
        self, origin: ArrayLike, direction: ArrayLike, t_begin: float = 0.0, t_end: float = ...
    ) -> Tuple[NDArray[np.uint32], NDArray[np.float64], NDArray[np.float64]]: ...
    def walk_many(
        self,
        origins: ArrayLike,
        directions: ArrayLike,
        t_begin: Union[float, ArrayLike, None] = None,
        t_end: Union[float, ArrayLike, None] = None,
        kernel: str = "auto",
        threads: Optional[int] = None,
    ) -> Tuple[Any, ...]: ...
    def project(
        self,
        field: ArrayLike,
        view: Optional[Sequence[float]] = None,
        up: Optional[Sequence[float]] = None,
        look_at: Optional[Sequence[float]] = None,
        extent: Union[float, Tuple[float, float], None] = None,
        size: Tuple[int, int] = (512, 512),
        integrator: str = "sum",
        absorption: Optional[ArrayLike] = None,
        kernel: str = "auto",
        threads: Optional[int] = None,
        window: Optional[Tuple[Tuple[int, int], Tuple[int, int]]] = None,
        stop_below: float = 0.0,
    ) -> NDArray[np.float64]: ...
