// SPDX-License-Identifier: GPL-3.0-or-later
// The checks against stage 1's Poisson base surface at the end of T3 and T4 (src/pipeline/base_check):
// points the primitives leave off the surface go onto it, away from the feature curves; feature
// curves that run off it are dropped, single noisy samples are not.
#include "core/random.hpp"
#include "core/errors.hpp"
#include "pipeline/base_check.hpp"
#include "pipeline/projection.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace primrecon;

namespace {

// The plane z = 0 over [-1, 1]², a grid of 20 × 20 squares, faces wound towards +z.
TriangleMesh flat_base() {
  TriangleMesh m;
  const int n = 20;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) m.vertices.emplace_back(-1.0 + 2.0 * i / n, -1.0 + 2.0 * j / n, 0.0);
  auto v = [&](int i, int j) { return j * (n + 1) + i; };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      m.faces.push_back({v(i, j), v(i + 1, j), v(i + 1, j + 1)});
      m.faces.push_back({v(i, j), v(i + 1, j + 1), v(i, j + 1)});
    }
  return m;
}

}  // namespace

TEST(BaseCheck, PointsOffTheBaseSurfaceAwayFromFeaturesGoOntoIt) {
  // Noise sigma 0.01 about the base plane, plus a band at z = 0.03 (3 sigma) that no primitive
  // explains; a feature point at (-0.5, 0, 0.03) protects the band's points within 0.1 of it.
  Context ctx;
  Rng g = make_rng(5, 0);
  PointCloud c;
  for (int i = 0; i < 3000; ++i) {
    const double x = 1.6 * uniform01(g) - 0.8, y = 1.6 * uniform01(g) - 0.8;
    const double z = i % 10 == 0 ? 0.03 : 0.01 * standard_normal(g);
    c.positions.emplace_back(x, y, z);
    c.normals.emplace_back(1.0, 0.0, 0.0);  // wrong on purpose: a moved point takes the surface's
  }
  c.labels["is_feature"] = std::vector<int>(c.size(), 0);
  const Vec3 feature(-0.5, 0.0, 0.03);
  const std::vector<Vec3> before = c.positions;
  const BaseSurfaceCheckCounts counts = move_onto_base_surface(ctx, c, flat_base(), {feature}, 0.02, 0.1);
  std::size_t expected = 0, checked = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const bool near_feature = (before[i] - feature).norm() <= 0.1;
    checked += !near_feature;
    if (!near_feature && std::abs(before[i].z()) > 0.02) {
      ++expected;
      EXPECT_NEAR(c.positions[i].z(), 0.0, 1e-12);
      EXPECT_NEAR(c.positions[i].x(), before[i].x(), 1e-12);
      EXPECT_NEAR(c.normals[i].z(), 1.0, 1e-12);
    } else {
      EXPECT_EQ(c.positions[i], before[i]);
      EXPECT_EQ(c.normals[i], Vec3(1.0, 0.0, 0.0));
    }
  }
  EXPECT_GT(expected, 300u);  // the band (300 points) and the noise beyond 2 sigma
  EXPECT_EQ(counts.moved, expected);
  EXPECT_EQ(counts.checked, checked);
  EXPECT_LT(checked, c.size());  // the feature point's neighbourhood was left out
}

TEST(BaseCheck, FeatureSamplesRunningOffTheBaseSurfaceAreDropped) {
  // One curve of 101 samples along x at spacing 0.01 on the base plane; beyond x = 0.2 it runs at
  // z = 0.03 (the corner of two primitives that meet off the part); one noisy sample at x = -0.3
  // is lifted too. Corner 0 is the first sample.
  Context ctx;
  FeatureResult f;
  for (int i = 0; i <= 100; ++i) {
    const double x = -0.5 + 0.01 * i;
    const double z = x > 0.2 + 1e-9 || i == 20 ? 0.03 : 0.0;
    f.positions.emplace_back(x, 0.0, z);
    f.normal.push_back(Vec3::UnitZ());
    f.normal_a.push_back(Vec3::UnitZ());
    f.normal_b.push_back(Vec3::UnitY());
    f.segment_a.push_back(0);
    f.segment_b.push_back(1);
    f.segment_c.push_back(i == 0 ? 2 : -1);
    f.curve.push_back(i == 0 ? -1 : 0);
    if (i > 0) f.curves.edges.push_back({i - 1, i}), f.curves.edge_labels["curve"].push_back(0);
  }
  f.corners = {0};
  f.curves.vertices = f.positions;
  // Mean over the samples within 0.05 (3D distance: seven for the lone sample, 0.03 above its
  // neighbours): about 0.004 for it, 0.03 inside the run.
  const std::size_t removed = drop_features_off_base_surface(ctx, f, flat_base(), 0.02, 0.05);
  std::size_t kept_run = 0;
  bool lone_kept = false;
  for (const Vec3& p : f.positions) {
    EXPECT_LT(p.x(), 0.245);  // nothing beyond the first two samples of the run
    kept_run += p.z() > 0.01 && p.x() > 0.2;
    lone_kept = lone_kept || (std::abs(p.x() + 0.3) < 1e-9 && p.z() > 0.01);
  }
  EXPECT_TRUE(lone_kept);
  EXPECT_LE(kept_run, 2u);
  EXPECT_GE(removed, 28u);  // x = 0.23 ... 0.5
  EXPECT_EQ(f.positions.size() + removed, 101u);
  ASSERT_EQ(f.corners.size(), 1u);
  EXPECT_EQ(f.segment_c[std::size_t(f.corners[0])], 2);
  // The kept samples still form one chain.
  EXPECT_EQ(f.curves.edges.size(), f.positions.size() - 1);
  EXPECT_EQ(f.curves.vertices.size(), f.positions.size());
  for (const Edge& e : f.curves.edges) EXPECT_EQ(e[1], e[0] + 1);
  EXPECT_EQ(f.curves.edge_labels["curve"].size(), f.curves.edges.size());
}

TEST(BaseCheck, ProjectionParamsRejectNegativeOrNonFiniteValues) {
  EXPECT_NO_THROW(validate(ProjectionParams{}));
  ProjectionParams p;
  p.base_feature_max_offset = -1;
  EXPECT_THROW(validate(p), UsageError);
  p = ProjectionParams{};
  p.base_max_offset = std::nan("");
  EXPECT_THROW(validate(p), UsageError);
  p = ProjectionParams{};
  p.neighbours = -2;
  EXPECT_THROW(validate(p), UsageError);
  p = ProjectionParams{};
  p.clip_tolerance = -1;  // "never"
  EXPECT_NO_THROW(validate(p));
}
