// The seed's C++ API, as a drop-in over spherical-traversal's C ABI: the vector types of
// the seed's `vec3.h`, with the names, constructors and operators code written for the
// seed uses. Written for spherical-traversal; not the seed's code.
#ifndef SPHERICAL_VOLUME_RENDERING_VEC3_H
#define SPHERICAL_VOLUME_RENDERING_VEC3_H

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <numeric>

// The coordinate a ray's direction is non-zero in (`Ray::NonZeroDirectionIndex`).
enum DirectionIndex { X_DIRECTION = 0, Y_DIRECTION = 1, Z_DIRECTION = 2 };

// Three doubles.
struct Vec3 {
  constexpr Vec3(double x, double y, double z) : e_{x, y, z} {}
  constexpr Vec3() : e_{0.0, 0.0, 0.0} {}
  constexpr double x() const noexcept { return e_[0]; }
  constexpr double y() const noexcept { return e_[1]; }
  constexpr double z() const noexcept { return e_[2]; }
  double &x() noexcept { return e_[0]; }
  double &y() noexcept { return e_[1]; }
  double &z() noexcept { return e_[2]; }
  double length() const noexcept { return std::sqrt(squared_length()); }
  constexpr double squared_length() const noexcept {
    return e_[0] * e_[0] + e_[1] * e_[1] + e_[2] * e_[2];
  }
  bool operator==(const Vec3 &o) const noexcept {
    return e_[0] == o.e_[0] && e_[1] == o.e_[1] && e_[2] == o.e_[2];
  }
  double operator[](std::size_t i) const noexcept { return e_[i]; }

 private:
  std::array<double, 3> e_;
};

// A displacement.
struct FreeVec3 : Vec3 {
  constexpr explicit FreeVec3(const Vec3 &v) : Vec3(v.x(), v.y(), v.z()) {}
  constexpr FreeVec3() : Vec3() {}
  constexpr explicit FreeVec3(double x, double y, double z) : Vec3(x, y, z) {}
  constexpr double dot(const Vec3 &o) const noexcept {
    return x() * o.x() + y() * o.y() + z() * o.z();
  }
  FreeVec3 &operator+=(const FreeVec3 &o) noexcept {
    x() += o.x(), y() += o.y(), z() += o.z();
    return *this;
  }
  FreeVec3 &operator-=(const FreeVec3 &o) noexcept {
    x() -= o.x(), y() -= o.y(), z() -= o.z();
    return *this;
  }
  FreeVec3 &operator*=(double s) noexcept {
    x() *= s, y() *= s, z() *= s;
    return *this;
  }
  FreeVec3 &operator/=(double s) noexcept {
    x() /= s, y() /= s, z() /= s;
    return *this;
  }
  bool operator==(const FreeVec3 &o) const noexcept { return Vec3::operator==(o); }
};

inline FreeVec3 operator+(const FreeVec3 &v) noexcept { return v; }
inline FreeVec3 operator-(const FreeVec3 &v) noexcept { return FreeVec3(-v.x(), -v.y(), -v.z()); }
inline FreeVec3 operator+(FreeVec3 a, const FreeVec3 &b) noexcept { return a += b; }
inline FreeVec3 operator-(FreeVec3 a, const FreeVec3 &b) noexcept { return a -= b; }
inline FreeVec3 operator*(FreeVec3 v, double s) noexcept { return v *= s; }
inline FreeVec3 operator/(FreeVec3 v, double s) noexcept { return v /= s; }

// A position.
struct BoundVec3 : Vec3 {
  constexpr explicit BoundVec3(const Vec3 &v) : Vec3(v.x(), v.y(), v.z()) {}
  constexpr BoundVec3() : Vec3() {}
  constexpr explicit BoundVec3(double x, double y, double z) : Vec3(x, y, z) {}
  constexpr double dot(const Vec3 &o) const noexcept {
    return x() * o.x() + y() * o.y() + z() * o.z();
  }
  BoundVec3 &operator+=(const FreeVec3 &o) noexcept {
    x() += o.x(), y() += o.y(), z() += o.z();
    return *this;
  }
  BoundVec3 &operator-=(const FreeVec3 &o) noexcept { return *this += (-o); }
  bool operator==(const BoundVec3 &o) const noexcept { return Vec3::operator==(o); }
};

inline FreeVec3 operator-(const BoundVec3 &a, const BoundVec3 &b) noexcept {
  return FreeVec3(a.x() - b.x(), a.y() - b.y(), a.z() - b.z());
}
inline BoundVec3 operator+(BoundVec3 a, const FreeVec3 &b) noexcept { return a += b; }
inline BoundVec3 operator-(BoundVec3 a, const FreeVec3 &b) noexcept { return a -= b; }

// A direction of unit length.
struct UnitVec3 {
  explicit UnitVec3(double x, double y, double z) : UnitVec3(FreeVec3(x, y, z)) {}
  explicit UnitVec3(const Vec3 &v) : UnitVec3(FreeVec3(v)) {}
  explicit UnitVec3(const FreeVec3 &v) : inner_(v / v.length()) {}
  double x() const noexcept { return inner_.x(); }
  double y() const noexcept { return inner_.y(); }
  double z() const noexcept { return inner_.z(); }
  const FreeVec3 &to_free() const noexcept { return inner_; }
  double operator[](std::size_t i) const noexcept { return inner_[i]; }

 private:
  FreeVec3 inner_;
};

inline FreeVec3 operator*(const UnitVec3 &v, double s) noexcept { return v.to_free() * s; }
inline FreeVec3 operator/(const UnitVec3 &v, double s) noexcept { return v.to_free() / s; }

#endif  // SPHERICAL_VOLUME_RENDERING_VEC3_H
