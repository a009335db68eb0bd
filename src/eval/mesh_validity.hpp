// Mesh validity: the combinatorial counts of core/mesh_topology.hpp plus zero-area faces,
// orientation and self-intersecting face pairs.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/mesh_topology.hpp"
#include "core/types.hpp"

#include <utility>
#include <Eigen/Geometry>

#include <functional>
#include <vector>

namespace primrecon {

struct SelfIntersections {
  std::size_t pairs = 0;                       // face pairs that intersect beyond their shared vertices/edge
  std::vector<std::pair<int, int>> examples;   // the first few pairs (i < j), sorted
};

// Face pairs whose triangles intersect other than along what they share. Vertices are matched
// by exact position, so an unwelded copy of a vertex does not make its fan intersect. Faces
// with a repeated index or zero area are skipped (they are counted as degenerate). Exact
// predicates (CGAL Epick). At most `max_examples` pairs are listed. With `active_faces` (one flag
// per face), only the pairs with at least one active face are tested and counted.
SelfIntersections self_intersections(Context& ctx, const TriangleMesh& mesh, std::size_t max_examples = 20,
                                     const std::vector<char>& active_faces = {});

// Whether the faces `added` (indices into `vertices`) meet, beyond what they share, each other or a
// face f of `faces` with candidate(f) whose bounding box meets `box`. Only those faces go to
// self_intersections, on their own vertices (it welds by position, which costs a map over every
// vertex it is given), so a repair can test a local change cheaply.
bool added_faces_meet_others(Context& ctx, const std::vector<Vec3>& vertices, const std::vector<Triangle>& faces,
                             const std::function<bool(std::size_t)>& candidate, const Eigen::AlignedBox3d& box,
                             const std::vector<Triangle>& added);

// Faces with three distinct indices whose corners are collinear (exact predicate).
std::size_t count_zero_area_faces(const TriangleMesh& mesh);

struct MeshValidity {
  MeshTopology topology;
  std::size_t faces = 0, vertices = 0;
  std::size_t zero_area_faces = 0;  // distinct indices but collinear corners (exact orientation test)
  SelfIntersections self_intersections;
  double signed_volume = 0.0;       // > 0 for a closed mesh whose faces wind outwards
  bool closed_manifold = false;     // topology.closed_manifold()
  // Closed, manifold, consistently oriented, no degenerate faces and no self-intersections.
  bool valid = false;
};

// Throws InputError for face indices out of range. `known_self_intersections`, when given, is
// taken as the mesh's self-intersections instead of testing every face pair again (a caller that
// has just counted them, like the pipeline's untangling).
MeshValidity mesh_validity(Context& ctx, const TriangleMesh& mesh,
                           const SelfIntersections* known_self_intersections = nullptr);

}  // namespace primrecon
