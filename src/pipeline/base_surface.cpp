// SPDX-License-Identifier: GPL-3.0-or-later
#include "pipeline/base_surface.hpp"

#include <algorithm>

namespace primrecon {

std::size_t drop_features_off_base(Context& ctx, FeatureResult& features, const TriangleMesh& base,
                                   const ProjectionParams& pp, const BaseSurfaceScale& scale) {
  if (base.faces.empty()) return 0;
  const double max_offset = pp.base_feature_max_offset > 0
                                ? std::max(pp.base_feature_max_offset * scale.noise_scale,
                                           pp.base_feature_min_offset * scale.delta)
                                : 0.0;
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
