// Normals at acute edges (stage 1, departures in docs/method.md). Internal to normals.cpp.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/types.hpp"

#include <cstddef>
#include <vector>

namespace primrecon::normals_detail {

// Where a point's PCA ball straddles both faces of an acute edge, one plane fitted to the ball is
// either a blend or the wrong face's plane, and which of the two depends on how the ball happens
// to fall (freeform at 0.5%: 695 of 819 wrong normals lie within 4σ of its 35–88° cap edges and
// carry a line that is not their own). Here the ball splits into two planes by 2-plane k-means
// (started from the plane of the `own` nearest and the points far from it), and the point's face is
// decided by its likelihood under each half-plane: for a half-plane bounded by the crease line, at
// in-plane distance a from the line (positive on the face's side) and offset b from the plane,
// p(x | face) ∝ exp(−b²/2σ²) Φ(a/σ) (Gaussian noise of σ, uniform density on the face).
struct WedgeParams {
  double sigma = 0;          // noise level σ, input units (> 0)
  double max_cos = 0;        // the rule applies where cos(wedge angle) > max_cos (the wedge is sharper)
  double hedge = 0;          // posterior of the less likely face above which the normal is the blend
};

struct WedgeNormal {
  bool found = false;        // false: no acute two-plane split in the ball (keep the ordinary fit)
  Vec3 normal = Vec3::UnitZ();  // the point's face's normal, or the blend (unit, arbitrary sign)
  double minority = 0;       // posterior of the less likely face
  bool blended = false;
  Vec3 face_a = Vec3::UnitZ(), face_b = Vec3::UnitZ();  // the two planes' normals, each turned away from the other face
  double opening = 0;        // cos of the wedge's opening angle
};

// row: the ball's point indices (sorted by distance, the point itself first), n entries; `own`:
// how many of the nearest seed the first plane.
WedgeNormal wedge_normal(const std::vector<Vec3>& points, const int* row, std::size_t n, std::size_t own,
                         const WedgeParams& p);

}  // namespace primrecon::normals_detail
