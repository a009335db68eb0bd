// SPDX-License-Identifier: GPL-3.0-or-later
#include "features/intersection.hpp"

#include <Eigen/Dense>

#include <cmath>

namespace primrecon {
namespace {

// Gradients that are this close to parallel (|n_a × n_b| below it, ~0.6°) give no usable curve.
constexpr double kMinSine = 1e-2;

bool is_axial(const Primitive& p) { return p.type != PrimitiveType::plane; }

// The circle where a plane perpendicular to the axis of a sphere/cylinder/cone cuts it, if the
// plane is perpendicular to within 1e-9 (sphere: any plane).
std::optional<Vec3> plane_circle(const Primitive& plane, const Primitive& s, const Vec3& x) {
  const Vec3 n = plane.axis;
  const double off = (s.origin - plane.origin).dot(n);  // centre/apex height above the plane
  const Vec3 c = s.origin - off * n;                     // circle centre
  double rho = 0;
  switch (s.type) {
    case PrimitiveType::sphere: {
      const double r2 = s.radius * s.radius - off * off;
      if (r2 <= 0) return std::nullopt;
      rho = std::sqrt(r2);
      break;
    }
    case PrimitiveType::cylinder:
      if (std::abs(std::abs(n.dot(s.axis)) - 1) > 1e-9) return std::nullopt;
      rho = s.radius;
      break;
    case PrimitiveType::cone: {
      if (std::abs(std::abs(n.dot(s.axis)) - 1) > 1e-9) return std::nullopt;
      const double h = (c - s.origin).dot(s.axis);  // distance from the apex into the opening
      if (h <= 0) return std::nullopt;
      rho = h * std::tan(s.angle);
      break;
    }
    case PrimitiveType::plane: return std::nullopt;
  }
  Vec3 r = (x - c) - (x - c).dot(n) * n;
  if (r.norm() < 1e-15 * (1 + x.norm())) return std::nullopt;  // on the axis: every point is as close
  return Vec3(c + rho * r.normalized());
}

}  // namespace

Vec3 intersection_tangent(const Primitive& a, const Primitive& b, const Vec3& x) {
  const Vec3 t = normal_at(a, x).cross(normal_at(b, x));
  const double n = t.norm();
  return n > kMinSine ? Vec3(t / n) : Vec3::Zero();
}

std::optional<Vec3> project_to_intersection(const Primitive& a, const Primitive& b, const Vec3& x, double tol,
                                            int max_iter) {
  if (a.type == PrimitiveType::plane && is_axial(b))
    if (auto c = plane_circle(a, b, x)) return c;
  if (b.type == PrimitiveType::plane && is_axial(a))
    if (auto c = plane_circle(b, a, x)) return c;
  // General case (plane–plane converges in one step: the closest point on the line).
  Vec3 y = x;
  const double scale = 1 + x.norm();
  for (int it = 0; it < max_iter; ++it) {
    const Eigen::Vector2d f(signed_distance(a, y), signed_distance(b, y));
    if (f.cwiseAbs().maxCoeff() <= tol * scale) return y;
    Eigen::Matrix<double, 2, 3> J;
    J.row(0) = normal_at(a, y).transpose();
    J.row(1) = normal_at(b, y).transpose();
    if (J.row(0).cross(J.row(1)).norm() < kMinSine) return std::nullopt;
    const Eigen::Matrix2d JJt = J * J.transpose();
    y -= J.transpose() * JJt.ldlt().solve(f);
    if (!y.allFinite()) return std::nullopt;
  }
  const Eigen::Vector2d f(signed_distance(a, y), signed_distance(b, y));
  if (f.cwiseAbs().maxCoeff() <= 1e3 * tol * scale) return y;  // converged to rounding level
  return std::nullopt;
}

std::optional<Vec3> project_to_corner(const Primitive& a, const Primitive& b, const Primitive& c, const Vec3& x,
                                      double tol, int max_iter) {
  Vec3 y = x;
  const double scale = 1 + x.norm();
  for (int it = 0; it < max_iter; ++it) {
    const Vec3 f(signed_distance(a, y), signed_distance(b, y), signed_distance(c, y));
    if (f.cwiseAbs().maxCoeff() <= tol * scale) return y;
    Eigen::Matrix3d J;
    J.row(0) = normal_at(a, y).transpose();
    J.row(1) = normal_at(b, y).transpose();
    J.row(2) = normal_at(c, y).transpose();
    if (std::abs(J.determinant()) < kMinSine * kMinSine) return std::nullopt;
    y -= J.partialPivLu().solve(f);
    if (!y.allFinite()) return std::nullopt;
  }
  const Vec3 f(signed_distance(a, y), signed_distance(b, y), signed_distance(c, y));
  if (f.cwiseAbs().maxCoeff() <= 1e3 * tol * scale) return y;
  return std::nullopt;
}

}  // namespace primrecon
