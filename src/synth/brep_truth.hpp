// Internal: ground truth of the solid(s) in the current gmsh model (needs an open GmshSession).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "synth/synth.hpp"

namespace primrecon::synth {

GroundTruth brep_ground_truth(Context& ctx, const SynthParams& params);

// Shared with the mesh path: orients every face-connected component consistently, outward
// (positive signed volume) where it is closed. Returns the number of flipped faces.
std::size_t orient_outward(TriangleMesh& mesh);

// Area-uniform sampling of `count` points on the mesh: the triangle index and barycentric
// coordinates of each, from one seeded stream.
struct SurfaceSample {
  int face;
  Vec3 position;
};
std::vector<SurfaceSample> sample_by_area(const TriangleMesh& mesh, std::size_t count, std::uint64_t seed,
                                          std::uint64_t stream);

// Points uniform by length along the edges of a network; `edge` receives each point's edge index.
std::vector<Vec3> sample_by_length(const CurveNetwork& curves, std::size_t count, std::uint64_t seed,
                                   std::uint64_t stream, std::vector<int>& edge);

// Ground truth of a triangle mesh (mesh_truth.cpp); `mesh` is re-oriented and relabelled.
GroundTruth mesh_ground_truth(Context& ctx, TriangleMesh mesh, const SynthParams& params);

// Bbox-centred, longest side 1: applied to everything the ground truth holds.
void normalize_ground_truth(GroundTruth& gt);

}  // namespace primrecon::synth
