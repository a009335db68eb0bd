// The noise-adaptive PCA neighbourhood (connectivity/noise_scale): σ measured on a noisy plane,
// k kept on clean or lightly noisy points, grown as (σ/R)² and capped under heavy noise; clipped fits
// (noise_clipped) on a thin wall.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "connectivity/noise_scale.hpp"
#include "core/random.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace primrecon;

namespace {

// n points uniform on the unit square of the plane z = 0, moved by isotropic Gaussian noise σ.
std::vector<Vec3> noisy_square(std::size_t n, double sigma, std::uint64_t seed) {
  Rng rng = make_rng(seed);
  std::vector<Vec3> p(n);
  for (Vec3& q : p)
    q = Vec3(uniform01(rng), uniform01(rng), 0.0) +
        sigma * Vec3(standard_normal(rng), standard_normal(rng), standard_normal(rng));
  return p;
}

NoiseScale scale_of(Context& ctx, const std::vector<Vec3>& points, int k, double ratio, int max_k,
                    bool clipped = false) {
  return noise_scale(ctx, KdTree(points), points, k, ratio, max_k, clipped);
}

}  // namespace

TEST(NoiseScale, MeasuresTheNoiseOfAPlane) {
  Context ctx;
  const double sigma = 0.004;  // about half the spacing of 20k points on the unit square
  const NoiseScale s = scale_of(ctx, noisy_square(20000, sigma, 3), 48, 0.28, 128);
  EXPECT_NEAR(s.sigma, sigma, 0.1 * sigma);
  // The 48th neighbour of a uniform density N on area 1 lies at about sqrt(48 / (π N)).
  EXPECT_NEAR(s.reach, std::sqrt(48.0 / (M_PI * 20000.0)), 0.15 * s.reach);
}

TEST(NoiseScale, KeepsKOnCleanAndLightlyNoisyPoints) {
  Context ctx;
  EXPECT_EQ(scale_of(ctx, noisy_square(20000, 0.0, 4), 48, 0.28, 128).k, 48);
  // σ/R ≈ 0.1: the 48 nearest already span many σ.
  EXPECT_EQ(scale_of(ctx, noisy_square(20000, 0.0028, 5), 48, 0.28, 128).k, 48);
}

TEST(NoiseScale, GrowsKWithTheSquareOfTheNoiseAndStopsAtMaxK) {
  Context ctx;
  const std::vector<Vec3> p = noisy_square(20000, 0.0125, 6);  // σ/R ≈ 0.36
  const NoiseScale s = scale_of(ctx, p, 48, 0.28, 1000);
  const double r = s.sigma / s.reach;
  ASSERT_GT(r, 0.28);
  EXPECT_EQ(s.k, int(48.0 * (r / 0.28) * (r / 0.28)));
  ASSERT_GT(s.k, 60);
  EXPECT_EQ(scale_of(ctx, p, 48, 0.28, 60).k, 60);
  EXPECT_EQ(scale_of(ctx, p, 48, 0.0, 1000).k, 48);  // ratio 0 = off
}

TEST(NoiseScale, ClippedFitsDoNotCountTheSecondSheetOfAThinWallAsNoise) {
  // A wall 6.5σ thick (pipe_tee's at 0.5% noise): every 160-point ball holds both sheets, whose
  // plain plane fit sees σ ≈ 3.5× the truth and takes k from 48 to the cap.
  Context ctx;
  const double sigma = 0.004, wall = 6.5 * sigma;
  std::vector<Vec3> p = noisy_square(10000, sigma, 7);
  for (const Vec3& q : noisy_square(10000, sigma, 8)) p.push_back(q + Vec3(0, 0, wall));
  const NoiseScale plain = scale_of(ctx, p, 48, 0.28, 96);
  EXPECT_GT(plain.sigma, 2.5 * sigma);
  EXPECT_GT(plain.k, 80);
  const NoiseScale s = scale_of(ctx, p, 48, 0.28, 96, true);
  EXPECT_NEAR(s.sigma, sigma, 0.1 * sigma);
  EXPECT_EQ(s.k, 48);
}

TEST(NoiseScale, ClippedFitsMeasureTheNoiseOfASingleSheetLikePlainOnes) {
  // The clipped tails are corrected for: on one noisy plane both estimates agree.
  Context ctx;
  for (double sigma : {0.004, 0.0125}) {
    const std::vector<Vec3> p = noisy_square(20000, sigma, 9);
    const NoiseScale s = scale_of(ctx, p, 48, 0.28, 96, true);
    EXPECT_NEAR(s.sigma, sigma, 0.1 * sigma);
    EXPECT_NEAR(s.sigma, scale_of(ctx, p, 48, 0.28, 96).sigma, 0.05 * sigma);
  }
}

TEST(NoiseScale, SheetRatioSwitchesToClippedFitsOnAThinWallOnly) {
  // noise_sheets: the clipped σ replaces the plain one only where a second sheet dominates the
  // plain fits (this wall: ratio ≈ 3.5); a single sheet with a right-angled crease keeps its plain
  // σ and k exactly (ratio ≈ 1).
  Context ctx;
  const double sigma = 0.004, wall = 6.5 * sigma;
  std::vector<Vec3> p = noisy_square(10000, sigma, 7);
  for (const Vec3& q : noisy_square(10000, sigma, 8)) p.push_back(q + Vec3(0, 0, wall));
  const NoiseScale s = noise_scale(ctx, KdTree(p), p, 48, 0.28, 96, false, 1.5);
  EXPECT_GT(s.sheet_ratio, 2.5);
  EXPECT_NEAR(s.sigma, sigma, 0.1 * sigma);
  EXPECT_EQ(s.k, 48);
  std::vector<Vec3> l = noisy_square(10000, 0.0125, 10);
  for (const Vec3& q : noisy_square(10000, 0.0125, 11)) l.push_back(Vec3(1 + q.z(), q.y(), q.x()));
  const NoiseScale crease = noise_scale(ctx, KdTree(l), l, 48, 0.28, 96, false, 1.5);
  const NoiseScale plain = scale_of(ctx, l, 48, 0.28, 96);
  EXPECT_GT(crease.sheet_ratio, 0.9);
  EXPECT_LT(crease.sheet_ratio, 1.5);
  EXPECT_EQ(crease.sigma, plain.sigma);
  EXPECT_EQ(crease.k, plain.k);
  EXPECT_GT(plain.k, 48);  // the noise makes k grow, so a switch would show
}
