// The fallback for the self-intersections that smoothing (untangle.hpp) leaves: cut out the faces
// round each intersecting pair and triangulate the hole again, flat, in the plane of the cut-out
// disc. What is left after up to `max_rings` tries per pair is counted, never hidden.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/types.hpp"

#include <utility>
#include <vector>

namespace primrecon {

struct RetriangulateResult {
  std::size_t regions = 0;           // discs cut out and triangulated again
  std::size_t faces_removed = 0, faces_added = 0;
  std::size_t vertices_dropped = 0;  // inner vertices of those discs, no longer in any face
  std::size_t pairs_failed = 0;      // intersecting pairs no disc of up to max_rings rings could fix
};

// `mesh` must be a closed, consistently oriented 2-manifold; it stays one. For each pair (in
// order) whose faces are still in the mesh: the faces round the pair's vertices, grown one ring
// per try up to `max_rings`, are replaced when they form a disc whose boundary projects onto the
// disc's mean plane as a simple polygon, and its ear clipping (no existing edge, no zero-area face)
// meets no other face. The disc's inner vertices keep their index but lose their faces (see
// drop_unused_vertices). Deterministic.
RetriangulateResult retriangulate_crossings(Context& ctx, TriangleMesh& mesh,
                                            const std::vector<std::pair<int, int>>& pairs, int max_rings);

// Removes the vertices that are in no face, with their labels, normals, colours and scalars.
// Returns how many.
std::size_t drop_unused_vertices(TriangleMesh& mesh);

// Removes the faces with drop[f] != 0, with their face labels; their vertices stay, in no face
// (see drop_unused_vertices). `drop` has one entry per face.
void remove_faces(TriangleMesh& mesh, const std::vector<char>& drop);

// Removes each pair of faces on the same three vertices, oppositely oriented, whose three edges
// belong to these two faces only: a closed component of zero volume (a "pillow") that the flips
// and the untangling can leave where a fill met itself (anchor_dense at 1%), and that makes an
// otherwise closed 2-manifold fail the duplicate-face test. Its vertices lose their faces (see
// drop_unused_vertices). Returns how many pairs.
std::size_t remove_pillows(TriangleMesh& mesh);

}  // namespace primrecon
