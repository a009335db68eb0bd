// SPDX-License-Identifier: GPL-3.0-or-later
#include "reconstruction/power_weights.hpp"

#include "core/errors.hpp"
#include "core/parallel.hpp"
#include "spatial/kdtree.hpp"

#include <algorithm>
#include <cmath>

namespace primrecon {

namespace {
double angle_between(const Vec3& a, const Vec3& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}
bool feature_at(const std::vector<int>& is_feature, std::size_t i) {
  return !is_feature.empty() && is_feature[i] != 0;
}
}  // namespace

std::vector<double> power_weights(Context& ctx, const std::vector<Vec3>& points, const std::vector<Vec3>& normals,
                                  const std::vector<int>& is_feature, double spacing, const PowerWeightParams& p) {
  if (p.scheme == "none") return {};
  if (!is_feature.empty() && is_feature.size() != points.size())
    throw InternalError("power_weights: is_feature has the wrong length");
  if (!(spacing > 0)) throw InputError("power_weights: the point spacing must be positive");
  if (p.omega < 0) throw UsageError("power weights: omega must be non-negative");
  std::vector<double> w(points.size(), 0.0);
  const double d2 = spacing * spacing;

  if (p.scheme == "rfeps") {
    const double r2 = p.rfeps_radius * p.rfeps_radius * d2;
    for (std::size_t i = 0; i < points.size(); ++i) w[i] = p.omega * (feature_at(is_feature, i) ? r2 : r2 / 9.0);
    return w;
  }
  if (p.scheme != "adaptive")
    throw UsageError("unknown power weight scheme '" + p.scheme + "' (expected adaptive, rfeps or none)");
  if (normals.size() != points.size()) throw InputError("adaptive power weights need a normal per point");
  if (p.k < 1) throw UsageError("power weights: k must be at least 1");

  KdTree tree(points);
  const KnnTable nn = tree.knn_self(ctx, std::min<int>(p.k, int(points.size()) - 1));
  parallel_for(ctx, points.size(), [&](std::size_t i) {
    if (feature_at(is_feature, i)) {
      w[i] = p.omega * d2;
      return;
    }
    double a = 0;
    for (int j = 0; j < nn.k; ++j) {
      const int q = nn.row(i)[j];
      if (q >= 0) a = std::max(a, angle_between(normals[i], normals[std::size_t(q)]));
    }
    w[i] = p.omega * d2 * a / M_PI;
  });
  return w;
}

}  // namespace primrecon
