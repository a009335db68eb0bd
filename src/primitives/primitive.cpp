// SPDX-License-Identifier: GPL-3.0-or-later
#include "primitives/primitive.hpp"

#include "core/errors.hpp"

#include <cmath>

namespace primrecon {

const char* to_string(PrimitiveType t) {
  switch (t) {
    case PrimitiveType::plane: return "plane";
    case PrimitiveType::sphere: return "sphere";
    case PrimitiveType::cylinder: return "cylinder";
    case PrimitiveType::cone: return "cone";
  }
  return "unknown";
}

PrimitiveType primitive_type_from_string(const std::string& s) {
  for (PrimitiveType t : {PrimitiveType::plane, PrimitiveType::sphere, PrimitiveType::cylinder, PrimitiveType::cone})
    if (s == to_string(t)) return t;
  throw UsageError("unknown primitive type '" + s + "' (expected plane, sphere, cylinder or cone)");
}

namespace {

// Any unit vector perpendicular to a (for points on an axis, where the radial direction is undefined).
Vec3 any_perpendicular(const Vec3& a) {
  const Vec3 t = std::abs(a.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  return a.cross(t).normalized();
}

// Radial unit vector of x around the axis through o with direction a.
Vec3 radial(const Vec3& o, const Vec3& a, const Vec3& x, double* axial = nullptr, double* dist = nullptr) {
  const Vec3 d = x - o;
  const double h = d.dot(a);
  const Vec3 r = d - h * a;
  const double rn = r.norm();
  if (axial) *axial = h;
  if (dist) *dist = rn;
  return rn > 0 ? Vec3(r / rn) : any_perpendicular(a);
}

}  // namespace

double signed_distance(const Primitive& p, const Vec3& x) {
  switch (p.type) {
    case PrimitiveType::plane: return (x - p.origin).dot(p.axis);
    case PrimitiveType::sphere: return (x - p.origin).norm() - p.radius;
    case PrimitiveType::cylinder: {
      double rho;
      radial(p.origin, p.axis, x, nullptr, &rho);
      return rho - p.radius;
    }
    case PrimitiveType::cone: {
      // In the half-plane through the axis: distance to the generatrix line h·cosα... measured
      // as (ρ cos α − h sin α), exact for points whose projection falls on the half-cone.
      double h, rho;
      radial(p.origin, p.axis, x, &h, &rho);
      const double c = std::cos(p.angle), s = std::sin(p.angle);
      const double along = h * c + rho * s;  // coordinate along the generatrix
      if (along < 0) return -(x - p.origin).norm();  // behind the apex: nearest point is the apex
      return rho * c - h * s;
    }
  }
  return 0.0;
}

Vec3 normal_at(const Primitive& p, const Vec3& x) {
  switch (p.type) {
    case PrimitiveType::plane: return p.axis;
    case PrimitiveType::sphere: {
      const Vec3 d = x - p.origin;
      return d.norm() > 0 ? Vec3(d.normalized()) : any_perpendicular(Vec3::UnitZ());
    }
    case PrimitiveType::cylinder: return radial(p.origin, p.axis, x);
    case PrimitiveType::cone: {
      const Vec3 u = radial(p.origin, p.axis, x);
      return (std::cos(p.angle) * u - std::sin(p.angle) * p.axis).normalized();
    }
  }
  return p.axis;
}

Vec3 project(const Primitive& p, const Vec3& x) {
  switch (p.type) {
    case PrimitiveType::plane: return x - signed_distance(p, x) * p.axis;
    case PrimitiveType::sphere: return p.origin + p.radius * normal_at(p, x);
    case PrimitiveType::cylinder: {
      double h;
      const Vec3 u = radial(p.origin, p.axis, x, &h);
      return p.origin + h * p.axis + p.radius * u;
    }
    case PrimitiveType::cone: {
      double h, rho;
      const Vec3 u = radial(p.origin, p.axis, x, &h, &rho);
      const double c = std::cos(p.angle), s = std::sin(p.angle);
      const double along = h * c + rho * s;
      if (along <= 0) return p.origin;
      const Vec3 g = c * p.axis + s * u;  // unit generatrix direction
      return p.origin + along * g;
    }
  }
  return x;
}

PreparedPrimitive::PreparedPrimitive(const Primitive& p) : p_(p), cos_(std::cos(p.angle)), sin_(std::sin(p.angle)) {
  perp_ = any_perpendicular(p.axis);
}

double PreparedPrimitive::distance(const Vec3& x, Vec3* normal) const {
  const Vec3 d = x - p_.origin;
  switch (p_.type) {
    case PrimitiveType::plane:
      if (normal) *normal = p_.axis;
      return d.dot(p_.axis);
    case PrimitiveType::sphere: {
      const double len = d.norm();
      if (normal) *normal = len > 0 ? Vec3(d / len) : any_perpendicular(Vec3::UnitZ());
      return len - p_.radius;
    }
    case PrimitiveType::cylinder:
    case PrimitiveType::cone: {
      const double h = d.dot(p_.axis);
      const Vec3 r = d - h * p_.axis;
      const double rho = r.norm();
      const Vec3 u = rho > 0 ? Vec3(r / rho) : perp_;
      if (p_.type == PrimitiveType::cylinder) {
        if (normal) *normal = u;
        return rho - p_.radius;
      }
      if (normal) *normal = (cos_ * u - sin_ * p_.axis).normalized();
      if (h * cos_ + rho * sin_ < 0) return -d.norm();
      return rho * cos_ - h * sin_;
    }
  }
  return 0.0;
}

}  // namespace primrecon
