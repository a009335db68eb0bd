// SPDX-License-Identifier: GPL-3.0-or-later
#include "pipeline/freeform_smooth.hpp"

#include "core/errors.hpp"
#include "core/parallel.hpp"
#include "spatial/kdtree.hpp"

#include <algorithm>
#include <cmath>

namespace primrecon {

// Why: a point on its local quadric fit is within ~0.2 τ of the true surface, but its neighbours
// read other fits, or sit on a primitive (the next patch, the feature margin, a point whose fit
// was not significantly off): steps of that size between points δ apart tilt the dual mesh's
// faces by 10-30°, false sharp edges (fandisk at 0.5%: the fallback took the edges' precision from
// 0.33 to 0.21). Only the fitted points move: the primitives' points stay exact.
std::size_t smooth_fitted_points(Context& ctx, PointCloud& points, const std::vector<char>& on_primitive,
                                 std::span<const Primitive> primitives, double radius, double max_angle_deg,
                                 int passes, bool spread, double max_shift) {
  const std::size_t n = points.size();
  if (!(radius > 0) || passes <= 0 || n == 0) return 0;
  if (on_primitive.size() != n) throw InternalError("smooth_fitted_points: need one projection flag per point");
  const std::vector<int>& is_feature = points.labels.at("is_feature");
  const std::vector<int>& segment = points.labels.at("segment");
  std::vector<std::size_t> fitted;
  for (std::size_t i = 0; i < n; ++i)
    if (on_primitive[i] == 2 && !is_feature[i]) fitted.push_back(i);
  if (fitted.empty()) return 0;
  const KdTree tree(points.positions);
  if (spread) {
    // The non-feature points within the radius of a fitted point move too: the step is on both sides.
    std::vector<char> take(n, 0);
    for (std::size_t i : fitted) take[i] = 1;
    std::vector<char> near(n, 0);
    parallel_for(ctx, n, [&](std::size_t i) {
      if (take[i] || is_feature[i]) return;
      thread_local std::vector<int> idx;
      tree.radius_unsorted(points.positions[i], radius, idx);
      for (int j : idx)
        if (take[std::size_t(j)]) {
          near[i] = 1;
          return;
        }
    });
    for (std::size_t i = 0; i < n; ++i)
      if (near[i]) fitted.push_back(i);
  }
  const auto primitive_of = [&](std::size_t i) -> const Primitive* {
    const int s = segment[i];
    return s >= 0 && std::size_t(s) < primitives.size() ? &primitives[std::size_t(s)] : nullptr;
  };
  const double min_cos = std::cos(max_angle_deg * M_PI / 180.0);
  const double inv = 2.0 / (radius * radius);  // exp(-|d|² / (2 (radius / 2)²))
  std::vector<double> shift(fitted.size(), 0.0), moved(fitted.size(), 0.0);
  for (int pass = 0; pass < passes; ++pass) {
    parallel_for(ctx, fitted.size(), [&](std::size_t k) {
      const std::size_t i = fitted[k];
      const Vec3& x = points.positions[i];
      const Vec3& nrm = points.normals[i];
      const Primitive* prim = primitive_of(i);
      const double own = prim ? signed_distance(*prim, x) : 0.0;
      thread_local std::vector<int> near;
      tree.radius_unsorted(x, radius, near);
      double sw = 0, sh = 0;
      for (int jj : near) {
        const auto j = std::size_t(jj);
        if (is_feature[j] || points.normals[j].dot(nrm) < min_cos) continue;
        const Vec3 d = points.positions[j] - x;
        const double w = std::exp(-d.squaredNorm() * inv);
        sw += w, sh += w * (prim ? signed_distance(*prim, points.positions[j]) - own : d.dot(nrm));
      }
      shift[k] = sw > 0 ? sh / sw : 0.0;
    });
    for (std::size_t k = 0; k < fitted.size(); ++k) {
      const std::size_t i = fitted[k];
      const Primitive* prim = primitive_of(i);
      if (max_shift > 0) {
        const double to = std::clamp(moved[k] + shift[k], -max_shift, max_shift);
        shift[k] = to - moved[k], moved[k] = to;
      }
      points.positions[i] += shift[k] * (prim ? normal_at(*prim, points.positions[i]) : points.normals[i]);
    }
  }
  return fitted.size();
}

std::size_t smooth_fitted_points(Context& ctx, PointCloud& points, const std::vector<char>& on_primitive,
                                 std::span<const Primitive> primitives, const ProjectionParams& params, double delta,
                                 double noise_scale) {
  return smooth_fitted_points(ctx, points, on_primitive, primitives, params.freeform_smooth_radius * delta,
                              params.freeform_smooth_max_angle, params.freeform_smooth_passes,
                              params.freeform_smooth_spread, params.freeform_smooth_max_shift * noise_scale);
}

}  // namespace primrecon
