// SPDX-License-Identifier: GPL-3.0-or-later
#include "core/context.hpp"
#include "core/errors.hpp"
#include "core/mesh_topology.hpp"
#include "core/normalize.hpp"
#include "core/params.hpp"
#include "core/random.hpp"

#include <gtest/gtest.h>

using namespace primrecon;

namespace {

TriangleMesh tetrahedron() {
  TriangleMesh m;
  m.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)};
  m.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return m;
}

struct DemoParams {
  double radius = 2.0;
  int k = 6;
  bool flag = true;
  std::string name = "x";
  void visit(ParamVisitor& v) {
    v.field("radius", radius, "radius in multiples of δ");
    v.field("k", k, "neighbours");
    v.field("flag", flag, "a switch");
    v.field("name", name, "a name");
  }
};

}  // namespace

TEST(Normalization, RoundTripAndConvention) {
  PointCloud c;
  Rng rng = make_rng(7);
  for (int i = 0; i < 100; ++i)
    c.positions.push_back(Vec3(10 + 4 * uniform01(rng), -3 + 2 * uniform01(rng), 100 + uniform01(rng)));
  const PointCloud original = c;
  const Normalization n = normalization_for(bounding_box(c.positions));
  apply(n, c);
  const Box3 b = bounding_box(c.positions);
  EXPECT_NEAR(b.longest_side(), 1.0, 1e-12);
  EXPECT_NEAR(b.center().norm(), 0.0, 1e-12);
  invert(n, c);
  for (std::size_t i = 0; i < c.size(); ++i) EXPECT_NEAR((c.positions[i] - original.positions[i]).norm(), 0.0, 1e-12);
}

TEST(Normalization, DegenerateBoxIsInputError) {
  EXPECT_THROW(normalization_for(Box3{}), InputError);
  EXPECT_THROW(normalization_for(bounding_box({Vec3(1, 2, 3), Vec3(1, 2, 3)})), InputError);
}

TEST(MeshTopology, ClosedTetrahedron) {
  const MeshTopology t = mesh_topology(tetrahedron());
  EXPECT_TRUE(t.closed_manifold());
  EXPECT_EQ(t.edges, 6u);
  EXPECT_EQ(t.components, 1u);
  EXPECT_NEAR(surface_area(tetrahedron()), 1.5 + std::sqrt(3.0) / 2, 1e-12);
}

TEST(MeshTopology, DetectsBoundaryFlipsAndNonManifold) {
  TriangleMesh open = tetrahedron();
  open.faces.pop_back();
  EXPECT_EQ(mesh_topology(open).boundary_edges, 3u);

  TriangleMesh flipped = tetrahedron();
  std::swap(flipped.faces[0][1], flipped.faces[0][2]);
  EXPECT_EQ(mesh_topology(flipped).inconsistent_edges, 3u);

  TriangleMesh fin = tetrahedron();  // a fourth face on edge (0,1)
  fin.vertices.push_back(Vec3(1, 1, -1));
  fin.faces.push_back({0, 4, 1});
  const MeshTopology t = mesh_topology(fin);
  EXPECT_EQ(t.non_manifold_edges, 1u);

  TriangleMesh bowtie;  // two triangles sharing only vertex 0
  bowtie.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(-1, 0, 0), Vec3(-1, -1, 0)};
  bowtie.faces = {{0, 1, 2}, {0, 3, 4}};
  const MeshTopology tb = mesh_topology(bowtie);
  EXPECT_EQ(tb.non_manifold_vertices, 1u);
  EXPECT_EQ(tb.components, 2u);
}

TEST(Params, JsonRoundTripAndErrors) {
  DemoParams p;
  nlohmann::json j = params_to_json(p);
  EXPECT_EQ(j["radius"], 2.0);
  EXPECT_EQ(j["k"], 6);
  DemoParams q;
  params_from_json(nlohmann::json{{"radius", 3.5}, {"flag", false}}, q, "test");
  EXPECT_EQ(q.radius, 3.5);
  EXPECT_FALSE(q.flag);
  EXPECT_EQ(q.k, 6);
  EXPECT_THROW(params_from_json(nlohmann::json{{"radiuss", 1.0}}, q, "test"), UsageError);
  EXPECT_THROW(params_from_json(nlohmann::json{{"k", 1.5}}, q, "test"), UsageError);
}

TEST(Context, ProgressCancels) {
  Context ctx;
  int calls = 0;
  ctx.on_progress = [&](std::string_view, double f) {
    ++calls;
    return f < 0.5;
  };
  ProgressScope p(ctx, "work", 100);
  EXPECT_THROW(for (int i = 0; i < 100; ++i) p.advance(), Cancelled);
  EXPECT_GT(calls, 1);
}

TEST(Random, StreamsAreReproducibleAndDistinct) {
  Rng a = make_rng(42, 3), b = make_rng(42, 3), c = make_rng(42, 4);
  EXPECT_EQ(a(), b());
  EXPECT_NE(make_rng(42, 3)(), c());
  Rng r = make_rng(1);
  double s = 0, s2 = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double x = standard_normal(r);
    s += x;
    s2 += x * x;
  }
  EXPECT_NEAR(s / n, 0.0, 0.01);
  EXPECT_NEAR(s2 / n, 1.0, 0.01);
}

TEST(Types, CountDuplicatePoints) {
  const std::vector<Vec3> p{{0, 0, 0}, {1, 2, 3}, {-0.0, 0, 0}, {1, 2, 3}, {1, 2, 3.0000001}, {1, 2, 3}};
  EXPECT_EQ(count_duplicate_points(p), 3u);
  EXPECT_EQ(count_duplicate_points({}), 0u);
}
