// Screened Poisson surface reconstruction (Kazhdan & Hoppe 2013) of points with oriented
// normals: the base surface of stages 1 and 5. The implementation (Open3D 0.16's copy of
// PoissonRecon) stays behind this interface.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/mesh_topology.hpp"
#include "core/params.hpp"
#include "core/types.hpp"

#include <cstddef>
#include <vector>

namespace primrecon {

struct PoissonParams {
  // Octree depth: the finest grid has 2^depth cells along the longest side of the bounding cube
  // (default 8; 9 for 50k+ points of detailed parts, at ~4x the time).
  int depth = 8;
  // Bounding cube = this factor times the points' bounding box (default 1.1).
  double scale = 1.1;
  // Linear interpolation of the iso-vertex positions (default true: closer to the points; false
  // = PoissonRecon's default midpoint placement).
  bool linear_fit = true;
  // Drop the vertices whose sample density is below this quantile of all densities, in [0, 1)
  // (default 0 = keep everything: a closed surface). Trimming opens holes; for open scans only.
  double trim_quantile = 0.0;
  // Keep only face-connected components whose area is at least this fraction of the largest
  // one's (default 0.01: removes the small spurious bubbles Poisson leaves in empty space).
  double min_component_area = 0.01;
  // Solver threads (default 1; 0 = the Context's thread count). PoissonRecon's thread pool
  // busy-waits: on this shared 2-core machine under load, 2 threads took 57.6 s wall / 13.5 s
  // CPU where 1 thread took 2.9 s / 0.8 s (depth 6, 8k points). See docs/method.md.
  int threads = 1;

  void visit(ParamVisitor& v);
};

struct PoissonDiagnostics {
  std::size_t input_points = 0;
  std::size_t vertices = 0, faces = 0;       // of the returned mesh
  std::size_t trimmed_vertices = 0;          // removed by trim_quantile
  std::size_t removed_components = 0;        // small components dropped (min_component_area)
  std::size_t removed_unreferenced = 0;      // vertices in no face after the clean-up
  bool flipped = false;                      // faces were reversed to point outward
  double signed_volume = 0;                  // of the returned mesh, input units cubed (> 0: outward)
  MeshTopology topology;                     // of the returned mesh
  int threads = 0;                           // thread count handed to the solver
  double seconds = 0;                        // solver + conversion + clean-up
};

struct PoissonResult {
  TriangleMesh mesh;                         // faces oriented outward; vertex scalar "density"
  PoissonDiagnostics diagnostics;
};

// Octree depth from the point spacing rather than a fixed number: the base surfaces of stages 1
// and 5 only carry a restricted diagram of the points, so cells about as fine as the points are
// enough (docs/method.md, stages 1 and 5).
struct PoissonResolution {
  // Octree cell size in multiples of the average spacing δ (default 1.5); the depth is the
  // smallest whose cells are at most this large, within [5, 10]. 0 = use the fixed depth.
  double cell_spacing = 1.5;

  void visit(ParamVisitor& v) {
    v.field("cell_spacing", cell_spacing, "Poisson octree cell size in multiples of the average spacing, sets the "
                                          "depth (0 = use the depth parameter)");
  }
};

// The depth PoissonResolution asks for, points of bounding-box longest side `longest_side` and
// spacing `spacing` (same units), cube = params.scale x the box.
int poisson_depth_for_spacing(const PoissonParams& params, const PoissonResolution& resolution, double longest_side,
                              double spacing);


// Needs one unit normal per point, consistently oriented outward. Throws InputError for fewer
// than 3 points, missing or non-finite normals, or an empty reconstruction; UsageError for
// parameters out of range.
PoissonResult screened_poisson(Context& ctx, const PointCloud& cloud, const PoissonParams& params);

}  // namespace primrecon
