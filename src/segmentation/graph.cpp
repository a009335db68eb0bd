// SPDX-License-Identifier: GPL-3.0-or-later
#include "segmentation/graph.hpp"

#include "core/errors.hpp"
#include "spatial/kdtree.hpp"

#include <algorithm>
#include <string>

namespace primrecon {

PointGraph graph_from_edges(std::size_t vertex_count, const std::vector<Edge>& edges) {
  std::vector<int> degree(vertex_count + 1, 0);
  for (const Edge& e : edges) {
    for (int v : e)
      if (v < 0 || std::size_t(v) >= vertex_count)
        throw InputError("graph edge (" + std::to_string(e[0]) + ", " + std::to_string(e[1]) +
                         ") refers to a vertex outside 0.." + std::to_string(vertex_count) + "-1");
    if (e[0] == e[1]) continue;
    ++degree[std::size_t(e[0])];
    ++degree[std::size_t(e[1])];
  }
  PointGraph g;
  g.offset.assign(vertex_count + 1, 0);
  for (std::size_t i = 0; i < vertex_count; ++i) g.offset[i + 1] = g.offset[i] + degree[i];
  g.neighbor.resize(std::size_t(g.offset.back()));
  std::vector<int> fill(g.offset.begin(), g.offset.end() - 1);
  for (const Edge& e : edges) {
    if (e[0] == e[1]) continue;
    g.neighbor[std::size_t(fill[std::size_t(e[0])]++)] = e[1];
    g.neighbor[std::size_t(fill[std::size_t(e[1])]++)] = e[0];
  }
  // Sort and deduplicate each row, then compact.
  std::vector<int> out_offset(vertex_count + 1, 0);
  std::size_t w = 0;
  for (std::size_t i = 0; i < vertex_count; ++i) {
    auto b = g.neighbor.begin() + g.offset[i], e = g.neighbor.begin() + g.offset[i + 1];
    std::sort(b, e);
    const auto last = std::unique(b, e);
    for (auto it = b; it != last; ++it) g.neighbor[w++] = *it;
    out_offset[i + 1] = int(w);
  }
  g.neighbor.resize(w);
  g.offset = std::move(out_offset);
  return g;
}

PointGraph graph_from_mesh(const TriangleMesh& mesh) {
  std::vector<Edge> edges;
  edges.reserve(mesh.faces.size() * 3);
  for (const Triangle& t : mesh.faces)
    for (int k = 0; k < 3; ++k) edges.push_back({t[std::size_t(k)], t[std::size_t((k + 1) % 3)]});
  return graph_from_edges(mesh.vertices.size(), edges);
}

PointGraph knn_graph(Context& ctx, const std::vector<Vec3>& points, int k) {
  if (k < 1) throw UsageError("kNN graph: k must be at least 1 (got " + std::to_string(k) + ")");
  if (points.size() < 2) return graph_from_edges(points.size(), {});
  const KdTree tree(points);
  const KnnTable table = tree.knn_self(ctx, std::min<int>(k, int(points.size()) - 1));
  std::vector<Edge> edges;
  edges.reserve(points.size() * std::size_t(table.k));
  for (std::size_t i = 0; i < points.size(); ++i) {
    const int* row = table.row(i);
    for (int j = 0; j < table.k; ++j)
      if (row[j] >= 0) edges.push_back({int(i), row[j]});
  }
  return graph_from_edges(points.size(), edges);
}

}  // namespace primrecon
