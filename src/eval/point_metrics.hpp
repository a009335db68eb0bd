// Point clouds against the true surface (paper Table 1) and feature points against the true
// sharp edges (paper Table 2). Formulas: docs/metrics.md.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/params.hpp"
#include "core/types.hpp"
#include "eval/mesh_metrics.hpp"

#include <vector>

namespace primrecon {

struct PointMetricsParams {
  int samples = 100000;          // area-uniform GT surface samples for the surface→points half of HD (default 100000)
  double tau = 0.005;            // precision threshold, × the GT bbox longest side (default 0.005)
  double feature_tau = 0.005;    // feature F1 threshold, × the GT bbox longest side (default 0.005)

  void visit(ParamVisitor& v) {
    v.field("samples", samples, "GT surface samples for the surface-to-points half of HD (default 100000)");
    v.field("tau", tau, "Point precision threshold, fraction of the GT bbox longest side (default 0.005)");
    v.field("feature_tau", feature_tau, "Feature F1 threshold, fraction of the GT bbox longest side (default 0.005)");
  }
};

struct PointCloudMetrics {
  std::size_t points = 0;
  double ocd = 0.0;                  // mean distance of the points to the true surface
  double ocd_sq = 0.0;               // mean squared distance (the scale the paper's Table 1 seems to use)
  double hausdorff_points_to_gt = 0.0;   // max distance of a point to the true surface
  double hausdorff_gt_to_points = 0.0;   // max over GT surface samples of the distance to the nearest point
  double hausdorff = 0.0;            // max of the two
  double tau = 0.0;                  // absolute precision threshold
  double precision = 0.0;            // fraction of the points within tau of the true surface
};

// Throws InputError for an empty cloud or an unusable GT mesh.
PointCloudMetrics point_cloud_metrics(Context& ctx, const std::vector<Vec3>& points, const TriangleMesh& gt,
                                      const PointMetricsParams& params = {});

struct FeatureMetrics {
  std::size_t points = 0, gt_points = 0;
  double ocd = 0.0;          // mean distance of the feature points to the true sharp-edge polylines
  double ocd_sq = 0.0;       // mean squared distance to the polylines
  double cd_out_to_gt = 0.0, cd_gt_to_out = 0.0;  // mean NN distances between the two point sets
  double cd_l1 = 0.0;        // (cd_out_to_gt + cd_gt_to_out) / 2
  double cd_l2 = 0.0;        // sum of the two mean squared NN distances
  FScore f1;                 // at feature_tau, NN distances between the point sets
};

// `gt_unit` scales feature_tau (the GT bbox longest side). With no output feature point the
// distances are +inf and F1 = 0. Throws InputError for empty GT edges or edge samples.
FeatureMetrics feature_metrics(Context& ctx, const std::vector<Vec3>& features, const CurveNetwork& gt_edges,
                               const std::vector<Vec3>& gt_edge_points, double gt_unit,
                               const PointMetricsParams& params = {});

}  // namespace primrecon
