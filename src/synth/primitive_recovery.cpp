// SPDX-License-Identifier: GPL-3.0-or-later
#include "synth/primitive_recovery.hpp"

#include "core/errors.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

namespace primrecon::synth {

namespace {

using Mat3 = Eigen::Matrix3d;

Vec3 mean(const std::vector<Vec3>& v) {
  Vec3 m = Vec3::Zero();
  for (const Vec3& x : v) m += x;
  return m / double(v.size());
}

// Unit eigenvector of the smallest eigenvalue of a symmetric matrix.
Vec3 smallest_eigenvector(const Mat3& m) {
  Eigen::SelfAdjointEigenSolver<Mat3> es(m);
  return es.eigenvectors().col(0).normalized();
}

// The point closest, in least squares, to the lines x_i + t d_i restricted to the directions in
// `keep` (a projector): the common intersection of the normal lines of a sphere or cylinder.
Vec3 nearest_to_lines(const std::vector<Vec3>& x, const std::vector<Vec3>& d, const Mat3& keep, const Mat3& fix) {
  Mat3 a = fix;
  Vec3 b = Vec3::Zero();
  for (std::size_t i = 0; i < x.size(); ++i) {
    const Mat3 p = keep - keep * d[i] * d[i].transpose() * keep;
    a += p;
    b += p * x[i];
  }
  return a.colPivHouseholderQr().solve(b);
}

}  // namespace

Primitive recover_primitive(PrimitiveType type, const std::vector<Vec3>& points, const std::vector<Vec3>& normals,
                            double* residual) {
  if (points.size() < 6 || normals.size() != points.size())
    throw InternalError("recover_primitive needs at least 6 points with normals");
  Primitive prim;
  prim.type = type;
  const Vec3 c = mean(points);
  const Mat3 id = Mat3::Identity();
  switch (type) {
    case PrimitiveType::plane: {
      Mat3 cov = Mat3::Zero();
      for (const Vec3& p : points) cov += (p - c) * (p - c).transpose();
      prim.origin = c;
      prim.axis = smallest_eigenvector(cov);
      if (prim.axis.dot(mean(normals)) < 0) prim.axis = -prim.axis;
      break;
    }
    case PrimitiveType::sphere: {
      prim.origin = nearest_to_lines(points, normals, id, Mat3::Zero());
      double r = 0;
      for (const Vec3& p : points) r += (p - prim.origin).norm();
      prim.radius = r / double(points.size());
      break;
    }
    case PrimitiveType::cylinder: {
      // Every normal is perpendicular to the axis.
      Mat3 nn = Mat3::Zero();
      for (const Vec3& n : normals) nn += n * n.transpose();
      const Vec3 a = smallest_eigenvector(nn);
      const Mat3 perp = id - a * a.transpose();
      // Pin the free axial coordinate to the samples' mean.
      const Vec3 o = nearest_to_lines(points, normals, perp, a * a.transpose());
      prim.axis = a;
      prim.origin = o - a * a.dot(o) + a * a.dot(c);
      double r = 0;
      for (const Vec3& p : points) r += (perp * (p - prim.origin)).norm();
      prim.radius = r / double(points.size());
      break;
    }
    case PrimitiveType::cone: {
      // Every tangent plane passes through the apex; the normals make a constant angle with the axis.
      Mat3 nn = Mat3::Zero();
      Vec3 b = Vec3::Zero();
      for (std::size_t i = 0; i < points.size(); ++i) {
        nn += normals[i] * normals[i].transpose();
        b += normals[i] * normals[i].dot(points[i]);
      }
      prim.origin = nn.colPivHouseholderQr().solve(b);
      // The axis through the apex and the unit directions to the samples: those lie on a circle.
      std::vector<Vec3> dirs;
      for (const Vec3& p : points) dirs.push_back((p - prim.origin).normalized());
      const Vec3 dm = mean(dirs);
      Mat3 cov = Mat3::Zero();
      for (const Vec3& u : dirs) cov += (u - dm) * (u - dm).transpose();
      Vec3 a = smallest_eigenvector(cov);
      if (a.dot(c - prim.origin) < 0) a = -a;
      prim.axis = a;
      double ang = 0;
      for (const Vec3& u : dirs) ang += std::acos(std::clamp(u.dot(a), -1.0, 1.0));
      prim.angle = ang / double(dirs.size());
      break;
    }
  }
  if (residual) {
    double worst = 0;
    for (const Vec3& p : points) worst = std::max(worst, std::abs(signed_distance(prim, p)));
    *residual = worst;
  }
  return prim;
}

}  // namespace primrecon::synth
