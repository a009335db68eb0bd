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
// faces with shell[f] != 0, each point once; returns how many. With `reversed`, marks those points
// there (sized to normals).
std::size_t reverse_shell_normals(const TriangleMesh& mesh, const std::vector<char>& shell, std::vector<Vec3>& normals,
                                  std::vector<char>* reversed = nullptr);

// Carries a reversal over the rest of each patch it reached: from every point in `reversed`, a
// point of the same segment (>= 0) within `radius` whose normal lies within 60 degrees of the
// reached point's normal before the reversal is turned round too, and reaches on. A shell can cover
// only part of a wrongly oriented patch (anchor_dense at 1% with the coaxial snap: 689 of the bore's
// 2,700 points), and a wall half turned round is worse than none: the second Poisson surface then
// bulges between the two halves. Only patches the shell holds at least 10 points and 5% of are
// carried over (a shell's rim can take a few points of the next patch). Points of the patch whose
// normals already agree with the turned ones are not reached (the growth needs the old
// orientation), nor are other patches. Deterministic (one queue in index order). Returns how many more were turned; marks them in `reversed`.
std::size_t reverse_rest_of_patches(const std::vector<Vec3>& positions, const std::vector<int>& segment,
                                    double radius, std::vector<char>& reversed, std::vector<Vec3>& normals);

}  // namespace primrecon
