// Mesh vs ground-truth mesh (paper Table 3, NDC/NMC convention): Chamfer, Hausdorff, F1,
// normal consistency, and sharp-edge Chamfer / F1. Formulas: docs/metrics.md.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/params.hpp"
#include "core/types.hpp"

namespace primrecon {

struct MeshMetricsParams {
  int samples = 100000;        // area-uniform samples on each mesh (default 100000)
  int edge_samples = 10000;    // samples along the sharp edges of each mesh (default 10000)
  double sharp_angle = 30.0;   // dihedral angle above which a mesh edge is sharp, degrees (default 30)
  double tau_small = 0.003;    // first F1 threshold, × the GT bbox longest side (default 0.003)
  double tau = 0.005;          // second F1 threshold, × the GT bbox longest side (default 0.005)
  double edge_tau = 0.005;     // EF1 threshold, × the GT bbox longest side (default 0.005)

  void visit(ParamVisitor& v) {
    v.field("samples", samples, "Area-uniform samples on each mesh (default 100000)");
    v.field("edge_samples", edge_samples, "Samples along the sharp edges of each mesh (default 10000)");
    v.field("sharp_angle", sharp_angle, "Dihedral angle above which a mesh edge is sharp, degrees (default 30)");
    v.field("tau_small", tau_small, "First F1 threshold, fraction of the GT bbox longest side (default 0.003)");
    v.field("tau", tau, "Second F1 threshold, fraction of the GT bbox longest side (default 0.005)");
    v.field("edge_tau", edge_tau, "Edge F1 threshold, fraction of the GT bbox longest side (default 0.005)");
  }
};

// Precision / recall / F1 at one threshold.
struct FScore {
  double tau = 0.0;  // absolute threshold used
  double precision = 0.0, recall = 0.0, f1 = 0.0;
};
FScore f_score(double tau, const std::vector<double>& output_to_gt, const std::vector<double>& gt_to_output);

struct MeshMetrics {
  // Distances in the GT's units. "out→gt": output samples to the GT surface.
  double cd_out_to_gt = 0.0;   // mean distance, output samples → GT surface
  double cd_gt_to_out = 0.0;   // mean distance, GT samples → output surface
  double cd_l1 = 0.0;          // (cd_out_to_gt + cd_gt_to_out) / 2
  double cd_l2 = 0.0;          // mean squared out→gt + mean squared gt→out
  double hausdorff_out_to_gt = 0.0, hausdorff_gt_to_out = 0.0, hausdorff = 0.0;
  FScore f1_small, f1;         // at tau_small and tau
  double nc_out_to_gt = 0.0, nc_gt_to_out = 0.0, nc = 0.0;  // mean |n·n'|
  // Sharp edges: samples of each mesh's sharp edges against the other's sharp-edge polylines
  // (exact). With no sharp edge on either mesh: ecd = 0, ef1 = 1; on only one: ecd = +inf, ef1 = 0.
  std::size_t edge_samples_out = 0, edge_samples_gt = 0;
  double ecd = 0.0;            // (mean out→gt + mean gt→out) / 2
  FScore ef1;
  std::size_t samples = 0;
};

// Throws InputError for a mesh of zero area or with out-of-range indices; UsageError for bad params.
MeshMetrics compare_meshes(Context& ctx, const TriangleMesh& output, const TriangleMesh& gt,
                           const MeshMetricsParams& params = {});

}  // namespace primrecon
