// SPDX-License-Identifier: GPL-3.0-or-later
#include "../bench/analytic_shapes.hpp"

#include "core/errors.hpp"
#include "poisson/screened_poisson.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

using namespace primrecon;

namespace {

PointCloud cloud_of(const shapes::Sample& s) {
  PointCloud c;
  c.positions = s.points;
  c.normals = s.normals;
  return c;
}

}  // namespace

TEST(ScreenedPoisson, SphereIsClosedOutwardAndClose) {
  Context ctx;
  // Far from the origin and large: the wrapper must normalise before the single-precision solver.
  const Vec3 offset(1000, -2000, 500);
  const double r = 50;
  auto s = shapes::sample(shapes::sphere(r), 8000, 0, 3);
  for (Vec3& p : s.points) p += offset;
  PoissonParams p;
  p.depth = 6;
  const PoissonResult res = screened_poisson(ctx, cloud_of(s), p);
  const auto& d = res.diagnostics;
  EXPECT_TRUE(d.topology.closed_manifold()) << d.topology.boundary_edges << " boundary, "
                                            << d.topology.non_manifold_edges << " non-manifold edges";
  EXPECT_EQ(d.topology.components, 1u);
  const double volume = 4.0 / 3.0 * std::numbers::pi * r * r * r;
  EXPECT_NEAR(d.signed_volume, volume, 0.05 * volume);
  double worst = 0;
  for (const Vec3& v : res.mesh.vertices) worst = std::max(worst, std::abs((v - offset).norm() - r));
  EXPECT_LT(worst, 0.02 * r);
  ASSERT_EQ(res.mesh.vertex_scalars.at("density").size(), res.mesh.vertices.size());
}

TEST(ScreenedPoisson, InwardNormalsStillGiveAnOutwardMesh) {
  Context ctx;
  auto s = shapes::sample(shapes::box(Vec3(-1, -0.5, -0.25), Vec3(1, 0.5, 0.25)), 6000, 0, 4);
  for (Vec3& n : s.normals) n = -n;
  PoissonParams p;
  p.depth = 6;
  const PoissonResult res = screened_poisson(ctx, cloud_of(s), p);
  EXPECT_GT(res.diagnostics.signed_volume, 0.8 * 2 * 1 * 0.5);
  EXPECT_LT(res.diagnostics.signed_volume, 1.2 * 2 * 1 * 0.5);
  EXPECT_TRUE(res.diagnostics.topology.closed_manifold());
}

TEST(ScreenedPoisson, TrimmingRemovesLowDensityVertices) {
  Context ctx;
  const auto s = shapes::sample(shapes::sphere(1), 4000, 0, 5);
  PoissonParams p;
  p.depth = 5;
  const auto full = screened_poisson(ctx, cloud_of(s), p);
  p.trim_quantile = 0.2;
  const auto trimmed = screened_poisson(ctx, cloud_of(s), p);
  EXPECT_GT(trimmed.diagnostics.trimmed_vertices, full.diagnostics.vertices / 10);
  EXPECT_LT(trimmed.diagnostics.vertices, full.diagnostics.vertices);
}

TEST(ScreenedPoisson, RejectsMissingNormalsAndBadParameters) {
  Context ctx;
  PointCloud c;
  c.positions = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)};
  EXPECT_THROW(screened_poisson(ctx, c, {}), InputError);
  c.normals.assign(4, Vec3(0, 0, 1));
  c.normals[2] = Vec3(NAN, 0, 0);
  EXPECT_THROW(screened_poisson(ctx, c, {}), InputError);
  c.normals[2] = Vec3(0, 0, 1);
  PoissonParams p;
  p.depth = 0;
  EXPECT_THROW(screened_poisson(ctx, c, p), UsageError);
  p = {};
  p.trim_quantile = 1.0;
  EXPECT_THROW(screened_poisson(ctx, c, p), UsageError);
}
