// Internal to src/rpd: closest points on a triangle mesh (CGAL AABB tree underneath).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/types.hpp"

#include <vector>

namespace primrecon::rpd_detail {

// The closest point of `surface` to every query, in parallel; distance[i] = |query - closest|.
std::vector<Vec3> closest_points(Context& ctx, const TriangleMesh& surface, const std::vector<Vec3>& queries,
                                 std::vector<double>& distance);

}  // namespace primrecon::rpd_detail
