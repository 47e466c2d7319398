// The seed's C++ API, as a drop-in over spherical-traversal's C ABI: the seed's
// `svr::SphericalVoxelGrid`, a spherical-traversal grid in the seed convention with
// uniform bins between `min_bound` and `max_bound` and the seed's rule for rays lying in
// an angular boundary (they take the bin below it). The grid is shared between copies;
// one whose bounds the library rejects walks no ray (`valid()` is false, `error()` says
// why). The seed's precomputed internals (`pMaxPolar` and the like) are not offered.
// Written for spherical-traversal; not the seed's code.
#ifndef SPHERICAL_VOLUME_RENDERING_SPHERICALVOXELGRID_H
#define SPHERICAL_VOLUME_RENDERING_SPHERICALVOXELGRID_H

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "spherical_traversal.h"
#include "vec3.h"

namespace svr {

constexpr double TAU = 2 * 3.14159265358979323846;

// `[radial, polar, azimuthal]` bounds.
struct SphereBound {
  double radial;
  double polar;
  double azimuthal;
};

// Two of the seed's helper types, for code that names them.
struct LineSegment {
  double P1;
  double P2;
};

struct TrigonometricValues {
  double cosine;
  double sine;
};

struct SphericalVoxelGrid {
  SphericalVoxelGrid(const SphereBound &min_bound, const SphereBound &max_bound,
                     std::size_t num_radial_sections, std::size_t num_polar_sections,
                     std::size_t num_azimuthal_sections, const BoundVec3 &sphere_center)
      : num_radial_sections_(num_radial_sections),
        num_polar_sections_(num_polar_sections),
        num_azimuthal_sections_(num_azimuthal_sections),
        sphere_center_(sphere_center),
        sphere_max_radius_(max_bound.radial),
        delta_radius_((max_bound.radial - min_bound.radial) / num_radial_sections) {
    auto uniform = [](double lo, double hi, std::size_t n) {
      st_axis axis{};
      axis.kind = ST_AXIS_UNIFORM;
      axis.lo = lo;
      axis.hi = hi;
      axis.n = n;
      return axis;
    };
    st_grid_desc desc{};
    desc.convention = ST_CONVENTION_SEED;
    desc.center[0] = sphere_center.x();
    desc.center[1] = sphere_center.y();
    desc.center[2] = sphere_center.z();
    desc.radial = uniform(min_bound.radial, max_bound.radial, num_radial_sections);
    desc.polar = uniform(min_bound.polar, max_bound.polar, num_polar_sections);
    desc.azimuthal = uniform(min_bound.azimuthal, max_bound.azimuthal, num_azimuthal_sections);
    desc.boundary_tie = ST_TIE_BELOW;
    st_grid *grid = nullptr;
    if (st_grid_create(&desc, &grid) == ST_OK) {
      grid_.reset(grid, st_grid_destroy);
    } else {
      error_ = st_last_error();
    }
  }

  std::size_t numRadialSections() const noexcept { return num_radial_sections_; }
  std::size_t numPolarSections() const noexcept { return num_polar_sections_; }
  std::size_t numAzimuthalSections() const noexcept { return num_azimuthal_sections_; }
  double sphereMaxRadius() const noexcept { return sphere_max_radius_; }
  const BoundVec3 &sphereCenter() const noexcept { return sphere_center_; }
  double deltaRadius() const noexcept { return delta_radius_; }

  // Whether the library accepted the bounds; if not, `error()` says why.
  bool valid() const noexcept { return grid_ != nullptr; }
  const std::string &error() const noexcept { return error_; }
  // The library's grid (null if not `valid()`).
  const st_grid *handle() const noexcept { return grid_.get(); }

 private:
  std::size_t num_radial_sections_;
  std::size_t num_polar_sections_;
  std::size_t num_azimuthal_sections_;
  BoundVec3 sphere_center_;
  double sphere_max_radius_;
  double delta_radius_;
  std::shared_ptr<st_grid> grid_;
  std::string error_;
};

}  // namespace svr

#endif  // SPHERICAL_VOLUME_RENDERING_SPHERICALVOXELGRID_H
