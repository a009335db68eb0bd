// SPDX-License-Identifier: GPL-3.0-or-later
#include "../bench/analytic_shapes.hpp"

#include "connectivity/connectivity.hpp"
#include "core/errors.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace primrecon;

namespace {

ConnectivityParams fast_params() {
  ConnectivityParams p;
  p.poisson.depth = 7;
  return p;
}

double correct_share(const std::vector<Vec3>& n, const std::vector<Vec3>& truth) {
  std::size_t good = 0;
  for (std::size_t i = 0; i < n.size(); ++i) good += n[i].dot(truth[i]) > 0;
  return double(good) / double(n.size());
}

// Mean edge length of the graph over the mean spacing: a Delaunay-like graph links nearby points only.
double longest_edge(const TriangleMesh& m) {
  double worst = 0;
  for (const Triangle& f : m.faces)
    for (int c = 0; c < 3; ++c)
      worst = std::max(worst, (m.vertices[std::size_t(f[c])] - m.vertices[std::size_t(f[(c + 1) % 3])]).norm());
  return worst;
}

}  // namespace

TEST(Connectivity, SphereGraphIsAClosedManifoldOnTheInputPoints) {
  Context ctx;
  // An off-origin, scaled frame: the stage works normalised and must hand back input coordinates.
  auto s = shapes::sample(shapes::sphere(20), 6000, 0, 21);
  for (Vec3& p : s.points) p += Vec3(100, 50, -30);
  PointCloud cloud;
  cloud.positions = s.points;
  const ConnectivityResult r = build_connectivity(ctx, cloud, fast_params());
  ASSERT_EQ(r.graph.vertices.size(), s.points.size());
  for (std::size_t i = 0; i < s.points.size(); ++i) ASSERT_EQ(r.graph.vertices[i], s.points[i]) << i;
  const MeshTopology& t = r.diagnostics.graph_topology;
  EXPECT_TRUE(t.closed_manifold()) << t.boundary_edges << " boundary, " << t.non_manifold_edges << " non-manifold";
  EXPECT_EQ(t.components, 1u);
  EXPECT_EQ(r.diagnostics.hidden_points, 0u);
  // Euler characteristic of a sphere: V - E + F = 2.
  EXPECT_EQ(long(r.graph.vertices.size()) - long(t.edges) + long(r.graph.faces.size()), 2);
  EXPECT_EQ(r.diagnostics.faces_against_normals, 0u);
  EXPECT_GT(correct_share(r.normals, s.normals), 0.999);
  EXPECT_LT(longest_edge(r.graph), 0.2 * 20);
  // Base surface in the input frame, close to the sphere.
  double worst = 0;
  for (const Vec3& v : r.base_surface.vertices) worst = std::max(worst, std::abs((v - Vec3(100, 50, -30)).norm() - 20));
  EXPECT_LT(worst, 0.02 * 20);
}

TEST(Connectivity, BoxWithSharpEdgesGivesAClosedGraph) {
  Context ctx;
  const auto s = shapes::sample(shapes::box(Vec3(-0.5, -0.4, -0.3), Vec3(0.5, 0.4, 0.3)), 8000, 0, 22);
  PointCloud cloud;
  cloud.positions = s.points;
  const ConnectivityResult r = build_connectivity(ctx, cloud, fast_params());
  const MeshTopology& t = r.diagnostics.graph_topology;
  EXPECT_TRUE(t.closed_manifold()) << t.boundary_edges << " boundary, " << t.non_manifold_edges << " non-manifold";
  EXPECT_EQ(t.components, 1u);
  EXPECT_LE(r.diagnostics.hidden_points, 8u);
  EXPECT_GT(correct_share(r.normals, s.normals), 0.999);
  EXPECT_TRUE(r.diagnostics.poisson.topology.closed_manifold());
}

TEST(Connectivity, UsesInputNormalsWhenAsked) {
  Context ctx;
  const auto s = shapes::sample(shapes::sphere(1), 3000, 0, 23);
  PointCloud cloud;
  cloud.positions = s.points;
  cloud.normals = s.normals;
  auto p = fast_params();
  p.use_input_normals = true;
  const ConnectivityResult r = build_connectivity(ctx, cloud, p);
  for (std::size_t i = 0; i < s.normals.size(); ++i) ASSERT_NEAR((r.normals[i] - s.normals[i]).norm(), 0, 1e-12);
  EXPECT_EQ(r.diagnostics.normals.components, 0u);  // no estimation ran
}

TEST(Connectivity, RejectsTooFewOrInvalidPoints) {
  Context ctx;
  PointCloud c;
  c.positions = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
  EXPECT_THROW(build_connectivity(ctx, c, fast_params()), InputError);
  c.positions.push_back(Vec3(INFINITY, 0, 0));
  EXPECT_THROW(build_connectivity(ctx, c, fast_params()), InputError);
}
