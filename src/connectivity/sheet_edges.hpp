// Orientation-graph edges that jump across a thin wall (stage T1, paper §2.4).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "connectivity/normals_detail.hpp"
#include "core/context.hpp"
#include "core/types.hpp"

#include <cstddef>
#include <vector>

namespace primrecon::normals_detail {

// `g` without its edges (i, j) across two parallel sheets: normal lines within 30° of each other
// and each endpoint off the other's tangent plane, |n·d| ≥ elevation·|d| at both ends and
// ≥ offset (input units) at both ends, d = p_j − p_i. Such an edge joins a wall's two sides, whose
// normals are opposed although their lines agree, so any sign rule over it flips one side. Edges
// within a sheet lie in its tangent plane (|n·d| ≈ noise) and edges across a sharp edge have
// |n_i·d|² + |n_j·d|² ≤ |d|² for a right angle, so neither is taken. `dropped` gets the count.
Graph drop_cross_sheet_edges(Context& ctx, const std::vector<Vec3>& points, const std::vector<Vec3>& normals,
                             const Graph& g, double elevation, double offset, std::size_t* dropped);

}  // namespace primrecon::normals_detail
