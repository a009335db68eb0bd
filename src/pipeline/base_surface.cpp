// SPDX-License-Identifier: GPL-3.0-or-later
#include "pipeline/base_surface.hpp"

#include "core/parallel.hpp"
#include "spatial/kdtree.hpp"

#include <algorithm>

namespace primrecon {

std::size_t drop_features_off_base(Context& ctx, FeatureResult& features, const TriangleMesh& base,
                                   const std::vector<Vec3>& points, const ProjectionParams& pp,
                                   const BaseSurfaceScale& scale) {
  if (base.faces.empty() || pp.base_feature_max_offset <= 0 || features.size() == 0) return 0;
  const double noise_offset = pp.base_feature_max_offset * scale.noise_scale;
  std::vector<double> max_offset(features.size(), std::max(noise_offset, pp.base_feature_min_offset * scale.delta));
  if (pp.base_feature_spacing_k > 0 && points.size() > 1) {
    // Screened Poisson rounds a crease over a width that follows the local sampling, so on a
    // non-uniform input the floor follows the spacing there (never below δ's).
    const KdTree tree(points);
    const std::vector<double> spacing = point_spacing(ctx, tree);
    parallel_for(ctx, features.size(), [&](std::size_t i) {
      thread_local std::vector<int> idx;
      thread_local std::vector<double> sq;
      tree.knn(features.positions[i], pp.base_feature_spacing_k, idx, sq);
      double local = 0;
      for (int j : idx) local += spacing[std::size_t(j)];
      if (!idx.empty()) local /= double(idx.size());
      max_offset[i] = std::max(noise_offset, pp.base_feature_min_offset * std::max(scale.delta, local));
    });
  }
  return drop_features_off_base_surface(ctx, features, base, max_offset, pp.base_feature_radius * scale.delta);
}

BaseSurfaceCheckCounts move_points_onto_base(Context& ctx, PointCloud& points, const TriangleMesh& base,
                                             const std::vector<Vec3>& feature_points,
                                             const std::vector<char>& on_primitive, const ProjectionParams& pp,
                                             const BaseSurfaceScale& scale) {
  if (pp.base_max_offset <= 0 || pp.max_rms_ratio <= 0 || base.faces.empty()) return {};
  const double delta = scale.delta;
  const BaseSurfaceMove move{.max_offset = base_move_threshold(pp, scale.noise_scale, delta),
                             .feature_margin = pp.base_feature_margin * delta,
                             .trust_primitives = pp.base_trust_primitives,
                             .trust_max_angle = pp.base_trust_max_angle,
                             .normal_radius = pp.base_normal_radius * delta,
                             .max_turn_deg = pp.base_max_turn,
                             .turn_radius = pp.base_turn_radius * delta,
                             .crease_radius = pp.base_crease_radius * delta};
  return move_onto_base_surface(ctx, points, base, feature_points, move, on_primitive);
}

}  // namespace primrecon
