// Seeded samples on meshes and curves, for the sample-based metrics.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/types.hpp"

#include <cstdint>
#include <vector>

namespace primrecon {

struct SurfaceSamples {
  std::vector<Vec3> positions;
  std::vector<Vec3> normals;  // unit normal of the face the sample was drawn from (its winding)
  std::vector<int> faces;     // that face's index
};

// `count` points uniform by area on the mesh (faces chosen with probability ∝ area, then a
// uniform barycentric point). Random stream `stream` of ctx.seed; the same for any thread count.
// Throws InputError for a mesh of zero total area.
SurfaceSamples sample_surface(Context& ctx, const TriangleMesh& mesh, std::size_t count, std::uint64_t stream);

// The mesh's edges whose two faces' normals differ by more than `angle_degrees` (edges shared
// by exactly two non-degenerate faces; boundary and non-manifold edges are not sharp edges).
CurveNetwork sharp_edges(const TriangleMesh& mesh, double angle_degrees);

// `count` points uniform by length along the edges. Empty for a network of zero length.
std::vector<Vec3> sample_curves(Context& ctx, const CurveNetwork& curves, std::size_t count, std::uint64_t stream);

}  // namespace primrecon
