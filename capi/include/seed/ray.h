// The seed's C++ API, as a drop-in over spherical-traversal's C ABI: the seed's `Ray`
// (`origin + t * direction`; the direction need not be unit). Written for
// spherical-traversal; not the seed's code.
#ifndef SPHERICAL_VOLUME_RENDERING_RAY_H
#define SPHERICAL_VOLUME_RENDERING_RAY_H

#include "vec3.h"

struct Ray final {
  Ray(const BoundVec3 &origin, const FreeVec3 &direction)
      : origin_(origin),
        direction_(direction),
        unit_direction_(direction),
        inverse_direction_(1.0 / direction.x(), 1.0 / direction.y(), 1.0 / direction.z()),
        nzd_index_(direction.x() != 0.0   ? X_DIRECTION
                   : direction.y() != 0.0 ? Y_DIRECTION
                                          : Z_DIRECTION) {}
  BoundVec3 pointAtParameter(double t) const noexcept { return origin_ + direction_ * t; }
  // The time at which the ray has moved `distance` along its unit direction's non-zero
  // coordinate, as the seed's `Ray` computes it.
  double timeOfIntersectionAt(double distance) const noexcept {
    return unit_direction_[nzd_index_] * distance * inverse_direction_[nzd_index_];
  }
  // The time at which the ray's non-zero coordinate reaches `p`'s.
  double timeOfIntersectionAt(const Vec3 &p) const noexcept {
    return (p[nzd_index_] - origin_[nzd_index_]) * inverse_direction_[nzd_index_];
  }
  const BoundVec3 &origin() const noexcept { return origin_; }
  const FreeVec3 &direction() const noexcept { return direction_; }
  const FreeVec3 &invDirection() const noexcept { return inverse_direction_; }
  const UnitVec3 &unitDirection() const noexcept { return unit_direction_; }
  DirectionIndex NonZeroDirectionIndex() const noexcept { return nzd_index_; }

 private:
  BoundVec3 origin_;
  FreeVec3 direction_;
  UnitVec3 unit_direction_;
  FreeVec3 inverse_direction_;
  DirectionIndex nzd_index_;
};

#endif  // SPHERICAL_VOLUME_RENDERING_RAY_H
