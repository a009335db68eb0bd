// Removing self-intersections from stage 5's mesh by local smoothing. The dual mesh is built on
// the denoised points, not on the surface they were projected to, so where noise left two
// neighbouring points in each other's way a face can pierce its neighbour (a fold or a fin, a
// fraction of δ deep). Moving the vertices of intersecting faces towards their 1-ring mean
// removes most of them without changing the connectivity.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/params.hpp"
#include "core/types.hpp"

#include <vector>

namespace primrecon {

struct UntangleParams {
  // Rounds of check-and-smooth (default 8; 0 disables the step).
  int max_rounds = 8;
  // Each round moves a vertex this fraction of the way to its 1-ring mean (default 0.5; in (0, 1]).
  double step = 0.5;

  void visit(ParamVisitor& v) {
    v.field("max_rounds", max_rounds, "rounds of smoothing the vertices of self-intersecting faces (0 = off)");
    v.field("step", step, "fraction of the way to the 1-ring mean a vertex moves per round");
  }
};

// Throws UsageError for parameters out of range (run_pipeline checks them before any work).
void validate(const UntangleParams& params);

struct UntangleResult {
  std::size_t pairs_before = 0, pairs_after = 0;  // intersecting face pairs
  std::size_t vertices_moved = 0;
  int rounds = 0;
};

// Smooths the vertices of self-intersecting faces, non-`fixed` ones first; the fixed ones (feature
// points, on their curves) and the 1-ring join in when a round makes no progress. Keeps the
// positions with the fewest intersecting pairs, so it never makes the count worse. Connectivity is
// unchanged.
UntangleResult untangle_self_intersections(Context& ctx, TriangleMesh& mesh, const std::vector<char>& fixed,
                                           const UntangleParams& params);

}  // namespace primrecon
