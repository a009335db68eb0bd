// Internal to src/rpd: the last-resort filling of holes longer than the ear clipper's limit.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/types.hpp"

#include <cstdint>
#include <functional>
#include <vector>

namespace primrecon::rpd_detail {

// Triangulates the closed loop `loop` (vertex indices into `p`, oriented so that the triangles
// (a, b, c) taken in loop order face like the surrounding mesh) in the plane of its Newell normal:
// the loop is projected onto that plane and, when the projection is a simple polygon, clipped ear
// by ear (an ear is convex and holds no other loop vertex; the sharpest ear first). The result is
// a planar triangulation lifted back to the loop's own positions, a height field over that plane,
// so its triangles cannot intersect one another. An ear whose new diagonal `exists` is skipped.
// Empty when the projection is not simple, or no ear is left (nothing is changed).
std::vector<Triangle> fill_planar_loop(const std::vector<int>& loop, const std::vector<Vec3>& p,
                                       const std::function<bool(std::uint64_t)>& exists);

// Whether the triangles `added` meet one another, or an alive face of `faces` near them, other than
// along what they share (exact predicates, src/eval's self-intersection test).
bool fill_meets_others(Context& ctx, const std::vector<Triangle>& faces, const std::function<bool(std::size_t)>& alive,
                       const std::vector<Vec3>& p, const std::vector<Triangle>& added);

}  // namespace primrecon::rpd_detail
