// SPDX-License-Identifier: GPL-3.0-or-later
#include "eval/eval_json.hpp"

#include <cmath>

namespace primrecon {

namespace {
nlohmann::json num(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); }
}  // namespace

nlohmann::json to_json(const FScore& s) {
  return {{"tau", num(s.tau)}, {"precision", num(s.precision)}, {"recall", num(s.recall)}, {"f1", num(s.f1)}};
}

nlohmann::json to_json(const MeshMetrics& m) {
  return {{"samples", m.samples},
          {"cd_l1", num(m.cd_l1)},
          {"cd_l2", num(m.cd_l2)},
          {"cd_out_to_gt", num(m.cd_out_to_gt)},
          {"cd_gt_to_out", num(m.cd_gt_to_out)},
          {"hausdorff", num(m.hausdorff)},
          {"hausdorff_out_to_gt", num(m.hausdorff_out_to_gt)},
          {"hausdorff_gt_to_out", num(m.hausdorff_gt_to_out)},
          {"f1_small", to_json(m.f1_small)},
          {"f1", to_json(m.f1)},
          {"nc", num(m.nc)},
          {"nc_out_to_gt", num(m.nc_out_to_gt)},
          {"nc_gt_to_out", num(m.nc_gt_to_out)},
          {"edge_samples_out", m.edge_samples_out},
          {"edge_samples_gt", m.edge_samples_gt},
          {"ecd", num(m.ecd)},
          {"ef1", to_json(m.ef1)}};
}

nlohmann::json to_json(const MeshValidity& v) {
  const MeshTopology& t = v.topology;
  nlohmann::json pairs = nlohmann::json::array();
  for (const auto& [a, b] : v.self_intersections.examples) pairs.push_back({a, b});
  return {{"vertices", v.vertices},
          {"faces", v.faces},
          {"edges", t.edges},
          {"boundary_edges", t.boundary_edges},
          {"non_manifold_edges", t.non_manifold_edges},
          {"non_manifold_vertices", t.non_manifold_vertices},
          {"inconsistent_orientation_edges", t.inconsistent_edges},
          {"degenerate_faces_repeated_index", t.degenerate_faces},
          {"degenerate_faces_zero_area", v.zero_area_faces},
          {"duplicate_faces", t.duplicate_faces},
          {"isolated_vertices", t.isolated_vertices},
          {"components", t.components},
          {"self_intersecting_pairs", v.self_intersections.pairs},
          {"self_intersection_examples", pairs},
          {"signed_volume", num(v.signed_volume)},
          {"closed_manifold", v.closed_manifold},
          {"valid", v.valid}};
}

nlohmann::json to_json(const PointCloudMetrics& m) {
  return {{"points", m.points},
          {"ocd", num(m.ocd)},
          {"ocd_sq", num(m.ocd_sq)},
          {"hausdorff", num(m.hausdorff)},
          {"hausdorff_points_to_gt", num(m.hausdorff_points_to_gt)},
          {"hausdorff_gt_to_points", num(m.hausdorff_gt_to_points)},
          {"tau", num(m.tau)},
          {"precision", num(m.precision)}};
}

nlohmann::json to_json(const FeatureMetrics& m) {
  return {{"points", m.points},
          {"gt_points", m.gt_points},
          {"ocd", num(m.ocd)},
          {"ocd_sq", num(m.ocd_sq)},
          {"cd_l1", num(m.cd_l1)},
          {"cd_l2", num(m.cd_l2)},
          {"cd_out_to_gt", num(m.cd_out_to_gt)},
          {"cd_gt_to_out", num(m.cd_gt_to_out)},
          {"f1", to_json(m.f1)}};
}

nlohmann::json to_json(const SegmentationMetrics& m) {
  nlohmann::json j = {{"points", m.points},
                      {"unassigned", m.unassigned},
                      {"gt_segments", m.gt_segments},
                      {"predicted_segments", m.predicted_segments},
                      {"labels_transferred", m.labels_transferred},
                      {"created_points_skipped", m.created_points},
                      {"miou", num(m.miou)}};
  nlohmann::json matches = nlohmann::json::array();
  for (const SegmentMatch& s : m.matches)
    matches.push_back({{"gt", s.gt}, {"predicted", s.predicted}, {"iou", num(s.iou)}, {"gt_points", s.gt_points}});
  j["matches"] = matches;
  j["type_accuracy"] = m.has_types ? num(m.type_accuracy) : nlohmann::json(nullptr);
  j["type_accuracy_analytic"] = m.has_types ? num(m.type_accuracy_analytic) : nlohmann::json(nullptr);
  if (m.has_primitives) {
    j["residual"] = num(m.residual);
    j["coverage"] = num(m.coverage);
    j["type_mismatches"] = m.type_mismatches;
    nlohmann::json summary = nlohmann::json::object();
    for (const auto& [t, s] : m.parameter_summary)
      summary[to_string(t)] = {{"pairs", s.pairs},
                               {"axis_angle_deg", num(s.axis_angle_deg)},
                               {"radius_rel", num(s.radius_rel)},
                               {"angle_error_deg", num(s.angle_error_deg)},
                               {"center_distance", num(s.center_distance)}};
    j["parameter_errors"] = summary;
    nlohmann::json pairs = nlohmann::json::array();
    for (const PrimitiveError& e : m.parameter_errors)
      pairs.push_back({{"gt", e.gt},
                       {"predicted", e.predicted},
                       {"type", to_string(e.type)},
                       {"axis_angle_deg", num(e.axis_angle_deg)},
                       {"radius_rel", num(e.radius_rel)},
                       {"angle_error_deg", num(e.angle_error_deg)},
                       {"center_distance", num(e.center_distance)}});
    j["parameter_error_pairs"] = pairs;
  } else {
    j["residual"] = nullptr;
    j["coverage"] = nullptr;
  }
  return j;
}

}  // namespace primrecon
