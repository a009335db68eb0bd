// Own-face planes at acute edges (stage 1, departure in docs/method.md). Internal to normals.cpp.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/types.hpp"
#include "spatial/kdtree.hpp"

#include <cstddef>
#include <vector>

namespace primrecon::normals_detail {

// At an acute edge (outward normals more than 90° apart) a PCA ball that straddles both faces has
// no blend to offer: its least-variance direction is roughly one face's normal, and which face's
// depends on how the ball falls. A point of the other face then carries a line 30–90° off its own
// and its sign is a coin toss (screw at 0.5%: 375 wrong signs at the head's 117° rim). Here the
// candidate planes are the first-pass PCA planes of the point's wider neighbourhood (those of
// points away from the edge are their face's): the two best supported planes whose lines differ
// by more than 30° are refit on their own points, and where the edge they form is acute (normals
// turned away from each other's points more than `min_angle` apart, so that right-angled edges
// never go through the rule), the point takes the line of the face it most likely lies on.
struct EdgePlaneParams {
  double min_angle = 0;   // degrees between the two faces' normals (each turned away from the other face)
  double sigma = 0;       // noise level σ, input units
  double hedge = 0;       // posterior of the less likely face above which the point takes the blend (0 = never)
};

struct EdgePlaneResult {
  std::size_t flagged = 0;  // points whose ball was examined
  double mean_ball = 0;     // mean number of points in the examined balls
  std::size_t refit = 0;    // of those, points whose two candidate planes were refit
  std::size_t changed = 0;  // points given their own face's line (or the blend)
  std::size_t blended = 0;  // of those, points given the two faces' blend (hedge)
};

// `normals`, `centres`: the first-pass PCA planes (normal, centroid); `table`: the PCA's kNN; the
// lines of the points at acute edges are replaced in `normals` (read from a copy: the result
// does not depend on the order of the points or the thread count).
EdgePlaneResult acute_edge_planes(Context& ctx, const std::vector<Vec3>& points, const KdTree& tree,
                                  std::vector<Vec3>& normals, const std::vector<Vec3>& centres,
                                  const KnnTable& table,
                                  const EdgePlaneParams& p);

}  // namespace primrecon::normals_detail
