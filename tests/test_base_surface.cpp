// SPDX-License-Identifier: GPL-3.0-or-later
// The base-surface checks with ProjectionParams' scaling (src/pipeline/base_surface), shared by
// run_pipeline and `primrecon denoise`: the surface-point move's threshold has a δ floor, so that
// on clean input (noise scale far below δ) points the primitives put right do not go onto the
// base surface's rounding of a crease, while points a band away from the part still do.
#include "core/random.hpp"
#include "pipeline/base_surface.hpp"
#include "spatial/kdtree.hpp"
#include "eval_test_meshes.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace primrecon;

namespace {

using test::rounded_crease;

}  // namespace

TEST(BaseSurface, MoveThresholdIsTheLargerOfNoiseScaleAndDeltaFloor) {
  ProjectionParams p;
  p.base_max_offset = 1.0;
  p.base_min_offset = 0.8;
  EXPECT_DOUBLE_EQ(base_move_threshold(p, 0.001, 0.01), 0.008);  // clean: the floor
  EXPECT_DOUBLE_EQ(base_move_threshold(p, 0.0125, 0.01), 0.0125);  // 0.5% noise: s ≈ 1.25 δ
  p.base_min_offset = 0;
  EXPECT_DOUBLE_EQ(base_move_threshold(p, 0.001, 0.01), 0.001);
  p.base_max_offset = 0;  // the move is off: the floor does not turn it on
  p.base_min_offset = 0.8;
  EXPECT_DOUBLE_EQ(base_move_threshold(p, 0.001, 0.01), 0.0);
}

TEST(BaseSurface, DeltaFloorKeepsCleanPointsAtARoundedCreaseAndStillMovesABand) {
  // Clean points (noise scale 1e-4) on a sharp crease x <= 0, z <= 0 at spacing δ = 0.05, which the
  // base surface rounds with r = 0.1: the corner lies 0.041 (0.83 δ) off it. A band of points on the
  // top face far from the crease is lifted 0.15 (3 δ) off the part, where no primitive explains it.
  const double r = 0.1, delta = 0.05;
  const TriangleMesh base = rounded_crease(r);
  Rng g = make_rng(5, 0);
  PointCloud c;
  std::vector<char> lifted;
  for (int i = 0; i < 3000; ++i) {
    const double t = -0.6 * uniform01(g), y = 1.6 * uniform01(g) - 0.8;
    const bool top = i % 2 == 0;
    const bool lift = top && t < -0.4 && i % 7 == 0;
    c.positions.push_back(top ? Vec3(t, y, lift ? 3 * delta : 0.0) : Vec3(0.0, y, t));
    c.normals.push_back(top ? Vec3::UnitZ() : Vec3::UnitX());
    lifted.push_back(lift);
  }
  c.labels["is_feature"] = std::vector<int>(c.size(), 0);
  c.labels["segment"] = std::vector<int>(c.size(), 0);
  const std::vector<char> on_primitive(c.size(), 0);  // the gate on primitives plays no part here
  const BaseSurfaceScale scale{.noise_scale = 1e-4, .delta = delta};
  Context ctx;
  auto count_moved = [&](double floor, std::size_t& moved_band, std::size_t& moved_part) {
    ProjectionParams p;
    p.base_min_offset = floor;
    PointCloud q = c;
    const BaseSurfaceCheckCounts n = move_points_onto_base(ctx, q, base, {}, on_primitive, p, scale);
    moved_band = moved_part = 0;
    for (std::size_t i = 0; i < q.size(); ++i)
      if (q.positions[i] != c.positions[i]) ++(lifted[i] ? moved_band : moved_part);
    return n.moved;
  };
  std::size_t band = 0, part = 0, bands = 0;
  for (char l : lifted) bands += l;
  ASSERT_GT(bands, 50u);
  // No floor: the threshold is 1e-4, and every point at the round (|t| < 0.1) goes onto it.
  std::size_t moved = count_moved(0.0, band, part);
  EXPECT_EQ(moved, band + part);
  EXPECT_EQ(band, bands);
  EXPECT_GT(part, 300u);
  // A 1 δ floor: the sharp crease stays, the band still goes.
  moved = count_moved(1.0, band, part);
  EXPECT_EQ(moved, band + part);
  EXPECT_EQ(band, bands);
  EXPECT_EQ(part, 0u);
}

TEST(BaseSurface, FeatureTestFloorFollowsTheLocalSpacing) {
  // Input points on the plane z = 0 (the base surface): a grid at spacing 0.01 for x < 0 and 0.03
  // for x > 0, so δ ≈ 0.0137 and the local spacing is ≈ 0.0114 and ≈ 0.034. Two curves of feature
  // points run along y at z = 0.02, one over each half: with the noise scale at 0 only the floor
  // decides, 1 × the local spacing (at least δ) keeps the sparse half's curve (the base surface
  // rounds a crease there by more) and drops the dense half's; 1 × δ everywhere drops both.
  TriangleMesh base;
  base.vertices = {Vec3(-1, -1, 0), Vec3(1, -1, 0), Vec3(1, 1, 0), Vec3(-1, 1, 0)};
  base.faces = {{0, 1, 2}, {0, 2, 3}};
  std::vector<Vec3> points;
  for (double x = -0.995; x < 0; x += 0.01)
    for (double y = -0.995; y < 1; y += 0.01) points.emplace_back(x, y, 0.0);
  for (double x = 0.015; x < 1; x += 0.03)
    for (double y = -0.985; y < 1; y += 0.03) points.emplace_back(x, y, 0.0);
  Context ctx;
  const double delta = average_spacing(ctx, points);
  ASSERT_GT(delta, 0.012);
  ASSERT_LT(delta, 0.016);
  auto curves = [] {
    FeatureResult f;
    for (int c = 0; c < 2; ++c)
      for (int i = 0; i <= 40; ++i) {
        f.positions.emplace_back(c == 0 ? -0.5 : 0.5, -0.4 + 0.02 * i, 0.02);
        f.normal.push_back(Vec3::UnitZ());
        f.normal_a.push_back(Vec3::UnitZ());
        f.normal_b.push_back(Vec3::UnitY());
        f.segment_a.push_back(0);
        f.segment_b.push_back(1);
        f.segment_c.push_back(-1);
        f.curve.push_back(c);
        if (i > 0) {
          const int v = int(f.positions.size()) - 1;
          f.curves.edges.push_back({v - 1, v});
          f.curves.edge_labels["curve"].push_back(c);
        }
      }
    f.curves.vertices = f.positions;
    return f;
  };
  const BaseSurfaceScale scale{.noise_scale = 0.0, .delta = delta};
  ProjectionParams p;
  p.base_feature_min_offset = 1.0;
  FeatureResult local = curves();
  EXPECT_EQ(drop_features_off_base(ctx, local, base, points, p, scale), 41u);
  for (const Vec3& q : local.positions) EXPECT_GT(q.x(), 0.0);
  p.base_feature_spacing_k = 0;
  FeatureResult global = curves();
  EXPECT_EQ(drop_features_off_base(ctx, global, base, points, p, scale), 82u);
}
