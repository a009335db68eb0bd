// A stand-in for stage 1 while `build_connectivity` (src/connectivity) is not available to stage 2:
// unoriented PCA normals and the symmetric kNN graph. Stage 2 needs neither orientation nor a
// manifold graph, so this is enough to segment raw points; the real stage 1 is preferred.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/types.hpp"
#include "segmentation/graph.hpp"

#include <vector>

namespace primrecon {

// PCA normals of the k nearest points (the point included); sign arbitrary but deterministic.
std::vector<Vec3> pca_normals_standin(Context& ctx, const std::vector<Vec3>& points, int k = 16);

// Adds edges to the k nearest points for every vertex without neighbours (e.g. points hidden from
// stage 1's restricted Delaunay triangulation), so that each point can join a patch.
PointGraph connect_isolated(Context& ctx, const std::vector<Vec3>& points, const PointGraph& graph, int k = 6);

}  // namespace primrecon
