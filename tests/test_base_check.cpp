// SPDX-License-Identifier: GPL-3.0-or-later
// The checks against stage 1's Poisson base surface at the end of T3 and T4 (src/pipeline/base_check):
// points the primitives leave off the surface go onto it, away from the feature curves; feature
// curves that run off it are dropped, single noisy samples are not.
#include "core/random.hpp"
#include "core/errors.hpp"
#include "pipeline/base_check.hpp"
#include "pipeline/projection.hpp"
#include "eval_test_meshes.hpp"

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

using test::rounded_crease;

// Points on the sharp part (x <= 0, z <= 0) within 0.5 of its crease, |y| <= 0.8: every fifth one on
// the top face lifted 0.03 (3 × the offset threshold below) where no crease is near (x < -0.3).
PointCloud crease_points(std::vector<char>& lifted) {
  Rng g = make_rng(11, 0);
  PointCloud c;
  for (int i = 0; i < 4000; ++i) {
    const double t = -0.5 * uniform01(g), y = 1.6 * uniform01(g) - 0.8;
    const bool top = i % 2 == 0;
    const bool lift = top && t < -0.3 && i % 5 == 0;
    c.positions.push_back(top ? Vec3(t, y, lift ? 0.03 : 0.0) : Vec3(0.0, y, t));
    c.normals.push_back(top ? Vec3::UnitZ() : Vec3::UnitX());
    lifted.push_back(lift);
  }
  c.labels["is_feature"] = std::vector<int>(c.size(), 0);
  return c;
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
  const BaseSurfaceCheckCounts counts = move_onto_base_surface(ctx, c, flat_base(), {feature}, BaseSurfaceMove{0.02, 0.1});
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

TEST(BaseCheck, PointsOnTheirPrimitiveKeepAUnfoundCreaseSharp) {
  // No feature point on the crease (stage 3 did not find it). The base surface cuts the crease by
  // r(sqrt 2 - 1) = 0.041; the points within about 0.1 of it are farther than 0.01 from the round.
  Context ctx;
  std::vector<char> lifted;
  PointCloud c = crease_points(lifted);
  const std::vector<Vec3> before = c.positions;
  const TriangleMesh base = rounded_crease(0.1);
  // The projection put the points on the crease's faces onto their planes (flag 1); the lifted
  // ones it left where they were (0).
  std::vector<char> on_primitive(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) on_primitive[i] = lifted[i] ? 0 : 1;
  auto crease_distance = [](const Vec3& x) { return std::hypot(x.x(), x.z()); };

  // Without the gate the crease is rounded: its points go onto the quarter circle.
  PointCloud rounded = c;
  const BaseSurfaceCheckCounts all = move_onto_base_surface(ctx, rounded, base, {}, BaseSurfaceMove{0.01, 0});
  std::size_t cut = 0;
  for (std::size_t i = 0; i < c.size(); ++i) cut += !lifted[i] && rounded.positions[i] != before[i];
  EXPECT_GT(cut, 200u);

  // With the trust gate alone, a point on its plane moves only where the base normal at its foot is
  // more than 30° off the plane's: near the middle of the round, which still rounds the crease.
  BaseSurfaceMove m{0.01, 0, 1, 30};
  m.normal_radius = 0.02;
  PointCloud kept = c;
  const BaseSurfaceCheckCounts counts = move_onto_base_surface(ctx, kept, base, {}, m, on_primitive);
  std::size_t moved = 0, inner = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (lifted[i]) {
      ++moved;
      EXPECT_NEAR(kept.positions[i].z(), 0.0, 1e-12);  // onto the top plane of the base surface
      EXPECT_NEAR(kept.positions[i].x(), before[i].x(), 1e-12);
      EXPECT_NEAR(kept.normals[i].z(), 1.0, 1e-12);
    } else if (kept.positions[i] != before[i]) {
      ++inner;
      EXPECT_LT(crease_distance(before[i]), 0.05);
    }
  }
  EXPECT_GT(moved, 100u);
  EXPECT_GT(inner, 0u);
  EXPECT_LT(inner, cut);
  EXPECT_EQ(counts.moved, moved + inner);
  EXPECT_EQ(counts.spared_primitive + inner, cut);
  EXPECT_EQ(all.moved, cut + moved);

  // The crease test spares those too: the top and the side are two patches at 90°.
  std::vector<int>& segment = c.labels["segment"];
  for (const Vec3& x : c.positions) segment.push_back(x.z() > -1e-12 && x.x() < -1e-12 ? 0 : 1);
  m.crease_radius = 0.05;
  const BaseSurfaceCheckCounts sharp = move_onto_base_surface(ctx, c, base, {}, m, on_primitive);
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (!lifted[i]) {
      EXPECT_EQ(c.positions[i], before[i]);  // the crease stays sharp
    }
  }
  EXPECT_EQ(sharp.moved, moved);
  EXPECT_GT(sharp.spared_crease, 0u);
}

TEST(BaseCheck, APointProjectedPastItsFaceMovesOntoTheFaceThatHasNoPatch) {
  // thin_plate's rim: the side x = 0 has no primitive, and points of it (within 3 RMS of the top
  // plane z = 0) were projected onto that plane beyond its edge, at x = 0.005 .. 0.02. The base
  // surface rounds the edge by r = 0.01; at their foot it faces 56°-71° away from +z.
  Context ctx;
  PointCloud c;
  Rng g = make_rng(13, 0);
  std::vector<char> on_primitive;
  for (int i = 0; i < 400; ++i) {
    const bool rim = i % 4 == 0;
    const double y = 1.6 * uniform01(g) - 0.8;
    c.positions.push_back(rim ? Vec3(0.005 + 0.015 * uniform01(g), y, 0.0) : Vec3(-0.3 - 0.2 * uniform01(g), y, 0.0));
    c.normals.push_back(Vec3::UnitZ());
    on_primitive.push_back(1);
  }
  c.labels["is_feature"] = std::vector<int>(c.size(), 0);
  c.labels["segment"] = std::vector<int>(c.size(), 0);
  const std::vector<Vec3> before = c.positions;
  BaseSurfaceMove m{0.003, 0, 1, 30};
  m.normal_radius = 0.002;
  m.crease_radius = 0.05;
  const BaseSurfaceCheckCounts counts = move_onto_base_surface(ctx, c, rounded_crease(0.01), {}, m, on_primitive);
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (i % 4 == 0) {
      // Onto the round (its chords are within 1e-6 of the circle), facing it.
      EXPECT_NEAR(std::hypot(c.positions[i].x() + 0.01, c.positions[i].z() + 0.01), 0.01, 1e-5);
      EXPECT_GT(c.normals[i].x(), 0.5);
    } else {
      EXPECT_EQ(c.positions[i], before[i]);
    }
  }
  EXPECT_EQ(counts.moved, 100u);
  EXPECT_EQ(counts.unexplained, 100u);
}

TEST(BaseCheck, WhereTheBaseSurfaceTurnsPointsStay) {
  // The same crease with no projection flags: the turn test (20 degrees within 0.05) spares the
  // points whose foot point is on or near the quarter circle and still moves the lifted ones.
  Context ctx;
  std::vector<char> lifted;
  PointCloud c = crease_points(lifted);
  const std::vector<Vec3> before = c.positions;
  BaseSurfaceMove m{0.01, 0};
  m.max_turn_deg = 20;
  m.turn_radius = 0.05;
  const BaseSurfaceCheckCounts counts = move_onto_base_surface(ctx, c, rounded_crease(0.1), {}, m);
  std::size_t moved = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (lifted[i]) {
      ++moved;
      EXPECT_NEAR(c.positions[i].z(), 0.0, 1e-12);
    } else {
      EXPECT_EQ(c.positions[i], before[i]);
    }
  }
  EXPECT_GT(moved, 100u);
  EXPECT_EQ(counts.moved, moved);
  EXPECT_GT(counts.spared_rounded, 200u);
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
  const std::size_t removed = drop_features_off_base_surface(ctx, f, flat_base(), std::vector<double>(f.size(), 0.02), 0.05);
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
  p = ProjectionParams{};
  p.base_trust_primitives = 3;
  EXPECT_THROW(validate(p), UsageError);
  p = ProjectionParams{};
  p.base_max_turn = 200;
  EXPECT_THROW(validate(p), UsageError);
  p = ProjectionParams{};
  p.base_feature_min_offset = -0.5;
  EXPECT_THROW(validate(p), UsageError);
}
