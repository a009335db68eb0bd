// Internal to src/rpd: turns the raw restricted Delaunay triangles into a closed, consistently
// oriented 2-manifold, counting every change.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/types.hpp"

#include <cstddef>
#include <vector>

namespace primrecon::rpd_detail {

struct RepairCounts {
  std::size_t nonmanifold_removed = 0;
  std::size_t nonmanifold_vertex_removed = 0;
  std::size_t holes_filled = 0;
  std::size_t hole_triangles_added = 0;
  std::size_t holes_left = 0;
  std::size_t orientation_flips = 0;
};

// `faces` index `positions`; the initial orientation of each face is its preferred one (it came
// from the surface's normal). Deterministic: the result depends only on the input order.
void repair_dual(Context& ctx, std::vector<Triangle>& faces, const std::vector<Vec3>& positions, int max_hole_edges,
                 RepairCounts& counts);

}  // namespace primrecon::rpd_detail
