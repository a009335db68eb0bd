// SPDX-License-Identifier: GPL-3.0-or-later
#include "eval/point_metrics.hpp"

#include "core/errors.hpp"
#include "core/parallel.hpp"
#include "eval/sampling.hpp"
#include "eval/surface_distance.hpp"
#include "spatial/kdtree.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace primrecon {

namespace {

std::vector<double> nn_distances(Context& ctx, const KdTree& tree, const std::vector<Vec3>& q) {
  std::vector<double> d(q.size());
  parallel_for(ctx, q.size(), [&](std::size_t i) {
    double sq = 0.0;
    tree.nearest(q[i], &sq);
    d[i] = std::sqrt(sq);
  });
  return d;
}

double mean(const std::vector<double>& v, bool squared) {
  double s = 0.0;
  for (double x : v) s += squared ? x * x : x;
  return v.empty() ? 0.0 : s / double(v.size());
}

void check_finite(const std::vector<Vec3>& p, const char* what) {
  for (const Vec3& x : p)
    if (!x.allFinite()) throw InputError(fmt::format("{}: a point has NaN or infinite coordinates", what));
}

std::vector<double> distances(const std::vector<ClosestPoint>& c) {
  std::vector<double> d(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) d[i] = c[i].distance;
  return d;
}

}  // namespace

PointCloudMetrics point_cloud_metrics(Context& ctx, const std::vector<Vec3>& points, const TriangleMesh& gt,
                                      const PointMetricsParams& params) {
  if (params.samples < 1) throw UsageError(fmt::format("point metrics: samples must be >= 1 (got {})", params.samples));
  if (!(params.tau > 0.0)) throw UsageError("point metrics: tau must be > 0");
  if (points.empty()) throw InputError("point metrics: the output point cloud is empty");
  check_finite(points, "output point cloud");
  if (gt.faces.empty()) throw InputError("point metrics: the ground-truth mesh has no faces");

  ctx.report("eval: point distances", 0.0);
  const SurfaceDistance surface(gt);
  const std::vector<double> d = distances(surface.closest_all(ctx, points));
  ctx.report("eval: point distances", 0.5);
  const SurfaceSamples samples = sample_surface(ctx, gt, std::size_t(params.samples), 5);
  const KdTree tree(points);
  const std::vector<double> back = nn_distances(ctx, tree, samples.positions);
  ctx.report("eval: point distances", 1.0);

  PointCloudMetrics m;
  m.points = points.size();
  m.ocd = mean(d, false);
  m.ocd_sq = mean(d, true);
  m.hausdorff_points_to_gt = *std::max_element(d.begin(), d.end());
  m.hausdorff_gt_to_points = *std::max_element(back.begin(), back.end());
  m.hausdorff = std::max(m.hausdorff_points_to_gt, m.hausdorff_gt_to_points);
  m.tau = params.tau * bounding_box(gt.vertices).longest_side();
  m.precision = double(std::count_if(d.begin(), d.end(), [&](double x) { return x < m.tau; })) / double(d.size());
  return m;
}

FeatureMetrics feature_metrics(Context& ctx, const std::vector<Vec3>& features, const CurveNetwork& gt_edges,
                               const std::vector<Vec3>& gt_edge_points, double gt_unit,
                               const PointMetricsParams& params) {
  if (!(params.feature_tau > 0.0)) throw UsageError("feature metrics: feature_tau must be > 0");
  if (gt_edge_points.empty()) throw InputError("feature metrics: the ground truth has no sharp-edge samples");
  check_finite(features, "output feature points");
  check_finite(gt_edge_points, "ground-truth sharp points");
  FeatureMetrics m;
  m.points = features.size();
  m.gt_points = gt_edge_points.size();
  const double tau = params.feature_tau * gt_unit;
  if (features.empty()) {
    const double inf = std::numeric_limits<double>::infinity();
    m.ocd = m.ocd_sq = m.cd_out_to_gt = m.cd_gt_to_out = m.cd_l1 = m.cd_l2 = inf;
    m.f1 = {tau, 0.0, 0.0, 0.0};
    return m;
  }
  const SegmentDistance edges(gt_edges);
  const std::vector<double> d = distances(edges.closest_all(ctx, features));
  m.ocd = mean(d, false);
  m.ocd_sq = mean(d, true);
  const KdTree tf(features), tg(gt_edge_points);
  const std::vector<double> og = nn_distances(ctx, tg, features), go = nn_distances(ctx, tf, gt_edge_points);
  m.cd_out_to_gt = mean(og, false);
  m.cd_gt_to_out = mean(go, false);
  m.cd_l1 = 0.5 * (m.cd_out_to_gt + m.cd_gt_to_out);
  m.cd_l2 = mean(og, true) + mean(go, true);
  m.f1 = f_score(tau, og, go);
  return m;
}

}  // namespace primrecon
