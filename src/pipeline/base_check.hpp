// The last step of T4's projection (our addition, issue 7): points that stage 2's primitives leave
// off the surface that stage 1's screened Poisson base surface still follows go onto that surface.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/types.hpp"
#include "features/features.hpp"

#include <vector>

namespace primrecon {

struct BaseSurfaceCheckCounts {
  std::size_t checked = 0;  // non-feature points beyond the margin round the feature points
  std::size_t moved = 0;    // of those, put onto the base surface
};

// A non-feature point farther than `max_offset` from `base` (stage 1's Poisson surface, same frame)
// and farther than `feature_margin` from every point of `feature_points` moves to its closest point
// on `base`, with that face's normal. Near feature curves the primitives are trusted instead: a
// smooth surface rounds the crease there. Both lengths are absolute (the caller scales them);
// max_offset <= 0 or an empty base does nothing. Deterministic for any thread count.
BaseSurfaceCheckCounts move_onto_base_surface(Context& ctx, PointCloud& points, const TriangleMesh& base,
                                              const std::vector<Vec3>& feature_points, double max_offset,
                                              double feature_margin);

// Stage 3's feature points whose mean distance to `base`, over the feature points within `radius`
// of them (themselves included), exceeds `max_offset` are removed, with the curve edges that touch
// them; corners are removed like any other point. A curve between two primitives that meet off
// the part (a band or a face the GA absorbed into them, a primitive that only approximates a
// free-form face) runs there, where the smooth base surface does not; a true crease is rounded by
// the base surface by less. The mean over the neighbours keeps one noisy sample from cutting a
// true curve. Returns the number removed; max_offset <= 0 or an empty base does nothing.
std::size_t drop_features_off_base_surface(Context& ctx, FeatureResult& features, const TriangleMesh& base,
                                           double max_offset, double radius);

}  // namespace primrecon
