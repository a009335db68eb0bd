// SPDX-License-Identifier: GPL-3.0-or-later
// The smoothing of the points stage 4 put on local free-form fits (src/pipeline/freeform_smooth):
// their jitter goes, the primitives' points stay, nothing pulls across a sharp edge, a curved face
// keeps its radius to a fraction of δ.
#include "core/errors.hpp"
#include "core/random.hpp"
#include "pipeline/freeform_smooth.hpp"
#include "pipeline/projection.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace primrecon;

namespace {

constexpr double h = 0.01;  // grid spacing, δ

// A grid of spacing h over [-0.3, 0.3]² on z = 0 with normals +z. Points with x > 0 are "fitted"
// (flag 2) and lifted by N(0, (0.3 h)²); the others lie on their primitive (flag 1). With `side`,
// the plane x = 0.3 for z in [-0.3, 0), normals +x, flag 1, meets the top at a right-angled edge.
PointCloud step_cloud(std::vector<char>& flag, bool side = false) {
  PointCloud pc;
  Rng g = make_rng(3, 0);
  std::normal_distribution<double> noise(0.0, 0.3 * h);
  const int n = 30;
  for (int j = -n; j <= n; ++j)
    for (int i = -n; i <= n; ++i) {
      const double x = i * h, y = j * h;
      const bool fitted = x > 0;
      pc.positions.emplace_back(x, y, fitted ? noise(g) : 0.0);
      pc.normals.emplace_back(0, 0, 1);
      flag.push_back(fitted ? 2 : 1);
    }
  if (side)
    for (int j = -n; j <= n; ++j)
      for (int k = 1; k <= n; ++k) {
        pc.positions.emplace_back(n * h, j * h, -k * h);
        pc.normals.emplace_back(1, 0, 0);
        flag.push_back(1);
      }
  pc.labels["is_feature"].assign(pc.size(), 0);
  pc.labels["segment"].assign(pc.size(), -1);  // no primitive: heights over the tangent plane
  return pc;
}

double rms_z(const PointCloud& pc, const std::vector<char>& flag, char which) {
  double s = 0;
  std::size_t c = 0;
  for (std::size_t i = 0; i < pc.size(); ++i)
    if (flag[i] == which && pc.normals[i].z() > 0.5) s += pc.positions[i].z() * pc.positions[i].z(), ++c;
  return std::sqrt(s / double(c));
}

}  // namespace

TEST(FreeformSmooth, FittedPointsLoseTheirJitterPointsOnPrimitivesStay) {
  std::vector<char> flag;
  PointCloud pc = step_cloud(flag);
  pc.labels["is_feature"][std::size_t(pc.size() - 1)] = 1;  // a fitted corner point marked as a feature
  const PointCloud before = pc;
  Context ctx;
  const std::size_t moved = smooth_fitted_points(ctx, pc, flag, {}, 2 * h, 30, 6);
  EXPECT_EQ(moved, 30u * 61u - 1u);
  const double rms0 = rms_z(before, flag, 2), rms1 = rms_z(pc, flag, 2);
  EXPECT_GT(rms0, 0.25 * h);
  EXPECT_LT(rms1, 0.25 * rms0);  // the jitter is mostly gone (0.17 of it left after 6 passes)
  for (std::size_t i = 0; i < pc.size(); ++i)
    if (flag[i] != 2 || pc.labels["is_feature"][i]) {
      EXPECT_EQ(pc.positions[i], before.positions[i]) << i;
    }
}

TEST(FreeformSmooth, SpreadAlsoSmoothsThePrimitiveSideOfTheStep) {
  std::vector<char> flag;
  PointCloud pc = step_cloud(flag);
  // The fitted half sits 0.3 h above the primitive: a step at x = 0.
  for (std::size_t i = 0; i < pc.size(); ++i)
    if (flag[i] == 2) pc.positions[i].z() = 0.3 * h;
  const PointCloud before = pc;
  Context ctx;
  smooth_fitted_points(ctx, pc, flag, {}, 2 * h, 30, 6, /*spread=*/true);
  double max_step = 0;  // largest height difference between grid neighbours along x
  for (std::size_t i = 0; i + 1 < pc.size(); ++i)
    if (std::abs(pc.positions[i + 1].y() - pc.positions[i].y()) < 1e-12)
      max_step = std::max(max_step, std::abs(pc.positions[i + 1].z() - pc.positions[i].z()));
  EXPECT_LT(max_step, 0.15 * h);  // the 0.3 h step, spread over a few δ
  for (std::size_t i = 0; i < pc.size(); ++i) {
    const double x = pc.positions[i].x();
    if (x < -2.5 * h) {
      EXPECT_EQ(pc.positions[i], before.positions[i]) << i;  // beyond the radius
    }
    if (x > 6 * h) {
      EXPECT_NEAR(pc.positions[i].z(), 0.3 * h, 0.02 * h) << i;  // the fit's offset stays
    }
  }
}

TEST(FreeformSmooth, NothingPullsAcrossASharpEdge) {
  std::vector<char> flag;
  PointCloud pc = step_cloud(flag, /*side=*/true);
  for (std::size_t i = 0; i < pc.size(); ++i)
    if (flag[i] == 2) pc.positions[i].z() = 0;  // the top exact: only the side could move it
  const PointCloud before = pc;
  Context ctx;
  smooth_fitted_points(ctx, pc, flag, {}, 2 * h, 30, 6, true);
  for (std::size_t i = 0; i < pc.size(); ++i) EXPECT_NEAR((pc.positions[i] - before.positions[i]).norm(), 0, 1e-15) << i;
}

TEST(FreeformSmooth, ACurvedFaceKeepsItsRadius) {
  // A sphere of radius 30 h, ~11,000 points (Fibonacci lattice, spacing ≈ h), all fitted, exact.
  const double R = 30 * h;
  const int n = int(4 * M_PI * R * R / (h * h));
  PointCloud pc;
  for (int k = 0; k < n; ++k) {
    const double z = 1 - 2 * (k + 0.5) / n, r = std::sqrt(1 - z * z), a = k * M_PI * (3 - std::sqrt(5.0));
    const Vec3 u(r * std::cos(a), r * std::sin(a), z);
    pc.positions.push_back(R * u);
    pc.normals.push_back(u);
  }
  pc.labels["is_feature"].assign(pc.size(), 0);
  pc.labels["segment"].assign(pc.size(), -1);
  std::vector<char> flag(pc.size(), 2);
  Context ctx;
  auto mean_offset = [&](const PointCloud& c) {
    double mean = 0;
    for (const Vec3& p : c.positions) mean += p.norm() - R;
    return mean / double(c.size());
  };
  // Over the tangent plane (no primitive) each pass shrinks it by about the mean of d² / 2R over
  // the Gaussian, ~0.03 h here: 0.2 h in six passes.
  PointCloud flat = pc;
  smooth_fitted_points(ctx, flat, flag, {}, 2 * h, 30, 6);
  EXPECT_LT(mean_offset(flat), -0.1 * h);
  // Over a primitive that explains the curvature (a sphere of radius 0.9 R, as good as any other
  // here: the heights over it differ only by what it does not explain) nothing shrinks.
  Primitive sphere;
  sphere.type = PrimitiveType::sphere;
  sphere.origin = Vec3::Zero();
  sphere.radius = 0.9 * R;
  const Primitive prims[] = {sphere};
  PointCloud over = pc;
  over.labels["segment"].assign(pc.size(), 0);
  smooth_fitted_points(ctx, over, flag, prims, 2 * h, 30, 6);
  EXPECT_NEAR(mean_offset(over), 0.0, 0.01 * h);
}

TEST(FreeformSmooth, TheShiftBoundLimitsShrinkageButKeepsTheJitterRemoval) {
  // The sphere above, over its tangent plane (the case where a 2δ radius spans shape: clean sparse
  // input), bounded to 0.05 h: nothing moves farther, while unbounded it shrank by 0.2 h.
  const double R = 30 * h;
  const int n = int(4 * M_PI * R * R / (h * h));
  PointCloud pc;
  for (int k = 0; k < n; ++k) {
    const double z = 1 - 2 * (k + 0.5) / n, r = std::sqrt(1 - z * z), a = k * M_PI * (3 - std::sqrt(5.0));
    const Vec3 u(r * std::cos(a), r * std::sin(a), z);
    pc.positions.push_back(R * u);
    pc.normals.push_back(u);
  }
  pc.labels["is_feature"].assign(pc.size(), 0);
  pc.labels["segment"].assign(pc.size(), -1);
  std::vector<char> flag(pc.size(), 2);
  Context ctx;
  smooth_fitted_points(ctx, pc, flag, {}, 2 * h, 30, 6, false, 0.05 * h);
  double lowest = 0;
  for (const Vec3& p : pc.positions) lowest = std::min(lowest, p.norm() - R);
  EXPECT_GT(lowest, -0.0501 * h);
  EXPECT_LT(lowest, -0.049 * h);  // the bound is reached: unbounded, the passes go on
  // The jitter of N(0, (0.3 h)²) with the bound at two of its scales: still mostly gone.
  std::vector<char> step_flag;
  PointCloud step = step_cloud(step_flag);
  const PointCloud before = step;
  smooth_fitted_points(ctx, step, step_flag, {}, 2 * h, 30, 6, false, 0.6 * h);
  EXPECT_LT(rms_z(step, step_flag, 2), 0.3 * rms_z(before, step_flag, 2));
}

TEST(FreeformSmooth, Validation) {
  ProjectionParams p;
  p.freeform_smooth_radius = -1;
  EXPECT_THROW(validate(p), UsageError);
  p = {};
  p.freeform_smooth_passes = -1;
  EXPECT_THROW(validate(p), UsageError);
  p = {};
  p.freeform_smooth_max_angle = 200;
  EXPECT_THROW(validate(p), UsageError);
  p = {};
  p.freeform_smooth_max_shift = -1;
  EXPECT_THROW(validate(p), UsageError);
  EXPECT_EQ(ProjectionParams{}.freeform_smooth_max_shift, 2.0);  // on by default (thin11)
  std::vector<char> flag(3, 2);
  PointCloud pc;
  pc.positions.assign(2, Vec3::Zero());
  pc.normals.assign(2, Vec3::UnitZ());
  pc.labels["is_feature"].assign(2, 0);
  pc.labels["segment"].assign(2, -1);
  Context ctx;
  EXPECT_THROW(smooth_fitted_points(ctx, pc, flag, {}, h, 30, 1), InternalError);
}
