// SPDX-License-Identifier: GPL-3.0-or-later
#include "core/errors.hpp"
#include "core/random.hpp"
#include "reconstruction/power_weights.hpp"
#include "reconstruction/reconstruction.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace primrecon;

namespace {

// Two perpendicular planar strips meeting along the y axis (a 90° edge at x = z = 0).
void folded_strip(std::vector<Vec3>& p, std::vector<Vec3>& n, double h) {
  for (int i = 0; i <= 20; ++i)
    for (int j = 0; j <= 20; ++j) {
      p.emplace_back(i * h, j * h, 0.0);  // floor, normal +z
      n.emplace_back(0, 0, 1);
      if (i > 0) {
        p.emplace_back(0.0, j * h, i * h);  // wall, normal +x... pointing away from the floor's side
        n.emplace_back(-1, 0, 0);
      }
    }
}

PointCloud sphere_cloud(int n, std::uint64_t seed) {
  PointCloud c;
  Rng rng = make_rng(seed);
  for (int i = 0; i < n; ++i) {
    Vec3 v(standard_normal(rng), standard_normal(rng), standard_normal(rng));
    v.normalize();
    c.positions.push_back(0.5 * v);
    c.normals.push_back(v);
  }
  return c;
}

}  // namespace

TEST(PowerWeights, AdaptiveFollowsTheMaximumNormalAngle) {
  std::vector<Vec3> p, n;
  const double h = 0.01;
  folded_strip(p, n, h);
  std::vector<int> feature(p.size(), 0);
  feature[0] = 1;  // (0,0,0) lies on the edge
  Context ctx;
  PowerWeightParams params;
  params.k = 8;
  const auto w = power_weights(ctx, p, n, feature, h, params);
  ASSERT_EQ(w.size(), p.size());
  EXPECT_DOUBLE_EQ(w[0], h * h);
  for (std::size_t i = 1; i < p.size(); ++i) {
    const double edge_distance = p[i].x() + p[i].z();  // one of the two is 0
    if (edge_distance > 3 * h) {
      EXPECT_DOUBLE_EQ(w[i], 0.0) << i;  // all 8 neighbours on the same plane
    } else if (edge_distance == 0.0) {
      EXPECT_NEAR(w[i], 0.5 * h * h, 1e-12) << i;  // a 90° neighbour: angle/π = 1/2
    }
  }
  params.omega = 2.0;
  const auto w2 = power_weights(ctx, p, n, feature, h, params);
  for (std::size_t i = 0; i < p.size(); ++i) EXPECT_DOUBLE_EQ(w2[i], 2.0 * w[i]);
}

TEST(PowerWeights, RfepsAndNone) {
  std::vector<Vec3> p, n;
  folded_strip(p, n, 0.01);
  std::vector<int> feature(p.size(), 0);
  feature[3] = 1;
  Context ctx;
  PowerWeightParams params;
  params.scheme = "rfeps";
  params.rfeps_radius = 3.0;
  const auto w = power_weights(ctx, p, n, feature, 0.01, params);
  EXPECT_NEAR(w[3], 9e-4, 1e-15);
  EXPECT_NEAR(w[4], 1e-4, 1e-15);
  params.scheme = "none";
  EXPECT_TRUE(power_weights(ctx, p, n, feature, 0.01, params).empty());
  params.scheme = "bogus";
  EXPECT_THROW(power_weights(ctx, p, n, feature, 0.01, params), UsageError);
}

TEST(Reconstruction, SphereGivesAClosedManifoldOnThePoints) {
  const PointCloud cloud = sphere_cloud(3000, 11);
  Context ctx;
  ctx.set_threads(2);
  ReconstructionParams params;
  params.poisson.depth = 6;
  const ReconstructionResult r = reconstruct_surface(ctx, cloud, 0.0, params);
  EXPECT_TRUE(r.topology.closed_manifold());
  EXPECT_EQ(r.topology.components, 1u);
  EXPECT_LT(r.unused_points, cloud.size() / 100);
  // Vertices are input points at their input positions.
  const auto& origin = r.mesh.vertex_labels.at("point");
  for (std::size_t v = 0; v < r.mesh.vertices.size(); ++v)
    EXPECT_EQ(r.mesh.vertices[v], cloud.positions[std::size_t(origin[v])]);
  // Outward: the signed volume is close to the sphere's.
  double volume = 0;
  for (const Triangle& f : r.mesh.faces)
    volume += r.mesh.vertices[f[0]].dot(r.mesh.vertices[f[1]].cross(r.mesh.vertices[f[2]])) / 6.0;
  EXPECT_NEAR(volume, 4.0 / 3.0 * M_PI * 0.125, 0.03);
}

TEST(Reconstruction, RejectsMissingNormals) {
  PointCloud c = sphere_cloud(100, 1);
  c.normals.clear();
  Context ctx;
  EXPECT_THROW(reconstruct_surface(ctx, c, 0.0, {}), InputError);
}
