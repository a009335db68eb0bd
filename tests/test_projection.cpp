// SPDX-License-Identifier: GPL-3.0-or-later
// The end of T4: stage 4's local bias of a primitive decides where the pipeline's projection puts a
// point on the primitive shifted by it (a free-form bump inside a face that the GA covered with one plane).
#include "core/random.hpp"
#include "denoise/denoise.hpp"
#include "pipeline/projection.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace primrecon;

namespace {

// Height of the bump: 0.012 at the centre (1.5 noise sigmas), below 0.001 beyond r = 0.22.
double bump(double x, double y) { return 0.012 * std::exp(-(x * x + y * y) / (2 * 0.1 * 0.1)); }

struct Projected {
  std::vector<Vec3> points;
  std::size_t shifted = 0;
};

Projected denoise_and_project(const std::vector<Vec3>& pts, const DenoiseParams& dp, bool use_bias) {
  Context ctx;
  const std::size_t n = pts.size();
  const std::vector<Vec3> nrm(n, Vec3::UnitZ());
  const std::vector<int> seg(n, 0);
  double sq = 0;
  for (const Vec3& p : pts) sq += p.z() * p.z();
  SegmentationResult s;
  s.segment = seg;
  s.primitives = {Primitive{PrimitiveType::plane, Vec3::Zero(), Vec3::UnitZ(), 0, 0}};
  s.segment_rms = {std::sqrt(sq / double(n))};
  s.segment_size = {int(n)};
  s.normals = nrm;
  const DenoiseResult d = denoise(ctx, {pts, nrm, seg, s.segment_rms, s.segment_size, {}, s.primitives}, dp);
  PointCloud c;
  c.positions = d.points;
  c.normals = d.normals;
  c.labels["segment"] = std::vector<int>(d.points.size(), 0);
  c.labels["is_feature"] = std::vector<int>(d.points.size(), 0);
  c.labels["primitive_type"] = std::vector<int>(d.points.size(), int(PrimitiveType::plane));
  std::vector<Vec3> input;
  for (int i : d.index) input.push_back(pts[std::size_t(i)]);
  const ProjectionCounts counts =
      project_onto_primitives(ctx, c, s, robust_patch_scale(input, s), FeatureResult{}, d.diagnostics.delta,
                              ProjectionParams{}, use_bias ? std::span<const double>(d.bias) : std::span<const double>());
  return {c.positions, counts.shifted};
}

}  // namespace

TEST(Projection, PutsAFreeFormBumpOnItsBiasCorrectedPlane) {
  // 0.8% noise on a plane with a bump of 1.5 sigmas: the patch's fit error is within 1.1x the noise,
  // so every test by fit quality trusts the plane, yet projecting onto it flattens the bump.
  Rng g = make_rng(21, 0);
  std::vector<Vec3> pts;
  for (int i = 0; i < 20000; ++i) {
    const double x = uniform01(g) - 0.5, y = uniform01(g) - 0.5;
    pts.push_back(Vec3(x, y, bump(x, y) + 0.008 * standard_normal(g)));
  }
  DenoiseParams dp;
  dp.bias_radius = 6;
  const Projected flagged = denoise_and_project(pts, dp, true), flat = denoise_and_project(pts, dp, false);
  const auto errors = [](const std::vector<Vec3>& p, double r_lo, double r_hi, double& on_plane) {
    double err = 0;
    std::size_t n = 0, exact = 0;
    for (const Vec3& q : p) {
      const double r = std::hypot(q.x(), q.y());
      if (r < r_lo || r >= r_hi) continue;
      err += std::abs(q.z() - bump(q.x(), q.y()));
      exact += std::abs(q.z()) < 1e-12;
      ++n;
    }
    on_plane = double(exact) / double(n);
    return err / double(n);
  };
  double top_on_plane = 0, top_flat = 0, rim_on_plane = 0;
  const double top = errors(flagged.points, 0.0, 0.08, top_on_plane);
  const double top_if_flat = errors(flat.points, 0.0, 0.08, top_flat);
  errors(flagged.points, 0.3, 0.45, rim_on_plane);
  EXPECT_GT(flagged.shifted, 500u);
  EXPECT_EQ(flat.shifted, 0u);
  // Flattened, the top is ~0.010 off the surface; shifted, the error is that of the bias estimate.
  EXPECT_GT(top_if_flat, 0.008);
  EXPECT_GT(top_flat, 0.99);
  EXPECT_LT(top, 0.5 * top_if_flat) << top_if_flat;
  EXPECT_LT(top_on_plane, 0.2);
  // Far from the bump the plane is the surface: those points are still projected onto it.
  EXPECT_GT(rim_on_plane, 0.9);
}

TEST(Projection, PointsOffAnApproximatingPlaneGoOntoTheirLocalFit) {
  // The bump of the test above, with stage 4's free-form fallback instead of the bias: where the
  // local quadric fit lies significantly off the plane, the point ends on the fit and the projection
  // leaves it there; away from the bump the plane is the surface and its points stay on it.
  Rng g = make_rng(21, 0);
  std::vector<Vec3> pts;
  for (int i = 0; i < 20000; ++i) {
    const double x = uniform01(g) - 0.5, y = uniform01(g) - 0.5;
    pts.push_back(Vec3(x, y, bump(x, y) + 0.008 * standard_normal(g)));
  }
  DenoiseParams on, off;
  on.freeform_radius = 10;
  on.freeform_min_fraction = 0.05;  // the bump is ~15% of the plane's patch
  off.freeform_radius = 0;
  const Projected fit = denoise_and_project(pts, on, true), flat = denoise_and_project(pts, off, true);
  const auto error = [](const std::vector<Vec3>& p, double r_lo, double r_hi) {
    double err = 0;
    std::size_t n = 0;
    for (const Vec3& q : p) {
      const double r = std::hypot(q.x(), q.y());
      if (r < r_lo || r >= r_hi) continue;
      err += std::abs(q.z() - bump(q.x(), q.y()));
      ++n;
    }
    return err / double(n);
  };
  EXPECT_GT(fit.shifted, 500u);
  EXPECT_EQ(flat.shifted, 0u);
  const double top = error(fit.points, 0.0, 0.08), top_flat = error(flat.points, 0.0, 0.08);
  EXPECT_LT(top, 0.5 * top_flat) << top_flat;
  std::size_t rim = 0, rim_exact = 0;
  for (const Vec3& q : fit.points)
    if (std::hypot(q.x(), q.y()) > 0.35 && std::abs(q.x()) < 0.45 && std::abs(q.y()) < 0.45)
      ++rim, rim_exact += std::abs(q.z()) < 1e-12;
  EXPECT_GT(double(rim_exact), 0.9 * double(rim));
}
