// The four primitive types of the paper (§2.5): planes, spheres, cylinders and cones.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/types.hpp"

#include <string>

namespace primrecon {

enum class PrimitiveType { plane = 0, sphere = 1, cylinder = 2, cone = 3 };

const char* to_string(PrimitiveType t);
// "plane", "sphere", "cylinder", "cone"; UsageError otherwise.
PrimitiveType primitive_type_from_string(const std::string& s);

// One primitive surface. Field meaning depends on the type:
//   plane:    origin = a point on the plane, axis = unit normal
//   sphere:   origin = centre, radius
//   cylinder: origin = a point on the axis, axis = unit direction, radius
//   cone:     origin = apex, axis = unit direction from the apex into the opening,
//             angle = half-opening angle in radians, in (0, π/2)
struct Primitive {
  PrimitiveType type = PrimitiveType::plane;
  Vec3 origin = Vec3::Zero();
  Vec3 axis = Vec3::UnitZ();
  double radius = 0.0;
  double angle = 0.0;
};

// Signed distance (positive on the side the outward normal of normal_at points to: away from
// the plane along `axis`, outside a sphere / cylinder / cone).
double signed_distance(const Primitive& p, const Vec3& x);
// Closest point on the (infinite) primitive surface.
Vec3 project(const Primitive& p, const Vec3& x);
// Unit normal of the surface at the point closest to x (outward for sphere/cylinder/cone).
Vec3 normal_at(const Primitive& p, const Vec3& x);

// The same signed distance and normal with the cone's trigonometry computed once, for loops over
// many points (fitting, segmentation). Agrees with signed_distance / normal_at.
class PreparedPrimitive {
 public:
  explicit PreparedPrimitive(const Primitive& p);
  const Primitive& primitive() const { return p_; }
  // Signed distance; `normal` (if given) receives normal_at(p, x).
  double distance(const Vec3& x, Vec3* normal = nullptr) const;

 private:
  Primitive p_;
  double cos_ = 1, sin_ = 0;
  Vec3 perp_ = Vec3::UnitX();  // radial direction for points on the axis
};

}  // namespace primrecon
