// SPDX-License-Identifier: GPL-3.0-or-later
// The base-surface checks with ProjectionParams' scaling (src/pipeline/base_surface), shared by
// run_pipeline and `primrecon denoise`: the surface-point move's threshold has a δ floor, so that
// on clean input (noise scale far below δ) points the primitives put right do not go onto the
// base surface's rounding of a crease, while points a band away from the part still do.
#include "core/random.hpp"
#include "pipeline/base_surface.hpp"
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
