// Sign rules of stage 1's orientation after the traversal (paper §2.4, departures in
// docs/method.md): the consistency passes, with their two-sheet rule and the neighbourhoods
// across thin walls. Internal to normals.cpp.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "connectivity/normals_detail.hpp"
#include "core/context.hpp"
#include "core/types.hpp"
#include "spatial/kdtree.hpp"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace primrecon::normals_detail {

// Neighbourhoods across a thin wall (`wall_reach`). On a wall about as thick as the noise, a
// point's k nearest hold few points of the other sheet, so neither the plain vote nor the
// two-sheet rule sees the wall, and near the mid-plane the vote is a coin toss (thin_plate at 0.5%:
// 2,659 wrong points that had not crossed the mid-plane). Here a point takes the ball of
// `wall_reach` × its k-neighbour reach; the ball's plane is the wall's axis (the ball spans both
// sheets and is wider than the wall, so noise hardly tilts it, while the point's own PCA normal
// can be 30° off); the ball's points within one reach of the axis line whose normals lie along the
// axis split into two sheets by a 1D 2-means of their offsets. A row is kept where both sheets
// hold ≥ 20% of them and their means are ≥ max(wall_separation σ, 0.25 reach) apart; the passes
// then use it (see consistency_passes).
struct WallGroups {
  std::vector<std::size_t> start;  // CSR over points
  std::vector<int> nb;             // j + 1 for a neighbour above the mid-plane (along +n_i), −(j + 1) below
  std::vector<std::int8_t> side;   // the point's own side: +1 above, −1 below, 0 = no two-sheet row
  std::vector<Vec3> axis;          // the wall's axis (unit; "above" is along it), zero without a row
  std::size_t rows = 0;
};

// σ = the cloud's noise level; reach_factor = wall_reach, separation = wall_separation (NormalParams).
// Rows only where `table` is the PCA's kNN table of `points` (no rule otherwise).
WallGroups wall_groups(Context& ctx, const std::vector<Vec3>& points, const std::vector<Vec3>& normals,
                       const KnnTable& table, const KdTree& tree, double sigma, double reach_factor,
                       double separation);

// The traversal decides each sign from the neighbours visited before it, through one tree
// edge's worth of evidence; under noise, points whose normal is nearly perpendicular to the
// truth (near sharp edges) then get a sign that is a coin toss. Each pass re-decides every sign
// by the sum of n_i·n_j over its whole PCA neighbourhood (the graph when there is no kNN table),
// i.e. by the side of the neighbours' mean oriented normal: ~4x more votes than the tree's one.
// Neighbours vote with the PCA refit's weight exp(-(offset/h)²), h = max(tolerance × σ, 0.1 ×
// reach), so that the other sheet of a clean thin wall, which did not pull the plane, does not
// vote either; under noise h is wide and every neighbour votes. Plain dot products, not the
// mirrored rule: with noise-level offsets the mirror term only adds noise (measured, see
// docs/method.md). Where the neighbourhood holds two outward sheets (the two-sheet rule,
// `slab_share`) the side of their mid-plane decides instead. Points with a `fixed` (visibility)
// sign are not re-decided. Jacobi passes: decisions use the previous pass's signs, so the result
// does not depend on the thread count.
// Returns the number of sign flips.
std::size_t consistency_passes(Context& ctx, const std::vector<Vec3>& points, std::vector<Vec3>& normals,
                               const Graph& g, const KnnTable* table, double sigma, double tolerance, int passes,
                               double slab_share, const std::vector<std::int8_t>& fixed, const WallGroups& wall);

}  // namespace primrecon::normals_detail
