// Feature-aligning edge flips on stage 5's mesh. The dual of the power diagram connects points on
// both sides of a sharp edge by triangles that cut the corner, a zig-zag of creases a little off
// the true edge. Flipping the edges of that zone so as to lower the total dihedral angle (the L1
// "angle between normals" energy of Dyn, Hormann, Kim & Levin 2001) concentrates the bending on
// edges along the feature curve.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/params.hpp"
#include "core/types.hpp"

#include <vector>

namespace primrecon {

struct EdgeFlipParams {
  // Flip only when the five edges of the quad lose at least this much total dihedral angle
  // (radians, default 0.01); 0 or less disables the flips.
  double min_gain = 0.01;
  // Passes over the candidate edges (default 8); each pass flips in a fixed order.
  int max_passes = 8;
  // Smallest shape (2 × area / longest edge², 0.87 equilateral) of a face a flip may create
  // (default 0.05, about a 3° angle).
  double min_shape = 0.05;
  // A dihedral or needle flip never creates an edge between two vertices whose normals differ by
  // more than this (degrees, default 120; 180 = no limit): on a thin wall the zone holds both
  // sheets, and a diagonal from one sheet to the other is a bridge through the part.
  double max_normal_angle = 120.0;

  void visit(ParamVisitor& v) {
    v.field("min_gain", min_gain, "flip a mesh edge near a feature when the total dihedral angle of its quad drops by "
                                  "at least this (radians; <= 0 disables the flips)");
    v.field("max_passes", max_passes, "passes of feature-aligning edge flips");
    v.field("min_shape", min_shape, "smallest 2 x area / longest edge^2 of a face an edge flip may create");
    v.field("max_normal_angle", max_normal_angle, "largest angle between the vertex normals of an edge a flip may create "
                                                  "(degrees; 180 = no limit)");
  }
};

struct EdgeFlipResult {
  std::size_t flips = 0;         // dihedral-lowering flips
  std::size_t needle_flips = 0;  // flips that removed a needle face in the zone
  std::size_t fold_flips = 0;    // flips that removed a face turned against its vertices' normals
  int passes = 0;
  double gain = 0;  // total dihedral angle removed, radians
};

// Throws UsageError for a max_normal_angle outside (0, 180] or a negative max_passes.
void validate(const EdgeFlipParams& params);

// `zone[v]` marks the vertices near features (a feature point, or a point whose neighbours lie in
// another patch); an edge is a candidate when one of its quad's vertices is in the zone. After the
// dihedral passes, needle faces (shape < min_shape) in the zone are removed by flipping their
// longest edge. Keeps the mesh 2-manifold: never creates an existing edge or a zero-area face.
// First, when `vertex_normals` (one per mesh vertex) is given, faces turned against their
// vertices' normals (folds) are removed by flipping one of their edges, anywhere in the mesh.
EdgeFlipResult flip_edges_to_features(TriangleMesh& mesh, const std::vector<char>& zone, const EdgeFlipParams& params,
                                      const std::vector<Vec3>& vertex_normals = {});

}  // namespace primrecon
