// Stage 5 (paper §2.7): a second screened Poisson surface through the denoised and feature
// points, their restricted power diagram on it with the weights of equation (3.2), and its dual
// mesh carried back to the points' own positions.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/mesh_topology.hpp"
#include "core/types.hpp"
#include "poisson/screened_poisson.hpp"
#include "reconstruction/edge_flips.hpp"
#include "reconstruction/power_weights.hpp"
#include "rpd/restricted_power_diagram.hpp"

#include <vector>

namespace primrecon {

struct ReconstructionParams {
  // The second surface's depth from δ: cells ≤ 1.5δ (on 20k-point parts depth 6 instead of 8,
  // 4x faster at equal F1, NC and EF1).
  PoissonResolution resolution;
  PoissonParams poisson;      // base surface (its depth is used when resolution.cell_spacing is 0)
  PowerWeightParams weights;  // equation (3.2) by default
  RpdParams rpd;              // restricted power diagram and repair of its dual
  EdgeFlipParams flips;       // feature-aligning edge flips on the dual (our addition)
};

struct ReconstructionResult {
  // Vertices: the input points that the dual uses, at their input positions, in input order;
  // vertex label "point" gives each vertex's index in the input cloud.
  TriangleMesh mesh;
  TriangleMesh base_surface;
  std::vector<double> weights;   // per input point, squared length (empty for scheme "none")
  MeshTopology topology;         // of `mesh`
  std::size_t unused_points = 0; // input points in no triangle (hidden cells, duplicates)
  PoissonDiagnostics poisson;
  int poisson_depth = 0;         // the depth used
  int surface_retries = 0;       // Poisson reruns with a 1.25x larger cube because the surface was open
  RpdDiagnostics rpd;
  // Per face of `mesh`: 1 for a face on the vertices of a hole fill that crosses other faces, kept
  // so that the mesh is closed (RpdParams::close_crossing_holes). Smoothing cannot undo such a crossing (it
  // spans the hole), so the untangling leaves these faces alone and only counts them.
  std::vector<char> crossing_fill;
  // Per vertex of `mesh`: its point's position on the base surface (RpdResult::seed_on_surface).
  std::vector<Vec3> on_surface;
  EdgeFlipResult flips;
  double seconds_poisson = 0, seconds_weights = 0, seconds_rpd = 0, seconds_flips = 0;
};

// `cloud` needs oriented normals; an int label "is_feature" marks feature points and "segment"
// (optional) the patches, which together say where the edge flips may act. `spacing` is the
// average spacing δ (0: computed here). Throws InputError for fewer than 4 points or no normals.
ReconstructionResult reconstruct_surface(Context& ctx, const PointCloud& cloud, double spacing,
                                         const ReconstructionParams& params);

}  // namespace primrecon
