// SPDX-License-Identifier: GPL-3.0-or-later
#include "eval/hungarian.hpp"
#include "eval/primitives_json.hpp"
#include "eval/segmentation_metrics.hpp"

#include "core/errors.hpp"
#include "core/random.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <numbers>
#include <numeric>

namespace primrecon {
namespace {

double brute_best(const std::vector<std::vector<double>>& s) {
  const std::size_t r = s.size(), c = s[0].size();
  // Permute the larger side; the first min(r, c) entries pair with the smaller side.
  std::vector<std::size_t> perm(std::max(r, c));
  std::iota(perm.begin(), perm.end(), 0);
  double best = -1e300;
  do {
    double sum = 0;
    for (std::size_t k = 0; k < std::min(r, c); ++k) sum += r <= c ? s[k][perm[k]] : s[perm[k]][k];
    best = std::max(best, sum);
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

TEST(Hungarian, AgreesWithBruteForcePermutations) {
  Rng rng = make_rng(11, 0);
  for (std::size_t rows = 1; rows <= 6; ++rows)
    for (std::size_t cols = 1; cols <= 6; ++cols)
      for (int trial = 0; trial < 5; ++trial) {
        std::vector<std::vector<double>> s(rows, std::vector<double>(cols));
        for (auto& row : s)
          for (double& x : row) x = trial == 0 ? double(rng() % 3) : uniform01(rng) * 2 - 0.5;  // ties, negatives
        const std::vector<int> a = max_weight_assignment(s);
        ASSERT_EQ(a.size(), rows);
        std::vector<int> used(cols, 0);
        double sum = 0;
        std::size_t assigned = 0;
        for (std::size_t i = 0; i < rows; ++i) {
          if (a[i] < 0) continue;
          ASSERT_LT(std::size_t(a[i]), cols);
          ASSERT_EQ(used[std::size_t(a[i])]++, 0);
          sum += s[i][std::size_t(a[i])];
          ++assigned;
        }
        EXPECT_EQ(assigned, std::min(rows, cols));
        EXPECT_NEAR(sum, brute_best(s), 1e-9) << rows << "x" << cols << " trial " << trial;
      }
}

TEST(Hungarian, EmptyAndRagged) {
  EXPECT_TRUE(max_weight_assignment({}).empty());
  EXPECT_EQ(max_weight_assignment({{}, {}}), (std::vector<int>{-1, -1}));
  EXPECT_THROW(max_weight_assignment({{1.0, 2.0}, {1.0}}), UsageError);
}

// Three GT patches of 100, 200 and 300 points; positions on a line so label transfer is exact.
PointCloud gt_cloud() {
  PointCloud c;
  std::vector<int> patch, type;
  const int sizes[3] = {100, 200, 300}, types[3] = {0, 2, 1};
  for (int p = 0; p < 3; ++p)
    for (int i = 0; i < sizes[p]; ++i) {
      c.positions.emplace_back(double(c.positions.size()) * 0.001, 0.0, 0.0);
      patch.push_back(p);
      type.push_back(types[p]);
    }
  c.labels["patch"] = patch;
  c.labels["surface_type"] = type;
  return c;
}

TEST(Segmentation, RelabelledCopyScoresOne) {
  Context ctx;
  const PointCloud gt = gt_cloud();
  PointCloud out = gt;
  const int relabel[3] = {7, 3, 5};
  std::vector<int> seg, ptype;
  for (std::size_t i = 0; i < gt.size(); ++i) {
    seg.push_back(relabel[gt.labels.at("patch")[i]]);
    ptype.push_back(gt.labels.at("surface_type")[i]);
  }
  out.labels = {{"segment", seg}, {"primitive_type", ptype}};
  const SegmentationMetrics m = segmentation_metrics(ctx, {&out, &gt});
  EXPECT_DOUBLE_EQ(m.miou, 1.0);
  EXPECT_EQ(m.gt_segments, 3u);
  EXPECT_EQ(m.predicted_segments, 3u);
  EXPECT_EQ(m.matches[2].predicted, 5);
  EXPECT_TRUE(m.has_types);
  EXPECT_DOUBLE_EQ(m.type_accuracy, 1.0);
  EXPECT_FALSE(m.labels_transferred);
}

TEST(Segmentation, SplittingOneSegmentDropsItsIoU) {
  Context ctx;
  const PointCloud gt = gt_cloud();
  PointCloud out = gt;
  std::vector<int> seg = gt.labels.at("patch"), ptype(gt.size(), 0);
  // Patch 2 (300 points, a sphere) split into segments 2 (first 200) and 9 (last 100);
  // segment 9 is called a plane.
  for (std::size_t i = 300; i < 600; ++i) {
    seg[i] = i < 500 ? 2 : 9;
    ptype[i] = i < 500 ? 1 : 0;
  }
  for (std::size_t i = 100; i < 300; ++i) ptype[i] = 2;
  out.labels = {{"segment", seg}, {"primitive_type", ptype}};
  const SegmentationMetrics m = segmentation_metrics(ctx, {&out, &gt});
  // IoUs 1, 1 and 200/300; segment 9 stays unmatched.
  EXPECT_NEAR(m.miou, (1.0 + 1.0 + 2.0 / 3.0) / 3.0, 1e-12);
  EXPECT_EQ(m.predicted_segments, 4u);
  EXPECT_EQ(m.matches[2].predicted, 2);
  // Every point's GT segment is matched to a segment of the right type.
  EXPECT_DOUBLE_EQ(m.type_accuracy, 1.0);

  // Unassigning 50 points of patch 1 drops its IoU to 150/200.
  for (std::size_t i = 100; i < 150; ++i) out.labels["segment"][i] = -1;
  const SegmentationMetrics u = segmentation_metrics(ctx, {&out, &gt});
  EXPECT_NEAR(u.miou, (1.0 + 0.75 + 2.0 / 3.0) / 3.0, 1e-12);
  EXPECT_EQ(u.unassigned, 50u);
}

TEST(Segmentation, TypeAccuracyWithAWrongType) {
  Context ctx;
  const PointCloud gt = gt_cloud();
  PointCloud out = gt;
  std::vector<int> ptype = gt.labels.at("surface_type");
  for (std::size_t i = 100; i < 300; ++i) ptype[i] = 3;  // the cylinder called a cone
  out.labels = {{"segment", gt.labels.at("patch")}, {"primitive_type", ptype}};
  const SegmentationMetrics m = segmentation_metrics(ctx, {&out, &gt});
  EXPECT_NEAR(m.type_accuracy, 400.0 / 600.0, 1e-12);
}

TEST(Segmentation, LabelsTransferredWhenCountsDiffer) {
  Context ctx;
  const PointCloud gt = gt_cloud();
  PointCloud out;
  std::vector<int> seg;
  for (std::size_t i = 0; i < gt.size(); i += 2) {
    out.positions.push_back(gt.positions[i] + Vec3(0.0001, 0.0002, 0));
    seg.push_back(10 + gt.labels.at("patch")[i]);
  }
  out.labels["segment"] = seg;
  const SegmentationMetrics m = segmentation_metrics(ctx, {&out, &gt});
  EXPECT_TRUE(m.labels_transferred);
  EXPECT_DOUBLE_EQ(m.miou, 1.0);
  EXPECT_EQ(m.points, 300u);
  EXPECT_FALSE(m.has_types);

  // With source indices, positions do not matter: every kept point names its GT index.
  std::vector<int> source;
  for (std::size_t i = 0; i < gt.size(); i += 2) source.push_back(int(i));
  for (Vec3& p : out.positions) p = Vec3::Zero();
  out.labels["source_index"] = source;
  EXPECT_DOUBLE_EQ(segmentation_metrics(ctx, {&out, &gt}).miou, 1.0);

  // Created points (source -1, e.g. feature points) are skipped, whatever their segment.
  for (int k = 0; k < 40; ++k) {
    out.positions.push_back(Vec3::Zero());
    out.labels["segment"].push_back(10 + k % 3);
    out.labels["source_index"].push_back(-1);
  }
  const SegmentationMetrics c = segmentation_metrics(ctx, {&out, &gt});
  EXPECT_FALSE(c.labels_transferred);
  EXPECT_EQ(c.created_points, 40u);
  EXPECT_EQ(c.points, 300u);
  EXPECT_DOUBLE_EQ(c.miou, 1.0);
}

TEST(Segmentation, MissingLabelsAreInputErrors) {
  Context ctx;
  const PointCloud gt = gt_cloud();
  PointCloud out = gt;
  out.labels.clear();
  EXPECT_THROW(segmentation_metrics(ctx, {&out, &gt}), InputError);
}

// Points on a plane z = 0 (patch 0) and on a cylinder of radius 0.2 around the z axis lifted
// above it (patch 1).
struct Scene {
  PointCloud gt, out;
  std::map<int, Primitive> gt_prims, pred;
};
Scene primitive_scene() {
  Scene s;
  Rng rng = make_rng(5, 0);
  std::vector<int> patch, type;
  for (int i = 0; i < 400; ++i) {
    s.gt.positions.emplace_back(uniform01(rng), uniform01(rng), 0.0);
    patch.push_back(0);
    type.push_back(0);
  }
  for (int i = 0; i < 400; ++i) {
    const double a = 2 * std::numbers::pi * uniform01(rng);
    s.gt.positions.emplace_back(0.5 + 0.2 * std::cos(a), 0.5 + 0.2 * std::sin(a), 0.5 + 0.5 * uniform01(rng));
    patch.push_back(1);
    type.push_back(2);
  }
  s.gt.labels = {{"patch", patch}, {"surface_type", type}};
  s.out = s.gt;
  s.out.labels = {{"segment", patch}};
  Primitive plane{PrimitiveType::plane, Vec3(0, 0, 0), Vec3::UnitZ(), 0, 0};
  Primitive cyl{PrimitiveType::cylinder, Vec3(0.5, 0.5, 0), Vec3::UnitZ(), 0.2, 0};
  s.gt_prims = {{0, plane}, {1, cyl}};
  return s;
}

TEST(Segmentation, ParameterErrorsResidualAndCoverage) {
  Context ctx;
  Scene s = primitive_scene();
  const double tilt = 10.0 * std::numbers::pi / 180.0;
  Primitive plane{PrimitiveType::plane, Vec3(0, 0, 0.003), Vec3(std::sin(tilt), 0, std::cos(tilt)), 0, 0};
  Primitive cyl{PrimitiveType::cylinder, Vec3(0.52, 0.5, 7.0), Vec3::UnitZ(), 0.22, 0};
  s.pred = {{0, plane}, {1, cyl}};
  const SegmentationMetrics m = segmentation_metrics(ctx, {&s.out, &s.gt, &s.pred, &s.gt_prims});
  ASSERT_TRUE(m.has_primitives);
  ASSERT_EQ(m.parameter_errors.size(), 2u);
  const PrimitiveError& pe = m.parameter_errors[0];
  EXPECT_NEAR(pe.axis_angle_deg, 10.0, 1e-9);
  // GT centroid projected on z = 0, then its distance to the tilted plane.
  Vec3 c = Vec3::Zero();
  for (int i = 0; i < 400; ++i) c += s.gt.positions[std::size_t(i)];
  c /= 400;
  c.z() = 0;
  EXPECT_NEAR(pe.center_distance, std::abs((c - plane.origin).dot(plane.axis)), 1e-12);
  const PrimitiveError& ce = m.parameter_errors[1];
  EXPECT_NEAR(ce.axis_angle_deg, 0.0, 1e-6);
  EXPECT_NEAR(ce.radius_rel, 0.1, 1e-12);
  EXPECT_NEAR(ce.center_distance, 0.02, 1e-12);
  EXPECT_EQ(m.parameter_summary.at(PrimitiveType::cylinder).pairs, 1u);

  // Exact primitives: zero residual, full coverage.
  s.pred = s.gt_prims;
  const SegmentationMetrics exact = segmentation_metrics(ctx, {&s.out, &s.gt, &s.pred, &s.gt_prims});
  EXPECT_LT(exact.residual, 1e-12);
  EXPECT_DOUBLE_EQ(exact.coverage, 1.0);

  // Cylinder radius off by 0.005: residual is half the points at 0.005.
  s.pred[1].radius = 0.205;
  const SegmentationMetrics r = segmentation_metrics(ctx, {&s.out, &s.gt, &s.pred, &s.gt_prims});
  EXPECT_NEAR(r.residual, 0.0025, 1e-9);
  EXPECT_DOUBLE_EQ(r.coverage, 1.0);  // still within 0.01

  // Only the plane predicted: the cylinder points (z >= 0.5) are not covered.
  s.pred.erase(1);
  const SegmentationMetrics p = segmentation_metrics(ctx, {&s.out, &s.gt, &s.pred, &s.gt_prims});
  EXPECT_DOUBLE_EQ(p.coverage, 0.5);
  EXPECT_EQ(p.parameter_errors.size(), 1u);

  // A type mismatch gives no parameter error.
  s.pred[1] = Primitive{PrimitiveType::sphere, Vec3(0.5, 0.5, 0.7), Vec3::UnitZ(), 0.2, 0};
  const SegmentationMetrics t = segmentation_metrics(ctx, {&s.out, &s.gt, &s.pred, &s.gt_prims});
  EXPECT_EQ(t.type_mismatches, 1u);
  EXPECT_NEAR(t.type_accuracy, 0.5, 1e-12);
}

TEST(PrimitivesJson, ParsesAndRejects) {
  const auto j = nlohmann::json::parse(R"({"primitives": [
    {"id": 3, "type": "cylinder", "origin": [0, 0, 0], "axis": [0, 0, 2], "radius": 0.5, "points": 10},
    {"id": 4, "type": "torus", "origin": [0, 0, 0]},
    {"id": 5, "type": "cone", "origin": [0, 0, 1], "axis": [1, 0, 0], "angle": 0.5}]})");
  const auto p = parse_primitives_json(j, "test");
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p.at(3).type, PrimitiveType::cylinder);
  EXPECT_NEAR(p.at(3).axis.z(), 1.0, 1e-15);
  EXPECT_NEAR(p.at(5).angle, 0.5, 1e-15);
  EXPECT_THROW(parse_primitives_json(nlohmann::json::parse(R"({"primitives": [{"id": 1, "type": "sphere", "origin": [0,0,0], "radius": -1}]})"), "t"), InputError);
  EXPECT_THROW(parse_primitives_json(nlohmann::json::parse(R"({"primitives": [{"id": 1, "type": "blob"}]})"), "t"), InputError);
  EXPECT_THROW(parse_primitives_json(nlohmann::json::parse(R"([1, 2])"), "t"), InputError);
  EXPECT_THROW(read_primitives_json("/nonexistent/primitives.json"), InputError);
}

}  // namespace
}  // namespace primrecon
