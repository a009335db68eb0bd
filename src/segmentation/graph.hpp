// The point graph the genetic algorithm works on, as plain adjacency (CSR): from a triangle mesh
// whose vertices are the points (stage 1's restricted Delaunay triangulation, or a ground-truth
// mesh), from an edge list, or the symmetric kNN graph as a stand-in.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/types.hpp"

#include <span>
#include <vector>

namespace primrecon {

struct PointGraph {
  std::vector<int> offset{0};  // neighbours of i: neighbor[offset[i] .. offset[i+1])
  std::vector<int> neighbor;   // sorted, no duplicates, no self loops

  std::size_t size() const { return offset.size() - 1; }
  std::size_t edge_count() const { return neighbor.size() / 2; }
  std::span<const int> neighbors(std::size_t i) const {
    return {neighbor.data() + offset[i], neighbor.data() + offset[i + 1]};
  }
};

// Undirected graph on `vertex_count` vertices; InputError for an out-of-range index.
PointGraph graph_from_edges(std::size_t vertex_count, const std::vector<Edge>& edges);
// The edges of the mesh's faces, on its vertices.
PointGraph graph_from_mesh(const TriangleMesh& mesh);
// i ~ j when j is among the k nearest of i or i among the k nearest of j.
PointGraph knn_graph(Context& ctx, const std::vector<Vec3>& points, int k = 8);

}  // namespace primrecon
