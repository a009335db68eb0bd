// SPDX-License-Identifier: GPL-3.0-or-later
#include "core/errors.hpp"
#include "core/random.hpp"
#include "spatial/kdtree.hpp"
#include "spatial/spatial_order.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>

using namespace primrecon;

namespace {

std::vector<double> brute_knn(const std::vector<Vec3>& pts, const Vec3& q, int k) {
  std::vector<double> d;
  for (const Vec3& p : pts) d.push_back((p - q).squaredNorm());
  std::sort(d.begin(), d.end());
  d.resize(std::min<std::size_t>(d.size(), std::size_t(k)));
  return d;
}

std::vector<Vec3> random_points(int n, std::uint64_t seed) {
  Rng r = make_rng(seed);
  std::vector<Vec3> p;
  for (int i = 0; i < n; ++i) p.emplace_back(uniform01(r), uniform01(r), uniform01(r));
  return p;
}

void expect_agrees_with_brute_force(const std::vector<Vec3>& pts, std::uint64_t seed) {
  KdTree tree(pts);
  Rng r = make_rng(seed, 99);
  std::vector<int> idx;
  std::vector<double> d;
  for (int t = 0; t < 50; ++t) {
    const Vec3 q = pts[std::size_t(r() % pts.size())] + 0.01 * Vec3(uniform01(r), uniform01(r), uniform01(r));
    for (int k : {1, 5, 17}) {
      tree.knn(q, k, idx, d);
      const auto expected = brute_knn(pts, q, k);
      ASSERT_EQ(d.size(), expected.size());
      for (std::size_t i = 0; i < d.size(); ++i) {
        EXPECT_NEAR(d[i], expected[i], 1e-12);
        EXPECT_NEAR((pts[std::size_t(idx[i])] - q).squaredNorm(), d[i], 1e-12);
      }
    }
    const double radius = 0.15;
    tree.radius(q, radius, idx, &d);
    std::size_t expected = 0;
    for (const Vec3& p : pts) expected += (p - q).norm() <= radius;
    EXPECT_EQ(idx.size(), expected);
    EXPECT_TRUE(std::is_sorted(d.begin(), d.end()));
  }
}

}  // namespace

TEST(KdTree, AgreesWithBruteForceOnRandomPoints) { expect_agrees_with_brute_force(random_points(2000, 1), 1); }

TEST(KdTree, AgreesWithBruteForceOnDegenerateSets) {
  auto pts = random_points(500, 2);
  for (Vec3& p : pts) p.z() = 0.25;  // a plane
  expect_agrees_with_brute_force(pts, 2);

  std::vector<Vec3> line;
  for (int i = 0; i < 500; ++i) line.emplace_back(0.001 * i, 0.002 * i, -0.001 * i);
  expect_agrees_with_brute_force(line, 3);

  auto dup = random_points(100, 4);
  for (int i = 0; i < 400; ++i) dup.push_back(dup[std::size_t(i % 7)]);  // heavy duplicates
  expect_agrees_with_brute_force(dup, 4);
}

TEST(KdTree, BatchQueriesMatchSingleQueriesAndExcludeSelf) {
  const auto pts = random_points(3000, 5);
  KdTree tree(pts);
  Context ctx;
  ctx.set_threads(2);
  const KnnTable t = tree.knn_self(ctx, 8);
  std::vector<int> idx;
  std::vector<double> d;
  for (std::size_t q = 0; q < pts.size(); q += 37) {
    tree.knn(pts[q], 9, idx, d);
    for (int j = 0; j < 8; ++j) {
      EXPECT_NE(t.row(q)[j], int(q));
      EXPECT_NEAR(t.row_sq_distance(q)[j], d[std::size_t(j) + 1], 1e-12);
    }
  }
}

TEST(KdTree, FewerPointsThanK) {
  KdTree tree({Vec3(0, 0, 0), Vec3(1, 0, 0)});
  Context ctx;
  const KnnTable t = tree.knn_self(ctx, 4);
  EXPECT_EQ(t.row(0)[0], 1);
  EXPECT_EQ(t.row(0)[1], -1);
  EXPECT_TRUE(std::isinf(t.row_sq_distance(0)[1]));
}

TEST(AverageSpacing, AgreesWithBruteForce) {
  std::vector<Vec3> grid;
  for (int i = 0; i < 30; ++i)
    for (int j = 0; j < 30; ++j) grid.emplace_back(0.1 * i, 0.1 * j, 0);
  for (const auto& pts : {grid, random_points(700, 6)}) {
    double expected = 0;
    for (const Vec3& p : pts) {
      auto d = brute_knn(pts, p, 7);  // the first is the point itself
      double s = 0;
      for (int j = 1; j < 7; ++j) s += std::sqrt(d[std::size_t(j)]);
      expected += s / 6;
    }
    expected /= double(pts.size());
    Context ctx;
    EXPECT_NEAR(average_spacing(ctx, pts, 6), expected, 1e-12);
  }
  Context ctx;
  // Interior grid points: 4 neighbours at 0.1 and 2 at 0.1·√2.
  EXPECT_GT(average_spacing(ctx, grid, 6), (4 * 0.1 + 2 * 0.1 * std::sqrt(2.0)) / 6);
  EXPECT_THROW(average_spacing(ctx, {Vec3(0, 0, 0)}), InputError);
}

TEST(KdTree, RejectsNaN) {
  EXPECT_THROW(KdTree({Vec3(0, 0, std::nan(""))}), InputError);
}

TEST(MortonOrder, VisitsEachOctantOfAGridBeforeTheNext) {
  // A shuffled 4×4×4 grid: the Z-order visits every aligned 2×2×2 cube as one run of 8 points,
  // and the first run is the cube at the origin.
  std::vector<Vec3> pts;
  for (int x = 0; x < 4; ++x)
    for (int y = 0; y < 4; ++y)
      for (int z = 0; z < 4; ++z) pts.emplace_back(x, y, z);
  Rng g = make_rng(9, 0);
  std::shuffle(pts.begin(), pts.end(), g);
  const std::vector<int> order = morton_order(pts);
  ASSERT_EQ(order.size(), pts.size());
  std::vector<int> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  for (int i = 0; i < int(sorted.size()); ++i) ASSERT_EQ(sorted[i], i);
  for (std::size_t run = 0; run < 8; ++run) {
    const Vec3 corner = pts[order[run * 8]];
    for (std::size_t k = 0; k < 8; ++k) {
      const Vec3 d = pts[order[run * 8 + k]] - corner;
      EXPECT_TRUE(d.cwiseAbs().maxCoeff() <= 1.0 && d.minCoeff() >= 0.0) << "run " << run << " entry " << k;
    }
  }
  EXPECT_EQ(pts[order[0]], Vec3(0, 0, 0));
  EXPECT_EQ(pts[order[63]], Vec3(3, 3, 3));
}

TEST(MortonOrder, KeepsDuplicatesInIndexOrderAndPutsNonFinitePointsLast) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<Vec3> pts = {{1, 1, 1}, {nan, 0, 0}, {0, 0, 0}, {1, 1, 1}, {0, 0, 0}};
  EXPECT_EQ(morton_order(pts), (std::vector<int>{2, 4, 0, 3, 1}));
  EXPECT_TRUE(morton_order({}).empty());
}
