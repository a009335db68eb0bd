// `primrecon segment IN -o OUT.ply [--primitives primitives.json]`: stage 2, primitive detection.
// OUT carries per point "segment", "primitive_type", a colour per segment and the primitive
// normals; primitives.json the fitted primitives with their point count and RMS residual.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "cli.hpp"
#include "commands.hpp"

#include "core/errors.hpp"
#include "core/random.hpp"
#include "io/io.hpp"
#include "segmentation/segmentation.hpp"
#include "segmentation/standin.hpp"

#include <nlohmann/json.hpp>

#include <array>
#include <cmath>
#include <cstdio>

namespace primrecon::cli {

namespace {

struct SegmentOptions {
  std::string in, out, primitives;
  int graph_k = 8;
  bool ascii = false;
  DetectionParams params;
};

std::string default_primitives_path(const std::string& out) {
  const auto slash = out.find_last_of('/');
  return slash == std::string::npos ? std::string("primitives.json") : out.substr(0, slash + 1) + "primitives.json";
}

// Distinct, reproducible colours: hues by the golden angle.
Rgb segment_colour(int id) {
  if (id < 0) return {128, 128, 128};
  const double h = std::fmod(double(id) * 137.50776405, 360.0) / 60.0, s = 0.65, v = 0.95;
  const double c = v * s, x = c * (1 - std::abs(std::fmod(h, 2.0) - 1)), m = v - c;
  std::array<double, 3> rgb{};
  switch (int(h)) {
    case 0: rgb = {c, x, 0}; break;
    case 1: rgb = {x, c, 0}; break;
    case 2: rgb = {0, c, x}; break;
    case 3: rgb = {0, x, c}; break;
    case 4: rgb = {x, 0, c}; break;
    default: rgb = {c, 0, x}; break;
  }
  return {std::uint8_t((rgb[0] + m) * 255), std::uint8_t((rgb[1] + m) * 255), std::uint8_t((rgb[2] + m) * 255)};
}

nlohmann::json primitives_json(const SegmentationResult& r) {
  nlohmann::json list = nlohmann::json::array();
  for (std::size_t k = 0; k < r.primitives.size(); ++k) {
    const Primitive& p = r.primitives[k];
    list.push_back({{"id", int(k)},
                    {"type", to_string(p.type)},
                    {"origin", {p.origin.x(), p.origin.y(), p.origin.z()}},
                    {"axis", {p.axis.x(), p.axis.y(), p.axis.z()}},
                    {"radius", p.radius},
                    {"angle", p.angle},
                    {"points", r.segment_size[k]},
                    {"rms", r.segment_rms[k]}});
  }
  return {{"primitives", list}};
}

void run_segment(const SegmentOptions& o, const ParamGroup& group) {
  group.apply(load_config({"segment"}));
  Context ctx;
  configure_context(ctx);
  io::format_from_path(o.out);
  const std::string prim_path = o.primitives.empty() ? default_primitives_path(o.out) : o.primitives;
  if (o.graph_k < 3) throw UsageError("--graph-k must be at least 3");

  TriangleMesh m = io::read_mesh(o.in);
  PointCloud cloud = io::to_point_cloud(m);
  // Stage 1 stand-in (until build_connectivity is wired in here): the input's faces as the point
  // graph when it has some, else the kNN graph; the input's normals, else PCA normals.
  PointGraph graph;
  if (!m.faces.empty()) {
    graph = connect_isolated(ctx, cloud.positions, graph_from_mesh(m), o.graph_k);
  } else {
    ctx.warn("{}: no faces; using the symmetric {}-NN graph as the point graph (stage-1 stand-in)", o.in, o.graph_k);
    graph = knn_graph(ctx, cloud.positions, o.graph_k);
  }
  std::vector<Vec3> normals = cloud.normals;
  if (normals.empty()) {
    ctx.warn("{}: no normals; using PCA normals of 16 neighbours (stage-1 stand-in)", o.in);
    normals = pca_normals_standin(ctx, cloud.positions, 16);
  }

  const SegmentationResult r = detect_primitives(ctx, cloud.positions, normals, graph, o.params);

  cloud.normals = r.normals;
  cloud.labels["segment"] = r.segment;
  std::vector<int> type(cloud.size(), -1);
  cloud.colors.assign(cloud.size(), Rgb{});
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const int s = r.segment[i];
    if (s >= 0) type[i] = int(r.primitives[std::size_t(s)].type);
    cloud.colors[i] = segment_colour(s);
  }
  cloud.labels["primitive_type"] = std::move(type);

  io::WriteOptions wo;
  wo.ascii = o.ascii;
  io::write_point_cloud(o.out, cloud, wo);
  try {
    io::write_text(prim_path, primitives_json(r).dump(2) + "\n");
  } catch (...) {
    std::remove(o.out.c_str());  // both outputs or none
    throw;
  }
  std::array<int, 4> by_type{};
  std::size_t unassigned = 0;
  for (const Primitive& p : r.primitives) ++by_type[std::size_t(p.type)];
  for (int s : r.segment) unassigned += s < 0;
  const auto& d = r.diagnostics;
  ctx.info("segment: {} patches ({} planes, {} spheres, {} cylinders, {} cones), {} of {} points unassigned; "
           "noise {:.3g} ({:.2f} spacing), normal noise {:.1f} deg; E_fit {:.4f} -> {:.4f} in {} generations; "
           "{:.2f} s", r.primitives.size(), by_type[0], by_type[1], by_type[2], by_type[3], unassigned, cloud.size(),
           d.noise, d.noise / d.spacing, d.normal_noise, d.initial_energy, d.final_energy, d.generations,
           d.total_seconds);
  ctx.info("wrote {} and {}", o.out, prim_path);
}

}  // namespace

void register_segment(CLI::App& app) {
  auto o = std::make_shared<SegmentOptions>();
  CLI::App* cmd = app.add_subcommand("segment", "Stage 2: detect planes, spheres, cylinders and cones (genetic "
                                                "algorithm over the point graph)");
  cmd->add_option("IN", o->in, "Input points (normals used when present; faces used as the point graph)")->required();
  cmd->add_option("-o,--output", o->out, "Output point cloud (PLY keeps segment, primitive_type, colours, normals)")
      ->required();
  cmd->add_option("--primitives", o->primitives, "primitives.json to write (default: primitives.json beside OUT)");
  cmd->add_option("--graph-k", o->graph_k, "Neighbours of the kNN point graph when IN has no faces")
      ->capture_default_str();
  cmd->add_flag("--ascii", o->ascii, "PLY output: ascii instead of binary little-endian");
  auto group = std::make_shared<ParamGroup>(cmd, "segment", o->params);
  cmd->callback([o, group] { exit_status() = run_guarded([&] { run_segment(*o, *group); }); });
}

}  // namespace primrecon::cli
