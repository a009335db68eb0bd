// SPDX-License-Identifier: GPL-3.0-or-later
#include "segmentation/standin.hpp"

#include "core/errors.hpp"
#include "core/parallel.hpp"
#include "spatial/kdtree.hpp"

#include <Eigen/Eigenvalues>

namespace primrecon {

std::vector<Vec3> pca_normals_standin(Context& ctx, const std::vector<Vec3>& points, int k) {
  if (points.size() < 3) throw InputError("normal estimation needs at least 3 points");
  k = std::min<int>(k, int(points.size()));
  const KdTree tree(points);
  const KnnTable t = tree.knn_all(ctx, points, k);
  std::vector<Vec3> n(points.size());
  parallel_for(ctx, points.size(), [&](std::size_t i) {
    Vec3 c = Vec3::Zero();
    int m = 0;
    for (int j = 0; j < k; ++j)
      if (t.row(i)[j] >= 0) c += points[std::size_t(t.row(i)[j])], ++m;
    c /= std::max(1, m);
    Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
    for (int j = 0; j < k; ++j)
      if (t.row(i)[j] >= 0) {
        const Vec3 d = points[std::size_t(t.row(i)[j])] - c;
        C += d * d.transpose();
      }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
    Vec3 v = es.eigenvectors().col(0).normalized();
    // A deterministic sign (largest component positive) keeps the output reproducible.
    int big = 0;
    for (int a = 1; a < 3; ++a)
      if (std::abs(v[a]) > std::abs(v[big])) big = a;
    n[i] = v[big] < 0 ? Vec3(-v) : v;
  });
  return n;
}

PointGraph connect_isolated(Context& ctx, const std::vector<Vec3>& points, const PointGraph& graph, int k) {
  std::vector<Edge> edges;
  std::vector<Vec3> lonely;
  std::vector<int> lonely_index;
  for (std::size_t i = 0; i < graph.size(); ++i) {
    for (int j : graph.neighbors(i))
      if (std::size_t(j) > i) edges.push_back({int(i), j});
    if (graph.neighbors(i).empty()) lonely.push_back(points[i]), lonely_index.push_back(int(i));
  }
  if (lonely.empty() || points.size() < 2) return graph;
  const KdTree tree(points);
  const KnnTable t = tree.knn_all(ctx, lonely, std::min<int>(k + 1, int(points.size())));
  for (std::size_t q = 0; q < lonely.size(); ++q)
    for (int j = 0; j < t.k; ++j) {
      const int v = t.row(q)[j];
      if (v >= 0 && v != lonely_index[q]) edges.push_back({lonely_index[q], v});
    }
  return graph_from_edges(points.size(), edges);
}

}  // namespace primrecon
