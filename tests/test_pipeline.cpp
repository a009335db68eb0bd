// SPDX-License-Identifier: GPL-3.0-or-later
// The whole method on a noisy box built in code: a closed mesh whose sharp edges are the box's.
#include "core/errors.hpp"
#include "core/mesh_topology.hpp"
#include "core/random.hpp"
#include "pipeline/pipeline.hpp"
#include "pipeline/segment_points.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>

using namespace primrecon;

namespace {

const Vec3 kHalf(0.5, 0.35, 0.25);

// Area-uniform samples on the box's six faces with Gaussian noise of std `sigma`; no normals.
PointCloud noisy_box(int n, double sigma, std::uint64_t seed) {
  Rng rng = make_rng(seed);
  const std::array<double, 3> area{kHalf.y() * kHalf.z(), kHalf.x() * kHalf.z(), kHalf.x() * kHalf.y()};
  const double total = area[0] + area[1] + area[2];
  PointCloud c;
  for (int i = 0; i < n; ++i) {
    const double u = uniform01(rng) * total;
    const int axis = u < area[0] ? 0 : (u < area[0] + area[1] ? 1 : 2);
    Vec3 p;
    for (int k = 0; k < 3; ++k) p[k] = (2 * uniform01(rng) - 1) * kHalf[k];
    p[axis] = uniform01(rng) < 0.5 ? -kHalf[axis] : kHalf[axis];
    c.positions.push_back(p + sigma * Vec3(standard_normal(rng), standard_normal(rng), standard_normal(rng)));
  }
  return c;
}

// Distance from x to the nearest of the box's 12 edges.
double distance_to_box_edges(const Vec3& x) {
  double best = 1e9;
  for (int along = 0; along < 3; ++along) {
    const int a = (along + 1) % 3, b = (along + 2) % 3;
    for (double sa : {-1.0, 1.0})
      for (double sb : {-1.0, 1.0}) {
        const double t = std::clamp(x[along], -kHalf[along], kHalf[along]);
        Vec3 q;
        q[along] = t;
        q[a] = sa * kHalf[a];
        q[b] = sb * kHalf[b];
        best = std::min(best, (x - q).norm());
      }
  }
  return best;
}

struct SharpEdges {
  std::vector<std::pair<Vec3, Vec3>> segments;
};

SharpEdges sharp_edges(const TriangleMesh& m, double min_angle_deg) {
  std::map<std::pair<int, int>, std::vector<Vec3>> normals;
  for (const Triangle& f : m.faces) {
    const Vec3 n = (m.vertices[f[1]] - m.vertices[f[0]]).cross(m.vertices[f[2]] - m.vertices[f[0]]).normalized();
    for (int c = 0; c < 3; ++c) normals[{std::min(f[c], f[(c + 1) % 3]), std::max(f[c], f[(c + 1) % 3])}].push_back(n);
  }
  SharpEdges s;
  for (const auto& [e, ns] : normals)
    if (ns.size() == 2 && ns[0].dot(ns[1]) < std::cos(min_angle_deg * M_PI / 180.0))
      s.segments.emplace_back(m.vertices[std::size_t(e.first)], m.vertices[std::size_t(e.second)]);
  return s;
}

// The mesh's creases (dihedral angle above 30°) are the box's edges: every crease lies within
// 0.2δ of an edge and every edge is within 0.2δ of a crease.
void expect_box_creases(const PipelineResult& r) {
  const SharpEdges s = sharp_edges(r.mesh, 30.0);
  ASSERT_FALSE(s.segments.empty());
  // Every crease of the mesh lies on a box edge ...
  double worst = 0;
  for (const auto& [a, b] : s.segments) worst = std::max({worst, distance_to_box_edges(a), distance_to_box_edges(b)});
  EXPECT_LT(worst, 0.2 * r.spacing) << s.segments.size() << " sharp edges";
  // ... and every box edge is a crease of the mesh.
  double gap = 0;
  for (int along = 0; along < 3; ++along)
    for (double sa : {-1.0, 1.0})
      for (double sb : {-1.0, 1.0})
        for (int k = 0; k <= 40; ++k) {
          Vec3 q;
          q[along] = (2.0 * k / 40 - 1) * kHalf[along];
          q[(along + 1) % 3] = sa * kHalf[(along + 1) % 3];
          q[(along + 2) % 3] = sb * kHalf[(along + 2) % 3];
          double d = 1e9;
          for (const auto& [a, b] : s.segments) {
            const Vec3 ab = b - a;
            const double along_ab = std::clamp((q - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
            d = std::min(d, (a + along_ab * ab - q).norm());
          }
          gap = std::max(gap, d);
        }
  EXPECT_LT(gap, 0.2 * r.spacing);
}

}  // namespace

// One pipeline run (each ctest case is its own process, so a fixture would rerun it per case).
TEST(Pipeline, NoisyBox) {
  const PointCloud cloud = noisy_box(6000, 0.003, 7);
  Context ctx;
  ctx.set_threads(2);
  const PipelineParams defaults;
  const PipelineResult r = run_pipeline(ctx, cloud, defaults);
  SCOPED_TRACE("noisy box, 6000 points");

  // A closed mesh on the points ...
  const MeshTopology t = mesh_topology(r.mesh);
  EXPECT_TRUE(t.closed_manifold());
  EXPECT_EQ(t.components, 1u);
  EXPECT_EQ(r.diagnostics["t5"]["self_intersecting_pairs"].get<std::size_t>(), 0u);
  EXPECT_EQ(r.diagnostics["t5"]["zero_area_faces"].get<std::size_t>(), 0u);
  const auto& origin = r.mesh.vertex_labels.at("point");
  for (std::size_t v = 0; v < r.mesh.vertices.size(); ++v)
    ASSERT_EQ(r.mesh.vertices[v], r.points.positions[std::size_t(origin[v])]);
  // Outward, with the box's volume.
  double volume = 0;
  for (const Triangle& f : r.mesh.faces)
    volume += r.mesh.vertices[f[0]].dot(r.mesh.vertices[f[1]].cross(r.mesh.vertices[f[2]])) / 6.0;
  EXPECT_NEAR(volume, 8 * kHalf.prod(), 0.01 * 8 * kHalf.prod());

  // ... made of six planes ...
  ASSERT_EQ(r.primitives.size(), 6u);
  for (const Primitive& p : r.primitives) EXPECT_EQ(p.type, PrimitiveType::plane);

  // ... whose creases are the box's edges. The checks against stage 1's base surface are on by
  // default; at 6,000 points screened Poisson rounds the box's creases by more than 1.6 noise
  // scales, and the feature test's δ floor keeps every feature point (without it all 777 went and
  // the creases ended up 0.045 from the edges); no point on the six planes moves onto the round.
  EXPECT_EQ(r.diagnostics["t3"]["dropped_off_base_surface"].get<std::size_t>(), 0u);
  EXPECT_GT(r.diagnostics["t4"]["base_surface_checked"].get<std::size_t>(), 1000u);
  EXPECT_GT(r.diagnostics["t4"]["base_surface_spared_on_primitive"].get<std::size_t>(), 0u);
  // The free-form fallback (on by default) finds no approximating patch among the six planes.
  EXPECT_EQ(r.diagnostics["t4"]["freeform_patches"].get<std::size_t>(), 0u);
  expect_box_creases(r);

  // The same seed gives the same mesh on one thread.
  Context one;
  one.set_threads(1);
  const PipelineResult again = run_pipeline(one, cloud, defaults);
  EXPECT_EQ(again.mesh.faces, r.mesh.faces);
  EXPECT_EQ(again.mesh.vertices, r.mesh.vertices);
}

// The ellipsoid x²/a² + y²/b² + z²/c² = 1 with semi-axes kAxes: no plane, sphere, cylinder or cone
// fits it, so every patch only approximates it (a free-form part).
const Vec3 kAxes(0.5, 0.35, 0.25);

// Samples on the ellipsoid (uniform directions, stretched) with Gaussian noise of std `sigma`.
PointCloud noisy_ellipsoid(int n, double sigma, std::uint64_t seed) {
  Rng rng = make_rng(seed);
  PointCloud c;
  for (int i = 0; i < n; ++i) {
    const Vec3 u = Vec3(standard_normal(rng), standard_normal(rng), standard_normal(rng)).normalized();
    c.positions.push_back(u.cwiseProduct(kAxes) + sigma * Vec3(standard_normal(rng), standard_normal(rng), standard_normal(rng)));
  }
  return c;
}

// RMS over the non-feature points of their distance to the ellipsoid (first order: (F - 1) / |∇F|).
double rms_off_ellipsoid(const PipelineResult& r) {
  double s = 0;
  std::size_t n = 0;
  const std::vector<int>& feature = r.points.labels.at("is_feature");
  for (std::size_t i = 0; i < r.points.size(); ++i) {
    if (feature[i]) continue;
    const Vec3 q = r.points.positions[i].cwiseQuotient(kAxes);
    const double d = (q.squaredNorm() - 1) / (2 * q.cwiseQuotient(kAxes).norm());
    s += d * d, ++n;
  }
  return std::sqrt(s / double(n));
}

TEST(Pipeline, FreeFormPointsEndOnTheirLocalFitsSmoothed) {
  // The free-form fallback and the smoothing of its points are on in the pipeline by default, with
  // the fits' scatter test and the smoothing's shift bound (thin11).
  const PointCloud cloud = noisy_ellipsoid(8000, 0.004, 5);
  Context ctx;
  ctx.set_threads(2);
  const PipelineParams defaults;
  EXPECT_EQ(defaults.denoise.freeform_max_scatter, 1.6);
  EXPECT_EQ(defaults.projection.freeform_smooth_max_shift, 2.0);
  const PipelineResult on = run_pipeline(ctx, cloud, defaults);
  PipelineParams off = defaults;
  off.denoise.freeform_radius = 0;
  const PipelineResult without = run_pipeline(ctx, cloud, off);
  EXPECT_GT(on.diagnostics["t4"]["freeform_patches"].get<std::size_t>(), 0u);
  EXPECT_GT(on.diagnostics["t4"]["freeform_points_smoothed"].get<std::size_t>(), 1000u);
  EXPECT_EQ(without.diagnostics["t4"]["freeform_points_smoothed"].get<std::size_t>(), 0u);
  const double rms_on = rms_off_ellipsoid(on), rms_off = rms_off_ellipsoid(without);
  RecordProperty("rms_on", std::to_string(rms_on));
  RecordProperty("rms_off", std::to_string(rms_off));
  // Noise σ = 0.004: the points end 0.0016 RMS off the ellipsoid, against 0.0024 on its primitives.
  EXPECT_LT(rms_on, 0.002);
  EXPECT_LT(rms_on, 0.8 * rms_off);
  EXPECT_TRUE(mesh_topology(on.mesh).closed_manifold());
  EXPECT_EQ(on.diagnostics["t5"]["self_intersecting_pairs"].get<std::size_t>(), 0u);
}

// reconstruct runs stage 2 without the coaxial snap (see pipeline_detection_defaults), and stage 5
// carries a shell's reversal over the rest of each patch it reached (2 delta).
TEST(Pipeline, StageTwoAndFiveDefaultsOfReconstruct) {
  const PipelineParams defaults;
  EXPECT_EQ(defaults.detection.coaxial_snap, 0.0);
  EXPECT_TRUE(defaults.untangle.reorient_inverted_shells);
  EXPECT_EQ(defaults.untangle.reorient_patch_radius, 2.0);
}

TEST(Pipeline, RejectsUnusableInput) {
  Context ctx;
  PointCloud few = noisy_box(5, 0.0, 1);
  EXPECT_THROW(run_pipeline(ctx, few, {}), InputError);
  PointCloud nan = noisy_box(100, 0.0, 1);
  nan.positions[3].x() = std::nan("");
  EXPECT_THROW(run_pipeline(ctx, nan, {}), InputError);
}

// A bad stage-3 parameter is reported before stages 1-2 run, not after them: the cancel callback
// would see stage 1's progress otherwise.
TEST(Pipeline, RejectsABadFeatureParameterBeforeAnyWork) {
  Context ctx;
  bool progressed = false;
  ctx.on_progress = [&](std::string_view, double) {
    progressed = true;
    return true;
  };
  PipelineParams params;
  params.features.min_crossing_angle_deg = 100;
  EXPECT_THROW(run_pipeline(ctx, noisy_box(2000, 0.005, 1), params), UsageError);
  EXPECT_FALSE(progressed);
}

// Stages 1-2 for `primrecon segment` / `features` / `denoise` and bench_segmentation run in the
// pipeline's frame (normalised, Morton order), so the input's order and frame do not change the
// segmentation: a shuffled, scaled and shifted copy gets the same labels point for point, and the
// primitives and RMS come back in the copy's own frame.
TEST(Pipeline, SegmentPointsIsIndependentOfTheInputOrderAndFrame) {
  const PointCloud cloud = noisy_box(4000, 0.003, 3);
  const double scale = 20.0;
  const Vec3 shift(5, -3, 100);
  std::vector<int> perm(cloud.size());
  for (std::size_t i = 0; i < perm.size(); ++i) perm[i] = int(i);
  Rng rng = make_rng(11);
  std::shuffle(perm.begin(), perm.end(), rng);
  PointCloud moved;
  for (int i : perm) moved.positions.push_back(cloud.positions[std::size_t(i)] * scale + shift);

  Context ctx;
  ctx.set_threads(2);
  const SegmentedPoints a = segment_points(ctx, cloud, {}, {});
  const SegmentedPoints b = segment_points(ctx, moved, {}, {});
  ASSERT_EQ(a.segment.size(), cloud.size());
  ASSERT_EQ(b.segment.size(), cloud.size());
  EXPECT_EQ(a.primitives.size(), 6u);
  ASSERT_EQ(b.primitives.size(), a.primitives.size());
  std::size_t same = 0;
  for (std::size_t k = 0; k < perm.size(); ++k) same += b.segment[k] == a.segment[std::size_t(perm[k])];
  // The normalised copies agree to rounding, so only points on a tie between two patches may differ.
  EXPECT_GT(double(same), 0.995 * double(perm.size()));
  EXPECT_NEAR(b.spacing, scale * a.spacing, 1e-6 * b.spacing);
  for (std::size_t s = 0; s < b.primitives.size(); ++s) {
    // The RMS is measured in the copy's frame against its primitive there ...
    double sum = 0;
    int n = 0;
    for (std::size_t k = 0; k < perm.size(); ++k)
      if (b.segment[k] == int(s)) {
        const double d = signed_distance(b.primitives[s], moved.positions[k]);
        sum += d * d, ++n;
      }
    ASSERT_GT(n, 0);
    EXPECT_NEAR(std::sqrt(sum / n), b.segment_rms[s], 0.05 * b.segment_rms[s]) << "segment " << s;
    // ... and is the box's noise, scaled (σ = 0.003, a plane's points within ~1.2σ RMS).
    EXPECT_LT(b.segment_rms[s], 1.5 * 0.003 * scale) << "segment " << s;
    EXPECT_EQ(b.primitives[s].type, PrimitiveType::plane);
  }
}
