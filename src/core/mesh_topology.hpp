// Combinatorial checks on an indexed triangle mesh: boundaries, manifoldness, components.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/types.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace primrecon {

struct MeshTopology {
  std::size_t boundary_edges = 0;        // edges with exactly one incident face
  std::size_t non_manifold_edges = 0;    // edges with three or more incident faces
  std::size_t non_manifold_vertices = 0; // vertices whose incident faces form several fans
  std::size_t inconsistent_edges = 0;    // manifold edges whose two faces traverse it the same way
  std::size_t degenerate_faces = 0;      // faces with a repeated vertex index
  std::size_t duplicate_faces = 0;       // faces with the same vertex set as an earlier one
  std::size_t isolated_vertices = 0;     // vertices in no face
  std::size_t components = 0;            // face-connected components (through shared edges)
  std::size_t edges = 0;

  bool closed_manifold() const {
    return boundary_edges == 0 && non_manifold_edges == 0 && non_manifold_vertices == 0 &&
           inconsistent_edges == 0 && degenerate_faces == 0 && duplicate_faces == 0;
  }
};

// Face indices must be in range (InternalError otherwise).
MeshTopology mesh_topology(const TriangleMesh& mesh);

// One key per undirected edge {a, b} of vertex indices (a hash-map key for edge counts).
inline std::uint64_t undirected_edge_key(int a, int b) {
  const auto lo = std::uint32_t(std::min(a, b)), hi = std::uint32_t(std::max(a, b));
  return (std::uint64_t(lo) << 32) | hi;
}

// Face-connected component id per face (through edges shared by exactly two faces or more).
std::vector<int> face_components(const TriangleMesh& mesh, std::size_t* count = nullptr);

double surface_area(const TriangleMesh& mesh);

}  // namespace primrecon
