// SPDX-License-Identifier: GPL-3.0-or-later
#include "pipeline/base_check.hpp"

#include "core/parallel.hpp"
#include "eval/surface_distance.hpp"
#include "spatial/kdtree.hpp"

namespace primrecon {

BaseSurfaceCheckCounts move_onto_base_surface(Context& ctx, PointCloud& points, const TriangleMesh& base,
                                              const std::vector<Vec3>& feature_points, double max_offset,
                                              double feature_margin) {
  BaseSurfaceCheckCounts counts;
  if (max_offset <= 0 || base.faces.empty() || points.size() == 0) return counts;
  const std::vector<int>& is_feature = points.labels.at("is_feature");
  const std::size_t n = points.size();
  const KdTree features(feature_points);
  std::vector<char> checked(n, 0);
  parallel_for(ctx, n, [&](std::size_t i) {
    if (is_feature[i]) return;
    double d2 = 0;
    if (!feature_points.empty() && features.nearest(points.positions[i], &d2) >= 0 &&
        d2 <= feature_margin * feature_margin)
      return;
    checked[i] = 1;
  });
  std::vector<std::size_t> query_index;
  std::vector<Vec3> queries;
  for (std::size_t i = 0; i < n; ++i)
    if (checked[i]) query_index.push_back(i), queries.push_back(points.positions[i]);
  counts.checked = queries.size();
  if (queries.empty()) return counts;
  const SurfaceDistance surface(base);
  const std::vector<ClosestPoint> closest = surface.closest_all(ctx, queries);
  for (std::size_t q = 0; q < queries.size(); ++q) {
    if (closest[q].distance <= max_offset || closest[q].face < 0) continue;
    const std::size_t i = query_index[q];
    const Triangle& t = base.faces[std::size_t(closest[q].face)];
    const Vec3 normal = (base.vertices[std::size_t(t[1])] - base.vertices[std::size_t(t[0])])
                            .cross(base.vertices[std::size_t(t[2])] - base.vertices[std::size_t(t[0])]);
    points.positions[i] = closest[q].point;
    // The Poisson surface is oriented outward; a degenerate face leaves the point's normal as it was.
    if (const double len = normal.norm(); len > 0) points.normals[i] = normal / len;
    ++counts.moved;
  }
  return counts;
}

std::size_t drop_features_off_base_surface(Context& ctx, FeatureResult& f, const TriangleMesh& base,
                                           double max_offset, double radius) {
  const std::size_t m = f.size();
  if (max_offset <= 0 || base.faces.empty() || m == 0) return 0;
  const SurfaceDistance surface(base);
  const std::vector<ClosestPoint> closest = surface.closest_all(ctx, f.positions);
  const KdTree tree(f.positions);
  std::vector<char> keep(m, 1);
  parallel_for(ctx, m, [&](std::size_t i) {
    thread_local std::vector<int> idx;
    tree.radius(f.positions[i], radius, idx);
    double sum = closest[i].distance;
    std::size_t count = 1;
    for (int j : idx)
      if (std::size_t(j) != i) sum += closest[std::size_t(j)].distance, ++count;
    if (sum / double(count) > max_offset) keep[i] = 0;
  });
  return keep_features(f, keep);
}

}  // namespace primrecon
