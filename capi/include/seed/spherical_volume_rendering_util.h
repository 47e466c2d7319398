// The seed's C++ API, as a drop-in over spherical-traversal's C ABI:
// `svr::walkSphericalVolume` in both of the seed's forms, the seed document's version with
// `t_begin` and `t_end`. Code written against the seed's public API (these functions, `Ray`,
// the vector types, `svr::SphereBound`, `svr::SphericalVoxelGrid`'s constructor and section
// and radius accessors) compiles unchanged with `-I<spherical-traversal>/capi/include/seed
// -I<spherical-traversal>/capi/include` and links with `-lspherical_traversal_c`; the grid's
// precomputed internals (`pMaxPolar` and the like) are not offered.
//
// The voxels are the seed's numbering (radial 1 is the outermost shell, angular bins from 0
// at the lower bound) and follow the seed's rule for rays lying in an angular boundary (the
// bin below it). Where the seed's C++ still differs, these follow spherical-traversal's
// contract (docs/SPEC.md section 4 lists every difference): a ray starting exactly on an
// angular edge takes the bin it moves into (the seed keeps the bin it computed at the
// start), no voxel is reported twice in a row, and crossings at one point are one step.
// A grid the library rejects, or an invalid ray, gives no voxel.
// Written for spherical-traversal; not the seed's code.
#ifndef SPHERICAL_VOLUME_RENDERING_SPHERICALVOLUMERENDERINGUTIL_H
#define SPHERICAL_VOLUME_RENDERING_SPHERICALVOLUMERENDERINGUTIL_H

#include <vector>

#include "ray.h"
#include "spherical_traversal.h"
#include "spherical_voxel_grid.h"
#include "vec3.h"

namespace svr {

// A voxel in the seed's numbering.
struct SphericalVoxel {
  int radial;
  int polar;
  int azimuthal;
};

// The voxels `ray` passes through over `[t_begin, t_end]`, in order.
inline std::vector<SphericalVoxel> walkSphericalVolume(const Ray &ray,
                                                       const svr::SphericalVoxelGrid &grid,
                                                       double t_begin, double t_end) noexcept {
  std::vector<SphericalVoxel> out;
  if (!grid.valid()) return out;
  st_ray r{};
  for (int k = 0; k < 3; ++k) {
    r.origin[k] = ray.origin()[k];
    r.direction[k] = ray.direction()[k];
  }
  r.t_begin = t_begin;
  r.t_end = t_end;
  try {
    std::vector<st_visit> visits(64);
    std::size_t count = 0;
    int status = st_walk(grid.handle(), &r, visits.data(), visits.size(), &count);
    if (status == ST_ERROR_BUFFER) {
      visits.resize(count);
      status = st_walk(grid.handle(), &r, visits.data(), visits.size(), &count);
    }
    if (status != ST_OK) return out;
    const int n = static_cast<int>(grid.numRadialSections());
    out.reserve(count);
    for (std::size_t i = 0; i < count; ++i) {
      const st_visit &v = visits[i];
      out.push_back({n - static_cast<int>(v.index[0]), static_cast<int>(v.index[1]),
                     static_cast<int>(v.index[2])});
    }
  } catch (...) {  // out of memory: no voxel, as the seed's function cannot throw
    out.clear();
  }
  return out;
}

// The same with plain parameters (the seed's Cython entry point).
inline std::vector<SphericalVoxel> walkSphericalVolume(
    double *ray_origin, double *ray_direction, double *min_bound, double *max_bound,
    std::size_t num_radial_voxels, std::size_t num_polar_voxels,
    std::size_t num_azimuthal_voxels, double *sphere_center, double t_begin,
    double t_end) noexcept {
  const SphericalVoxelGrid grid(
      SphereBound{min_bound[0], min_bound[1], min_bound[2]},
      SphereBound{max_bound[0], max_bound[1], max_bound[2]}, num_radial_voxels,
      num_polar_voxels, num_azimuthal_voxels,
      BoundVec3(sphere_center[0], sphere_center[1], sphere_center[2]));
  const Ray ray(BoundVec3(ray_origin[0], ray_origin[1], ray_origin[2]),
                FreeVec3(ray_direction[0], ray_direction[1], ray_direction[2]));
  return walkSphericalVolume(ray, grid, t_begin, t_end);
}

}  // namespace svr

#endif  // SPHERICAL_VOLUME_RENDERING_SPHERICALVOLUMERENDERINGUTIL_H
