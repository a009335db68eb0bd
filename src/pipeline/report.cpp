// SPDX-License-Identifier: GPL-3.0-or-later
#include "pipeline/report.hpp"

#include <fmt/format.h>

#include <array>

namespace primrecon {

nlohmann::json primitives_json(const std::vector<Primitive>& primitives, const std::vector<int>& points,
                               const std::vector<double>& rms) {
  nlohmann::json list = nlohmann::json::array();
  for (std::size_t i = 0; i < primitives.size(); ++i) {
    const Primitive& p = primitives[i];
    nlohmann::json e = {{"id", i},
                        {"type", to_string(p.type)},
                        {"origin", {p.origin.x(), p.origin.y(), p.origin.z()}},
                        {"axis", {p.axis.x(), p.axis.y(), p.axis.z()}},
                        {"radius", p.radius},
                        {"angle", p.angle}};
    if (i < points.size()) e["points"] = points[i];
    if (i < rms.size()) e["rms"] = rms[i];
    list.push_back(std::move(e));
  }
  return {{"primitives", list}};
}

nlohmann::json pipeline_report(const PipelineResult& r) {
  std::array<std::size_t, 4> by_type{};
  for (const Primitive& p : r.primitives) ++by_type[std::size_t(p.type)];
  std::size_t features = 0;
  if (auto it = r.points.labels.find("is_feature"); it != r.points.labels.end())
    for (int f : it->second) features += f != 0;
  return {
      {"times", {{"t1_connectivity", r.times.t1}, {"t2_primitives", r.times.t2}, {"t3_features", r.times.t3},
                 {"t4_denoise", r.times.t4}, {"t5_reconstruction", r.times.t5}, {"total", r.times.total}}},
      {"cpu_times", {{"t1_connectivity", r.cpu_times.t1}, {"t2_primitives", r.cpu_times.t2}, {"t3_features", r.cpu_times.t3},
                     {"t4_denoise", r.cpu_times.t4}, {"t5_reconstruction", r.cpu_times.t5}, {"total", r.cpu_times.total}}},
      {"peak_memory_mb_after", {{"t1_connectivity", r.peak_memory_mb.t1}, {"t2_primitives", r.peak_memory_mb.t2},
                                {"t3_features", r.peak_memory_mb.t3}, {"t4_denoise", r.peak_memory_mb.t4},
                                {"t5_reconstruction", r.peak_memory_mb.t5}}},
      {"spacing", r.spacing},
      {"counts", {{"points", r.points.size()}, {"feature_points", features}, {"mesh_vertices", r.mesh.vertices.size()},
                  {"mesh_faces", r.mesh.faces.size()}, {"feature_curve_edges", r.feature_curves.edges.size()},
                  {"primitives", r.primitives.size()}, {"planes", by_type[0]}, {"spheres", by_type[1]},
                  {"cylinders", by_type[2]}, {"cones", by_type[3]}}},
      {"warnings", r.warnings},
      {"stages", r.diagnostics},
  };
}

std::string pipeline_summary(const PipelineResult& r, const std::string& mesh_path, double peak_memory_mb) {
  const nlohmann::json j = pipeline_report(r);
  const auto& c = j["counts"];
  const auto& mesh = r.diagnostics.contains("t5") ? r.diagnostics["t5"]["mesh"] : nlohmann::json();
  std::string s;
  s += fmt::format("mesh:        {} ({} vertices, {} faces{})\n", mesh_path, r.mesh.vertices.size(), r.mesh.faces.size(),
                   mesh.is_object() ? (mesh["closed_manifold"].get<bool>() ? ", closed 2-manifold" : ", NOT closed/manifold")
                                    : "");
  if (r.diagnostics.contains("t5") && r.diagnostics["t5"].contains("validity")) {
    const auto& v = r.diagnostics["t5"]["validity"];
    const auto& rpd = r.diagnostics["t5"]["rpd"];
    s += fmt::format("validity:    {} (holes left {}, self-intersecting face pairs {}, zero-area faces {})\n",
                     v["valid"].get<bool>() ? "valid" : "NOT VALID", rpd["holes_left"].get<std::size_t>(),
                     v["self_intersecting_pairs"].get<std::size_t>(), v["zero_area_faces"].get<std::size_t>());
  }
  s += fmt::format("primitives:  {} ({} planes, {} spheres, {} cylinders, {} cones)\n", c["primitives"].get<std::size_t>(),
                   c["planes"].get<std::size_t>(), c["spheres"].get<std::size_t>(), c["cylinders"].get<std::size_t>(),
                   c["cones"].get<std::size_t>());
  s += fmt::format("features:    {} points on {} curve edges\n", c["feature_points"].get<std::size_t>(),
                   c["feature_curve_edges"].get<std::size_t>());
  // Points whose power cell is empty (next to heavier feature points, or duplicates) are in the
  // point set but not in the mesh: expected, not a defect.
  s += fmt::format("points:      {} ({} in the mesh, the others hidden by feature points)\n", r.points.size(),
                   r.mesh.vertices.size());
  s += fmt::format("time:        T1 {:.2f} s, T2 {:.2f} s, T3 {:.2f} s, T4 {:.2f} s, T5 {:.2f} s, total {:.2f} s\n",
                   r.times.t1, r.times.t2, r.times.t3, r.times.t4, r.times.t5, r.times.total);
  s += fmt::format("memory:      {:.0f} MB peak\n", peak_memory_mb);
  for (const std::string& w : r.warnings) s += fmt::format("warning:     {}\n", w);
  return s;
}

}  // namespace primrecon
