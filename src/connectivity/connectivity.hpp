// Stage 1 (paper §2.4, T1): oriented normals -> screened Poisson base surface -> restricted
// Voronoi diagram of the points on it -> its dual, the point graph stage 2 segments.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "connectivity/normals.hpp"
#include "core/context.hpp"
#include "core/mesh_topology.hpp"
#include "core/types.hpp"
#include "poisson/screened_poisson.hpp"
#include "rpd/restricted_power_diagram.hpp"

#include <cstddef>
#include <vector>

namespace primrecon {

inline RpdParams graph_rvd_params() {
  RpdParams p;
  p.regrow_rings = 0;
  p.min_component_faces = 0;
  p.max_large_hole_edges = 0;
  return p;
}

// The three steps' parameters; each group has its own visit() (CLI groups "normals",
// "poisson", "rvd").
struct ConnectivityParams {
  NormalParams normals;
  PoissonParams poisson;
  // Depth from δ, cells ≤ 1.0δ (default 1.0 here): depth 7 at 20k–50k points, about half the
  // time of depth 8 at the same graph F1; 1.5δ (depth 6 at 20k) cost flange EF1 0.99 -> 0.92.
  PoissonResolution resolution{1.0};
  // Without the hole regrowing, the large-hole fill and the small-piece removal of stage 5 (all 0): the graph only
  // gives stage 2 its neighbourhoods, and those repairs would change them (not measured there).
  RpdParams rvd = graph_rvd_params();
  // Use the input's normals instead of estimating them, when it has some (default false: the
  // paper estimates them; input normals are trusted only for their sign and consistency).
  bool use_input_normals = false;
};

struct ConnectivityDiagnostics {
  NormalsDiagnostics normals;
  PoissonDiagnostics poisson;
  RpdDiagnostics rvd;
  MeshTopology graph_topology;        // of the returned graph
  int poisson_depth = 0;              // the depth used
  std::size_t hidden_points = 0;      // points in no face of the graph (cell missed, or removed by the repair)
  std::size_t faces_against_normals = 0;  // graph faces whose normal opposes their vertices' mean normal
  double seconds_normals = 0, seconds_poisson = 0, seconds_rvd = 0, seconds_total = 0;
};

struct ConnectivityResult {
  std::vector<Vec3> normals;          // oriented outward, one per input point
  TriangleMesh base_surface;          // screened Poisson surface, input frame
  // Vertices = the input points in input order (vertex_normals = `normals`); faces = the
  // restricted Delaunay triangles, repaired into a closed, outward-oriented 2-manifold.
  TriangleMesh graph;
  std::vector<int> hidden_points;     // increasing indices, in no face of the graph
  ConnectivityDiagnostics diagnostics;
};

// Works in the normalised frame (core/normalize.hpp) and returns everything in the input's.
// Throws InputError for fewer than 4 points or non-finite coordinates; Cancelled through the
// Context's progress callback.
ConnectivityResult build_connectivity(Context& ctx, const PointCloud& raw, const ConnectivityParams& params);

}  // namespace primrecon
