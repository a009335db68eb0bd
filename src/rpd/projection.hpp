// Internal to src/rpd: closest points on a triangle mesh (kd-tree of triangle centroids with a
// search bound that makes the answer exact up to rounding).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/types.hpp"

#include <vector>

namespace primrecon::rpd_detail {

// The closest point of `surface` to every query, in parallel; distance[i] = |query - closest|,
// face[i] the surface face it lies on.
// Closest point of triangle (a, b, c) to p.
Vec3 closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

std::vector<Vec3> closest_points(Context& ctx, const TriangleMesh& surface, const std::vector<Vec3>& queries,
                                 std::vector<double>& distance, std::vector<int>& face);

}  // namespace primrecon::rpd_detail
