// The last step of T4's projection (our addition, issue 7): points that stage 2's primitives leave
// off the surface that stage 1's screened Poisson base surface still follows go onto that surface.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/types.hpp"
#include "features/features.hpp"

#include <vector>

namespace primrecon {

// A projection flag set after project_onto_primitives on points projected onto a thin wall's fitted
// sheet where the wall's fit overruled most of stage 1's signs (SegmentationResult::wall_sheet 2):
// spared whatever the base surface says, since that surface was made from those signs
// (docs/method.md "Wall sheets").
inline constexpr char kOnWallSheet = 3;

// Sets kOnWallSheet on the points flagged 1 (on their primitive) whose segment has wall_sheet 2.
void mark_wall_sheets(const std::vector<int>& segment, const std::vector<char>& wall_sheet, std::vector<char>& on_primitive);

struct BaseSurfaceCheckCounts {
  std::size_t checked = 0;        // non-feature points beyond the margin round the feature points
  std::size_t moved = 0;          // of those, put onto the base surface
  std::size_t spared_primitive = 0;  // farther than max_offset, but left on the primitive that explains them
  std::size_t spared_rounded = 0;    // farther than max_offset, but the base surface turns there (a crease)
  std::size_t spared_crease = 0;     // farther than max_offset, but near a crease between two patches
  std::size_t unexplained = 0;       // moved although on a primitive: the base surface faces another way there
};

// What move_onto_base_surface() spares. Every length is absolute (the caller scales it).
struct BaseSurfaceMove {
  double max_offset = 0;      // points farther than this from the base surface move (<= 0: none)
  double feature_margin = 0;  // ... unless this close to a feature point
  // ... or unless the point's projection flag (project_onto_primitives' on_primitive) is in
  // 1..trust_primitives: 1 spares points on a primitive, 2 also those on a bias-shifted one.
  int trust_primitives = 0;
  // ... as long as the base surface's normal at their foot point is within this (degrees) of theirs.
  double trust_max_angle = 30;
  // The base normal there: the area-weighted mean over the faces whose centroids lie within this of
  // the foot point (0 = the foot's face alone).
  double normal_radius = 0;
  // ... or unless the base surface's face normals within turn_radius of the foot point turn by
  // more than max_turn_deg from the foot's (the smooth surface rounds a crease there; 0 = no test).
  double max_turn_deg = 0;
  double turn_radius = 0;
  // ... or unless a point of another patch within crease_radius (on its primitive, when the flags are
  // given) has a normal at an angle in [crease_min_angle, 180 - crease_min_angle] to the point's
  // (a crease between two primitives, found by stage 3 or not; 0 = no test). Needs label "segment".
  double crease_radius = 0;
  double crease_min_angle = 30;
};

// A non-feature point farther than `m.max_offset` from `base` (stage 1's Poisson surface, same
// frame) and not spared by `m` moves to its closest point on `base`, with that face's normal. Near
// feature curves, on primitives that explain their points, and where the base surface bends, the
// primitives are trusted instead: a smooth surface rounds a crease, found or not. `on_primitive`
// (one flag per point, may be empty when m.trust_primitives is 0). Deterministic for any thread count.
BaseSurfaceCheckCounts move_onto_base_surface(Context& ctx, PointCloud& points, const TriangleMesh& base,
                                              const std::vector<Vec3>& feature_points, const BaseSurfaceMove& m,
                                              const std::vector<char>& on_primitive = {});

// Stage 3's feature points whose mean distance to `base`, over the feature points within `radius`
// of them (themselves included), exceeds their `max_offset` (one per feature point) are removed, with the curve edges that touch
// them; corners are removed like any other point. A curve between two primitives that meet off
// the part (a band or a face the GA absorbed into them, a primitive that only approximates a
// free-form face) runs there, where the smooth base surface does not; a true crease is rounded by
// the base surface by less. The mean over the neighbours keeps one noisy sample from cutting a
// true curve. Returns the number removed; an empty base does nothing, a point whose max_offset is
// <= 0 stays.
std::size_t drop_features_off_base_surface(Context& ctx, FeatureResult& features, const TriangleMesh& base,
                                           const std::vector<double>& max_offset, double radius);

}  // namespace primrecon
