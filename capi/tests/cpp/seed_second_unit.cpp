// A second translation unit including the seed's C++ API drop-in: its headers define only
// inline functions, so both units link into one program.
#include "spherical_volume_rendering_util.h"

std::size_t seed_example_voxels_elsewhere() {
  const svr::SphericalVoxelGrid grid(svr::SphereBound{0.0, 0.0, 0.0},
                                     svr::SphereBound{10.0, svr::TAU, svr::TAU}, 4, 4, 4,
                                     BoundVec3(0.0, 0.0, 0.0));
  const Ray ray(BoundVec3(-13.0, -13.0, -13.0), FreeVec3(1.0, 1.0, 1.0));
  return svr::walkSphericalVolume(ray, grid, 0.0, 30.0).size();
}
