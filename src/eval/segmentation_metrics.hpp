// Segmentation against the ground-truth patches: Hungarian-matched mIoU, primitive-type
// accuracy, primitive parameter errors, residual and P-coverage (SPFN/ParSeNet convention).
// Formulas: docs/metrics.md.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/params.hpp"
#include "core/types.hpp"
#include "primitives/primitive.hpp"

#include <map>
#include <vector>

namespace primrecon {

struct SegmentationParams {
  double coverage_eps = 0.01;  // P-coverage distance, × the GT bbox longest side (default 0.01)

  void visit(ParamVisitor& v) {
    v.field("coverage_eps", coverage_eps, "P-coverage distance, fraction of the GT bbox longest side (default 0.01)");
  }
};

struct SegmentMatch {
  int gt = -1;         // GT patch id
  int predicted = -1;  // matched predicted segment id, -1 if unmatched
  double iou = 0.0;
  std::size_t gt_points = 0;
};

// Parameter errors of one matched pair of the same type; NaN where a field does not apply.
struct PrimitiveError {
  int gt = -1, predicted = -1;
  PrimitiveType type = PrimitiveType::plane;
  double axis_angle_deg = 0.0;     // unsigned angle between axes / normals, degrees
  double radius_rel = 0.0;         // |r' - r| / r (sphere, cylinder)
  double angle_error_deg = 0.0;    // |half-angle' - half-angle|, degrees (cone)
  double center_distance = 0.0;    // sphere centre / cone apex distance; plane offset; cylinder axis-line distance
};

struct PrimitiveErrorSummary {
  std::size_t pairs = 0;
  double axis_angle_deg = 0.0, radius_rel = 0.0, angle_error_deg = 0.0, center_distance = 0.0;  // means
};

struct SegmentationMetrics {
  std::size_t points = 0;              // output points evaluated (GT patch >= 0)
  std::size_t unassigned = 0;          // of those, with segment -1
  std::size_t gt_segments = 0, predicted_segments = 0;
  // Point counts differed: GT labels taken by the output's "source_index" label when present and
  // valid (synth's subset copies; -1 for created points), else from the nearest GT point.
  bool labels_transferred = false;
  std::size_t created_points = 0;      // source_index -1 (e.g. feature points): not evaluated
  double miou = 0.0;
  std::vector<SegmentMatch> matches;   // one per GT segment, by GT id
  bool has_types = false;              // predicted types known (primitives or "primitive_type")
  double type_accuracy = 0.0;          // over all evaluated points
  double type_accuracy_analytic = 0.0; // over points whose GT type is plane/sphere/cylinder/cone
  bool has_primitives = false;         // predicted primitives given
  std::size_t type_mismatches = 0;     // matched pairs, both with primitives, of different types
  std::vector<PrimitiveError> parameter_errors;
  std::map<PrimitiveType, PrimitiveErrorSummary> parameter_summary;
  double residual = 0.0;               // mean |distance| of output points to their segment's primitive
  double coverage = 0.0;               // fraction of GT points within coverage_eps of some predicted primitive
};

struct SegmentationInput {
  const PointCloud* output = nullptr;  // needs label "segment"; "primitive_type", "source_index" optional
  const PointCloud* gt = nullptr;                             // needs label "patch"; "surface_type" optional
  const std::map<int, Primitive>* predicted_primitives = nullptr;  // by segment id, optional
  const std::map<int, Primitive>* gt_primitives = nullptr;         // by patch id, optional
};

// Throws InputError for missing labels or empty clouds.
SegmentationMetrics segmentation_metrics(Context& ctx, const SegmentationInput& in, const SegmentationParams& params = {});

}  // namespace primrecon
