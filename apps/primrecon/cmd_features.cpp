// `primrecon features IN -o OUT`: stage 3 on a segmented point set (stage 2's output: PLY with an
// int vertex property "segment" and its primitives.json). Writes the points plus the new feature
// points (is_feature = 1) and the feature curves (PLY edges or OBJ lines).
// SPDX-License-Identifier: GPL-3.0-or-later
#include "cli.hpp"
#include "cmd_features.hpp"
#include "commands.hpp"

#include "core/errors.hpp"
#include "eval/primitives_json.hpp"
#include "features/features.hpp"
#include "io/io.hpp"
#include "pipeline/segment_points.hpp"
#include "spatial/kdtree.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

namespace primrecon::cli {

std::vector<std::shared_ptr<ParamGroup>> add_earlier_stage_flags(CLI::App* cmd, EarlierStages& p) {
  return {std::make_shared<ParamGroup>(cmd, "normals", p.stage1.normals, "normals"),
          std::make_shared<ParamGroup>(cmd, "poisson", p.stage1.poisson, "poisson"),
          std::make_shared<ParamGroup>(cmd, "rvd", p.stage1.rvd, "rvd"),
          std::make_shared<ParamGroup>(cmd, "segment", p.stage2, "segment")};
}

namespace {

// Raw points: stages 1 and 2 as `primrecon reconstruct` runs them.
SegmentedInput segment_raw(Context& ctx, const std::string& in, PointCloud cloud, const EarlierStages& earlier) {
  if (cloud.size() < 10)
    throw InputError(in + ": " + std::to_string(cloud.size()) + " points; stages 1-2 (run because it has no int "
                     "vertex property 'segment') need at least 10");
  ctx.info("{}: no segmentation; running stages 1 (point graph) and 2 (primitives) on its {} points", in, cloud.size());
  SegmentedPoints sp;
  try {
    sp = segment_points(ctx, cloud, earlier.stage1, earlier.stage2);
  } catch (const InputError& e) {
    throw InputError(in + ": " + e.what());
  }
  std::size_t unassigned = 0;
  for (int v : sp.segment) unassigned += v < 0;
  ctx.info("stages 1-2: {} primitives, {} of {} points unassigned, {} in no graph face ({:.2f} s + {:.2f} s)",
           sp.primitives.size(), unassigned, cloud.size(), sp.hidden_points, sp.seconds_t1, sp.seconds_t2);
  SegmentedInput s;
  s.cloud = std::move(cloud);
  s.cloud.normals = std::move(sp.normals);
  s.cloud.labels["segment"] = std::move(sp.segment);
  s.primitives = std::move(sp.primitives);
  s.rms = std::move(sp.segment_rms);
  s.counts = std::move(sp.segment_size);
  s.edges = std::move(sp.edges);
  s.base_surface = std::move(sp.base_surface);
  s.wall_sheet = std::move(sp.wall_sheet);
  return s;
}

}  // namespace

SegmentedInput load_segmented(Context& ctx, const std::string& in, const std::string& primitives_path, int graph_k,
                              const std::string& label, const EarlierStages& earlier) {
  PointCloud cloud = io::read_point_cloud(in);
  if (!cloud.labels.count(label) && label == "segment" && primitives_path.empty() && !cloud.labels.count("is_feature"))
    return segment_raw(ctx, in, std::move(cloud), earlier);
  SegmentedInput s;
  s.cloud = std::move(cloud);
  const std::size_t n = s.cloud.size();
  if (!s.cloud.labels.count(label))
    throw InputError(in + ": no int vertex property '" + label + "'. Give stage 2's segmented PLY (with --primitives "
                          "primitives.json), or a ground-truth points.ply with --segment-label patch");
  if (label != "segment") {
    s.cloud.labels["segment"] = s.cloud.labels[label];
    s.cloud.labels.erase(label);
  }
  if (primitives_path.empty())
    throw UsageError("--primitives is required: the primitives.json that goes with the segmented points");
  const std::map<int, Primitive> by_id = read_primitives_json(primitives_path);
  std::vector<int>& seg = s.cloud.labels["segment"];
  int nseg = 0;
  for (const auto& [id, p] : by_id) nseg = std::max(nseg, id + 1);
  s.primitives.assign(nseg, Primitive{});
  std::vector<char> known(nseg, 0);
  for (const auto& [id, p] : by_id)
    if (id >= 0) s.primitives[id] = p, known[id] = 1;
  std::size_t unknown = 0;
  for (int& v : seg)
    if (v >= nseg || (v >= 0 && !known[v])) v = -1, ++unknown;
  if (unknown) ctx.warn("{}: {} points have a segment id without an analytic primitive; treated as unassigned", in, unknown);

  // Per-segment RMS from primitives.json when given there, else measured on the points.
  s.rms.assign(nseg, 0.0);
  s.counts.assign(nseg, 0);
  std::vector<double> sq(nseg, 0.0);
  for (std::size_t i = 0; i < n; ++i)
    if (seg[i] >= 0) {
      const double d = signed_distance(s.primitives[seg[i]], s.cloud.positions[i]);
      sq[seg[i]] += d * d, ++s.counts[seg[i]];
    }
  for (int k = 0; k < nseg; ++k) s.rms[k] = s.counts[k] ? std::sqrt(sq[k] / s.counts[k]) : 0.0;
  std::ifstream f(primitives_path);
  const nlohmann::json j = nlohmann::json::parse(f, nullptr, false);
  if (j.is_object() && j.contains("primitives"))
    for (const auto& e : j["primitives"])
      if (e.contains("id") && e.contains("rms") && e["id"].is_number_integer() && e["rms"].is_number()) {
        const int id = e["id"].get<int>();
        if (id >= 0 && id < nseg && known[id]) s.rms[id] = e["rms"].get<double>();
      }

  // Primitive normals (§2.5): the primitive's normal at the point, flipped to agree with the input
  // normal where there is one; unassigned points keep theirs.
  const bool had = s.cloud.has_normals();
  if (!had) s.cloud.normals.assign(n, Vec3::UnitZ());
  for (std::size_t i = 0; i < n; ++i) {
    if (seg[i] < 0) continue;
    Vec3 v = normal_at(s.primitives[seg[i]], s.cloud.positions[i]);
    if (had && v.dot(s.cloud.normals[i]) < 0) v = -v;
    s.cloud.normals[i] = v;
  }
  if (!had) ctx.warn("{}: no normals; using the primitives' own (outward for spheres, cylinders, cones)", in);

  // The point graph: a symmetric kNN graph (stage 1's mesh is not carried by the PLY).
  const KdTree tree(s.cloud.positions);
  const KnnTable t = tree.knn_self(ctx, graph_k);
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < t.k; ++c) {
      const int q = t.row(i)[c];
      if (q >= 0 && std::size_t(q) != i) s.edges.push_back({std::min(int(i), q), std::max(int(i), q)});
    }
  std::sort(s.edges.begin(), s.edges.end());
  s.edges.erase(std::unique(s.edges.begin(), s.edges.end()), s.edges.end());
  return s;
}

FeatureResult run_features(Context& ctx, const SegmentedInput& s, const FeatureParams& p) {
  const FeatureInput in{s.cloud.positions, s.cloud.normals, s.cloud.labels.at("segment"), s.primitives, s.rms, s.edges};
  FeatureResult f = detect_features(ctx, in, p);
  const auto& d = f.diagnostics;
  ctx.info("features: {} candidate edges on {} patch pairs ({} rejected as false features), {} feature points on "
           "{} curves, {} corners (delta {:.4g})",
           d.candidate_edges, d.pairs, d.pairs_rejected, f.size(), d.curve_count, d.corner_count, d.delta);
  return f;
}

std::string default_curves_path(const std::string& out) {
  const auto dot = out.find_last_of('.');
  return (dot == std::string::npos ? out : out.substr(0, dot)) + "_curves.ply";
}

namespace {

struct FeaturesOptions {
  std::string in, out, primitives, curves;
  int graph_k = 8;
  std::string label = "segment";
  bool ascii = false;
  FeatureParams params;
  EarlierStages earlier;
};

void run(const FeaturesOptions& o, const ParamGroup& group, const std::vector<std::shared_ptr<ParamGroup>>& earlier) {
  const nlohmann::json config = load_config({"features", "denoise", "normals", "poisson", "rvd", "segment"});
  group.apply(config);
  for (const auto& g : earlier) g->apply(config);
  Context ctx;
  configure_context(ctx);
  io::format_from_path(o.out);
  const std::string curves = o.curves.empty() ? default_curves_path(o.out) : o.curves;
  io::format_from_path(curves);
  if (o.graph_k < 3) throw UsageError("--graph-k must be at least 3");
  check_output_directory(o.out);
  check_output_directory(curves);
  const SegmentedInput s = load_segmented(ctx, o.in, o.primitives, o.graph_k, o.label, o.earlier);
  const FeatureResult f = run_features(ctx, s, o.params);
  io::WriteOptions wo;
  wo.ascii = o.ascii;
  io::write_point_cloud(o.out, augment_with_features(s.cloud, f), wo);
  try {
    io::write_curves(curves, f.curves, wo);
  } catch (...) {
    std::remove(o.out.c_str());  // both outputs or none
    throw;
  }
  ctx.info("wrote {} ({} + {} feature points) and {} ({} edges)", o.out, s.cloud.size(), f.size(), curves,
           f.curves.edges.size());
}

}  // namespace

void register_features(CLI::App& app) {
  auto o = std::make_shared<FeaturesOptions>();
  CLI::App* cmd = app.add_subcommand("features", "Stage 3: sharp feature points and curves on the intersections of "
                                                 "neighbouring primitives of a segmented point set (raw points run "
                                                 "stages 1-2 first)");
  cmd->add_option("IN", o->in, "Segmented points (PLY with int vertex property 'segment', with --primitives), or raw "
                               "points: then stages 1 and 2 run first")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", o->out, "Points + feature points (is_feature = 1), format from the extension")->required();
  cmd->add_option("--primitives", o->primitives, "primitives.json of the segments (stage 2 / synth schema)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--curves", o->curves, "Feature curves (PLY edges or OBJ lines); default OUT_curves.ply");
  cmd->add_option("--graph-k", o->graph_k, "Neighbours of the kNN point graph")->capture_default_str();
  cmd->add_option("--segment-label", o->label, "Int vertex property holding the segment ids (e.g. patch)")
      ->capture_default_str();
  cmd->add_flag("--ascii", o->ascii, "PLY output: ascii instead of binary");
  auto group = std::make_shared<ParamGroup>(cmd, "features", o->params);
  const auto earlier = add_earlier_stage_flags(cmd, o->earlier);
  cmd->callback([o, group, earlier] { exit_status() = run_guarded([&] { run(*o, *group, earlier); }); });
}

}  // namespace primrecon::cli
