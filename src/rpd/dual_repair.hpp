// Internal to src/rpd: turns the raw restricted Delaunay triangles into a closed, consistently
// oriented 2-manifold, counting every change.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/types.hpp"

#include <cstddef>
#include <vector>

namespace primrecon::rpd_detail {

// See RpdParams for each (same names, same defaults).
struct RepairLimits {
  int max_hole_edges = 32;
  int min_component_faces = 16;  // 0 or 1 keeps every piece
  int regrow_rings = 3;          // 0: a hole ear clipping cannot close stays open
  int max_large_hole_edges = 1024;  // 0: holes longer than max_hole_edges stay open
  bool close_crossing = true;       // keep a crossing fill rather than leave a hole open (long holes; regrown loops of any)
};

struct RepairCounts {
  std::size_t nonmanifold_removed = 0;
  std::size_t nonmanifold_vertex_removed = 0;
  std::size_t holes_filled = 0;
  std::size_t hole_triangles_added = 0;
  std::size_t holes_left = 0;
  std::size_t holes_too_large = 0;     // of holes_left: loops longer than max_hole_edges
  std::size_t holes_regrown = 0;       // of holes_filled: closed only after removing faces round them
  std::size_t holes_filled_large = 0;  // of holes_filled: longer than max_hole_edges (fill_planar_loop)
  std::size_t hole_faces_removed = 0;  // faces removed by that regrowing
  std::size_t holes_closed_crossing = 0;  // of holes_filled: fills kept although they cross other faces
  std::size_t holes_regrown_crossing = 0;  // of those: a regrown loop's, the last resort of fill_holes
  std::size_t holes_untraced = 0;          // of holes_regrown: boundaries not traced into one oriented loop
  std::vector<Triangle> crossing_fill;    // those fills' triangles, as added
  std::size_t orientation_flips = 0;
  std::size_t small_component_faces_removed = 0;  // faces of components below min_component_faces
};

// `faces` index `positions`; the initial orientation of each face is its preferred one (it came
// from the surface's normal). Deterministic: the result depends only on the input order.
void repair_dual(Context& ctx, std::vector<Triangle>& faces, const std::vector<Vec3>& positions,
                 const RepairLimits& limits, RepairCounts& counts);

}  // namespace primrecon::rpd_detail
