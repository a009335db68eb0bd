// `primrecon eval OUTPUT --gt DIR`: the paper's metrics for a mesh or point cloud against a
// ground-truth folder written by `primrecon synth` (layout: docs/ground-truth.md; metrics:
// docs/metrics.md).
// SPDX-License-Identifier: GPL-3.0-or-later
#include "cli.hpp"
#include "commands.hpp"

#include "core/errors.hpp"
#include "eval/eval_json.hpp"
#include "eval/primitives_json.hpp"
#include "io/io.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>

namespace primrecon::cli {

namespace {

struct EvalOptions {
  std::string output, gt_dir, features, primitives;
  bool json = false;
  MeshMetricsParams mesh;
  PointMetricsParams points;
  SegmentationParams segmentation;
  std::shared_ptr<ParamGroup> mesh_group, points_group, segmentation_group;
  CLI::Option* samples_option = nullptr;
  CLI::Option* point_samples_option = nullptr;
};

// A file of the GT folder, or an InputError saying which metric needs it.
std::string gt_file(const std::string& dir, const char* name, const char* needed_for) {
  const std::filesystem::path p = std::filesystem::path(dir) / name;
  if (!std::filesystem::is_regular_file(p))
    throw InputError(fmt::format("ground-truth folder {} has no {} (needed for {}); write the folder with "
                                 "`primrecon synth`", dir, name, needed_for));
  return p.string();
}

std::vector<Vec3> feature_points(const PointCloud& c) {
  const auto it = c.labels.find("is_feature");
  if (it == c.labels.end()) return c.positions;
  std::vector<Vec3> out;
  for (std::size_t i = 0; i < c.size(); ++i)
    if (it->second[i] != 0) out.push_back(c.positions[i]);
  return out;
}

// Table rows: name, value, note.
class Table {
 public:
  void section(const std::string& title) { rows_.push_back({"", title, ""}); }
  void row(const std::string& name, const nlohmann::json& v, const std::string& note = "") {
    std::string s;
    if (v.is_null()) s = "n/a";
    else if (v.is_boolean()) s = v.get<bool>() ? "yes" : "no";
    else if (v.is_number_float()) s = fmt::format("{:.6g}", v.get<double>());
    else if (v.is_number()) s = v.dump();
    else s = v.is_string() ? v.get<std::string>() : v.dump();
    rows_.push_back({name, s, note});
  }
  void print() const {
    std::size_t w0 = 0, w1 = 0;
    for (const auto& r : rows_)
      if (!r[0].empty()) {
        w0 = std::max(w0, r[0].size());
        w1 = std::max(w1, r[1].size());
      }
    for (const auto& r : rows_) {
      if (r[0].empty()) std::printf("\n%s\n", r[1].c_str());
      else std::printf("  %-*s  %*s  %s\n", int(w0), r[0].c_str(), int(w1), r[1].c_str(), r[2].c_str());
    }
  }

 private:
  std::vector<std::array<std::string, 3>> rows_;
};

void mesh_table(Table& t, const nlohmann::json& m, const nlohmann::json& v) {
  t.section("mesh vs ground-truth mesh (distances in GT units; GT longest side = 1 after synth)");
  t.row("samples per mesh", m["samples"]);
  t.row("CD_L1", m["cd_l1"], "mean of the two mean distances");
  t.row("CD_L2", m["cd_l2"], "sum of the two mean squared distances");
  t.row("CD output->GT", m["cd_out_to_gt"], "accuracy");
  t.row("CD GT->output", m["cd_gt_to_out"], "completeness");
  t.row("Hausdorff", m["hausdorff"]);
  for (const char* k : {"f1_small", "f1"}) {
    const auto& f = m[k];
    const std::string tau = fmt::format("{:.4g}", f["tau"].get<double>());
    t.row("F1@" + tau, f["f1"], fmt::format("precision {:.6g}, recall {:.6g}", f["precision"].get<double>(),
                                             f["recall"].get<double>()));
  }
  t.row("NC", m["nc"], "mean |n.n'| over both directions");
  t.row("sharp-edge samples out/GT", fmt::format("{}/{}", m["edge_samples_out"].get<std::size_t>(),
                                                 m["edge_samples_gt"].get<std::size_t>()));
  t.row("ECD", m["ecd"], "edge Chamfer; n/a when only one mesh has sharp edges");
  t.row("EF1@" + fmt::format("{:.4g}", m["ef1"]["tau"].get<double>()), m["ef1"]["f1"]);
  t.section("output mesh validity");
  for (const char* k : {"vertices", "faces", "boundary_edges", "non_manifold_edges", "non_manifold_vertices",
                        "inconsistent_orientation_edges", "degenerate_faces_repeated_index", "degenerate_faces_zero_area",
                        "duplicate_faces", "isolated_vertices", "components", "self_intersecting_pairs", "signed_volume",
                        "closed_manifold", "valid"})
    t.row(k, v[k]);
}

void points_table(Table& t, const nlohmann::json& p) {
  t.section("point cloud vs true surface (paper Table 1)");
  t.row("points", p["points"]);
  t.row("OCD", p["ocd"], "mean distance to the true surface");
  t.row("OCD squared", p["ocd_sq"], "mean squared distance");
  t.row("HD", p["hausdorff"], "symmetric Hausdorff (points <-> GT surface samples)");
  t.row("HD points->GT", p["hausdorff_points_to_gt"]);
  t.row("HD GT->points", p["hausdorff_gt_to_points"]);
  t.row(fmt::format("precision@{:.4g}", p["tau"].get<double>()), p["precision"]);
}

void features_table(Table& t, const nlohmann::json& f) {
  t.section("feature points vs true sharp edges (paper Table 2)");
  t.row("feature points / GT samples", fmt::format("{}/{}", f["points"].get<std::size_t>(), f["gt_points"].get<std::size_t>()));
  t.row("OCD", f["ocd"], "mean distance to the sharp-edge polylines");
  t.row("OCD squared", f["ocd_sq"]);
  t.row("CD_L1", f["cd_l1"], "vs sharp_points.ply");
  t.row("CD_L2", f["cd_l2"]);
  t.row(fmt::format("F1@{:.4g}", f["f1"]["tau"].get<double>()), f["f1"]["f1"]);
}

void segmentation_table(Table& t, const nlohmann::json& s) {
  t.section("segmentation vs GT patches");
  t.row("points evaluated", s["points"], s["labels_transferred"].get<bool>() ? "GT labels of the nearest GT point" : "");
  t.row("unassigned", s["unassigned"]);
  t.row("segments GT/predicted", fmt::format("{}/{}", s["gt_segments"].get<std::size_t>(), s["predicted_segments"].get<std::size_t>()));
  t.row("mIoU", s["miou"], "Hungarian matching");
  t.row("type accuracy", s["type_accuracy"]);
  t.row("type accuracy (analytic GT)", s["type_accuracy_analytic"]);
  t.row("residual", s["residual"], "mean distance to the predicted primitive");
  t.row("P-coverage", s["coverage"]);
  if (s.contains("parameter_errors"))
    for (const auto& [type, e] : s["parameter_errors"].items()) {
      t.row(type + " pairs", e["pairs"]);
      if (!e["axis_angle_deg"].is_null()) t.row(type + " axis angle (deg)", e["axis_angle_deg"]);
      if (!e["radius_rel"].is_null()) t.row(type + " radius rel. error", e["radius_rel"]);
      if (!e["angle_error_deg"].is_null()) t.row(type + " half-angle error (deg)", e["angle_error_deg"]);
      t.row(type + " centre/axis distance", e["center_distance"]);
    }
}

void run_eval(EvalOptions& o) {
  const nlohmann::json config = load_config({"eval", "eval_points", "eval_segmentation"});
  o.mesh_group->apply(config);
  o.points_group->apply(config);
  o.segmentation_group->apply(config);
  if (o.samples_option->count() > 0 && o.point_samples_option->count() == 0) o.points.samples = o.mesh.samples;
  if (!std::filesystem::is_directory(o.gt_dir))
    throw UsageError(fmt::format("--gt {}: not a directory (expected a folder written by `primrecon synth`)", o.gt_dir));
  Context ctx;
  configure_context(ctx);

  const TriangleMesh output = io::read_mesh(o.output);
  const bool is_mesh = !output.faces.empty();
  const TriangleMesh gt_mesh = io::read_mesh(gt_file(o.gt_dir, "mesh.ply", is_mesh ? "mesh metrics" : "point metrics"));
  if (gt_mesh.faces.empty()) throw InputError(fmt::format("{}/mesh.ply has no faces", o.gt_dir));

  // Every distance assumes both are in the GT's (normalised) frame; a file written in the input's
  // original frame would score nonsense without an error.
  const Box3 out_box = bounding_box(output.vertices), gt_box = bounding_box(gt_mesh.vertices);
  const double ratio = out_box.diagonal() / gt_box.diagonal();
  if (ratio < 0.5 || ratio > 2.0 || (out_box.center() - gt_box.center()).norm() > 0.25 * gt_box.diagonal())
    ctx.warn("{} does not overlap the ground truth's frame (bbox diagonal {:.4g} vs {:.4g}, centres {:.4g} apart); "
             "metrics are computed in the GT's normalised frame (part.json \"normalization\")",
             o.output, out_box.diagonal(), gt_box.diagonal(), (out_box.center() - gt_box.center()).norm());

  nlohmann::json j;
  j["output"] = o.output;
  j["gt"] = o.gt_dir;
  j["kind"] = is_mesh ? "mesh" : "points";
  j["seed"] = ctx.seed;
  j["params"] = {{"eval", o.mesh_group->to_json()}, {"eval_points", o.points_group->to_json()},
                 {"eval_segmentation", o.segmentation_group->to_json()}};
  Table table;
  const PointCloud cloud = io::to_point_cloud(output);
  if (is_mesh) {
    j["mesh"] = to_json(compare_meshes(ctx, output, gt_mesh, o.mesh));
    j["validity"] = to_json(mesh_validity(ctx, output));
    mesh_table(table, j["mesh"], j["validity"]);
  } else {
    j["points"] = to_json(point_cloud_metrics(ctx, cloud.positions, gt_mesh, o.points));
    points_table(table, j["points"]);
  }

  std::optional<PointCloud> feature_file;
  if (!o.features.empty()) feature_file = io::read_point_cloud(o.features);
  else if (!is_mesh && cloud.labels.count("is_feature")) feature_file = cloud;
  if (feature_file) {
    const CurveNetwork edges = io::read_curves(gt_file(o.gt_dir, "sharp_edges.ply", "feature metrics"));
    const PointCloud gt_sharp = io::read_point_cloud(gt_file(o.gt_dir, "sharp_points.ply", "feature metrics"));
    if (edges.edges.empty() || gt_sharp.empty()) {
      // A part without sharp edges (a sphere, a smooth free-form) has nothing to compare with.
      ctx.warn("feature metrics skipped: the ground truth has no sharp edges");
      j["features"] = nullptr;
    } else {
      const double unit = bounding_box(gt_mesh.vertices).longest_side();
      j["features"] = to_json(feature_metrics(ctx, feature_points(*feature_file), edges, gt_sharp.positions, unit, o.points));
      features_table(table, j["features"]);
    }
  }

  if (!is_mesh && cloud.labels.count("segment")) {
    const PointCloud gt_points = io::read_point_cloud(gt_file(o.gt_dir, "points.ply", "segmentation metrics"));
    std::optional<std::map<int, Primitive>> predicted, gt_prims;
    if (!o.primitives.empty()) predicted = read_primitives_json(o.primitives);
    const std::filesystem::path gp = std::filesystem::path(o.gt_dir) / "primitives.json";
    if (predicted) gt_prims = read_primitives_json(gt_file(o.gt_dir, "primitives.json", "primitive parameter errors"));
    else if (std::filesystem::is_regular_file(gp)) gt_prims = read_primitives_json(gp.string());
    SegmentationInput in{&cloud, &gt_points, predicted ? &*predicted : nullptr, gt_prims ? &*gt_prims : nullptr};
    j["segmentation"] = to_json(segmentation_metrics(ctx, in, o.segmentation));
    segmentation_table(table, j["segmentation"]);
  } else if (!o.primitives.empty()) {
    ctx.warn("--primitives ignored: {} has no per-point \"segment\" label to match primitives with", o.output);
  }

  if (o.json) {
    std::printf("%s\n", j.dump(2).c_str());
    return;
  }
  std::printf("%s vs %s (%s, seed %llu)\n", o.output.c_str(), o.gt_dir.c_str(), is_mesh ? "mesh" : "point cloud",
              static_cast<unsigned long long>(ctx.seed));
  table.print();
}

}  // namespace

void register_eval(CLI::App& app) {
  auto o = std::make_shared<EvalOptions>();
  CLI::App* cmd = app.add_subcommand(
      "eval", "Compare a mesh or point cloud with a ground-truth folder (primrecon synth): Chamfer, Hausdorff, F1, "
              "normal consistency, sharp edges and validity for meshes; OCD/HD/precision, feature and segmentation "
              "metrics for point clouds (docs/metrics.md)");
  cmd->add_option("OUTPUT", o->output, "Mesh or point cloud to evaluate (" + io::supported_extensions() +
                                           "); a PLY int property \"segment\" enables segmentation metrics, "
                                           "\"is_feature\" feature metrics")->required();
  cmd->add_option("--gt", o->gt_dir, "Ground-truth folder (mesh.ply, points.ply, primitives.json, sharp_edges.ply, "
                                     "sharp_points.ply)")->required();
  cmd->add_flag("--json", o->json, "Print JSON instead of a table");
  cmd->add_option("--features", o->features, "Feature points to compare with the true sharp edges (all points, or "
                                             "those with is_feature != 0)")->check(CLI::ExistingFile);
  cmd->add_option("--primitives", o->primitives, "Predicted primitives.json (ids = segment labels) for parameter "
                                                 "errors, residual and P-coverage")->check(CLI::ExistingFile);
  o->mesh_group = std::make_shared<ParamGroup>(cmd, "eval", o->mesh);
  o->points_group = std::make_shared<ParamGroup>(cmd, "eval_points", o->points, "point");
  o->segmentation_group = std::make_shared<ParamGroup>(cmd, "eval_segmentation", o->segmentation);
  o->samples_option = cmd->get_option("--samples");
  o->point_samples_option = cmd->get_option("--point-samples");
  cmd->callback([o] { exit_status() = run_guarded([&] { run_eval(*o); }); });
}

}  // namespace primrecon::cli
