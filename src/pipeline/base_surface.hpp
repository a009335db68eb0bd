// The base-surface checks of stages 3 and 4 (base_check.hpp) with ProjectionParams' scaling, as
// run_pipeline applies them: one code path for `reconstruct`, `primrecon denoise` and bench_denoise.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/types.hpp"
#include "features/features.hpp"
#include "pipeline/base_check.hpp"
#include "pipeline/projection.hpp"

#include <vector>

namespace primrecon {

// The lengths the checks are scaled by, in the frame of `base` and the points.
struct BaseSurfaceScale {
  double noise_scale = 0;  // median robust patch scale (robust_patch_scale of the points before stage 3)
  double delta = 0;        // average spacing δ
};

// Stage 3's feature points off `base` are dropped (drop_features_off_base_surface with
// base_feature_max_offset × noise scale, at least base_feature_min_offset × the local spacing of
// `points` (the input points) and × δ, over base_feature_radius × δ). Returns the number dropped;
// an empty base drops none.
std::size_t drop_features_off_base(Context& ctx, FeatureResult& features, const TriangleMesh& base,
                                   const std::vector<Vec3>& points, const ProjectionParams& params,
                                   const BaseSurfaceScale& scale);

// After project_onto_primitives (whose `on_primitive` flags it takes), the surface points off `base`
// move onto it (move_onto_base_surface with base_move_threshold and the base_* fields). Does nothing
// when base_max_offset or max_rms_ratio is 0 or `base` is empty.
BaseSurfaceCheckCounts move_points_onto_base(Context& ctx, PointCloud& points, const TriangleMesh& base,
                                             const std::vector<Vec3>& feature_points,
                                             const std::vector<char>& on_primitive, const ProjectionParams& params,
                                             const BaseSurfaceScale& scale);

}  // namespace primrecon
