// Inverted shells of stage 5's mesh. Where a region's normals came out reversed (anchor_dense at 1%
// noise: the wall of a bore), the Poisson surface takes the region for solid: the part's surface
// closes over it, and the region's own wall comes out as a separate closed piece inside the part,
// winding outwards like the part (so the winding number inside it is 2) and crossing itself. No
// smoothing or local retriangulation can untangle such a piece; removing it leaves the rest closed
// and free of its crossings.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/types.hpp"

#include <cstddef>
#include <utility>
#include <vector>

namespace primrecon {

struct InvertedShells {
  std::size_t shells = 0;         // components removed
  std::size_t faces_removed = 0;  // their faces
  std::size_t flat = 0;           // of shells: flat ones (see flat_thickness below), whatever their winding number
};

// Removes each closed face-connected component of `mesh` (every edge of it shared by two faces)
// but the largest (by face count) that has a face in one of the intersecting face pairs `pairs`
// (indices into mesh.faces) and inside which the mesh's winding number is neither 0 nor 1: an
// outward piece inside another (2), or an inward one outside (-1). A cavity (an inward piece
// inside the part) or a separate solid stays. With flat_thickness > 0, a crossing piece whose mean
// thickness 3|V|/A is below flat_thickness x sqrt(A) goes too, whatever its winding number: two
// sheets nearly on each other enclose no solid, and the sign of their volume is noise (anchor_dense
// at 1%: a 274-face piece 0.09 delta thick, its volume negative, read as a cavity). The removed
// faces' vertices stay in the mesh, in no face (see drop_unused_vertices); face labels are kept in
// step. Deterministic.
InvertedShells remove_inverted_shells(TriangleMesh& mesh, const std::vector<std::pair<int, int>>& pairs,
                                      double flat_thickness = 0);

// The faces of those components (1 per face), without removing them; `counts` adds them up.
std::vector<char> inverted_shell_faces(const TriangleMesh& mesh, const std::vector<std::pair<int, int>>& pairs,
                                       InvertedShells& counts, double flat_thickness = 0);

// Turns round the normals of the points (mesh.vertex_labels "point", indices into `normals`) of the
// faces with shell[f] != 0, each point once; returns how many.
std::size_t reverse_shell_normals(const TriangleMesh& mesh, const std::vector<char>& shell, std::vector<Vec3>& normals);

}  // namespace primrecon
