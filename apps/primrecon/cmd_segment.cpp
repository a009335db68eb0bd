// `primrecon segment IN -o OUT.ply [--primitives primitives.json]`: stage 2, primitive detection.
// Raw points (no faces) go through stage 1 first (build_connectivity: oriented normals, Poisson,
// RVD dual = the point graph); a mesh's faces are the point graph as they are.
// OUT carries per point "segment", "primitive_type", a colour per segment and the primitive
// normals; primitives.json the fitted primitives with their point count and RMS residual.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "cli.hpp"
#include "commands.hpp"

#include "connectivity/connectivity.hpp"
#include "core/errors.hpp"
#include "core/random.hpp"
#include "io/io.hpp"
#include "pipeline/segment_points.hpp"
#include "segmentation/segmentation.hpp"
#include "segmentation/standin.hpp"

#include <nlohmann/json.hpp>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>

namespace primrecon::cli {

namespace {

struct SegmentOptions {
  std::string in, out, primitives;
  int graph_k = 8;
  bool ascii = false;
  bool knn_standin = false;
  DetectionParams params = [] {
    DetectionParams d;
    d.assign_leftovers = true;  // segmentation as the output: every point near a primitive labelled
    d.merge_equivalent = true;  // and one patch per surface where one primitive explains both parts
    d.band_rings = 4;           // and narrow bands (chamfers) two faces shared as patches of their own
    d.coaxial_snap = 10;        // and chamfers refitted about their part's bore or shaft axis (off in reconstruct)
    d.final_sweeps = 8;         // and the last boundary sweeps until nothing moves (at most 8)
    d.profile_corners = 4;      // and the boundaries of coaxial faces, plane pairs and spheres by the
    d.corner_planes = true;     // Bayes rule with each face's extent, cut corners as chamfers
    d.corner_spheres = true;    // (off in reconstruct; docs/method.md "Profile corners")
    return d;
  }();
  ConnectivityParams stage1;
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

nlohmann::json primitives_json(const SegmentedPoints& r) {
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

void run_segment(SegmentOptions& o, const std::vector<std::shared_ptr<ParamGroup>>& groups) {
  const auto config = load_config({"segment", "normals", "poisson", "rvd"});
  for (const auto& g : groups) g->apply(config);
  Context ctx;
  configure_context(ctx);
  io::format_from_path(o.out);
  const std::string prim_path = o.primitives.empty() ? default_primitives_path(o.out) : o.primitives;
  if (o.graph_k < 3) throw UsageError("--graph-k must be at least 3");
  validate(o.params);
  // Fail before minutes of work, not at the write.
  for (const std::string& path : {o.out, prim_path}) {
    const std::filesystem::path dir = std::filesystem::path(path).parent_path();
    if (!dir.empty() && !std::filesystem::is_directory(dir))
      throw UsageError(path + ": cannot write: the directory '" + dir.string() + "' does not exist");
  }

  TriangleMesh m = io::read_mesh(o.in);
  PointCloud cloud = io::to_point_cloud(m);
  // The point graph and normals: a mesh's faces (plus kNN edges for isolated vertices) and its
  // normals (PCA normals when it has none); raw points go through stages 1 and 2 as `reconstruct`
  // runs them (segment_points), or with --knn-standin through the quick stand-in (PCA normals,
  // symmetric kNN graph). Stage 2 always runs in the pipeline's frame (normalised, Morton order).
  SegmentedPoints r;
  if (!m.faces.empty() || o.knn_standin) {
    PointGraph graph;
    std::vector<Vec3> normals = cloud.normals;
    if (!m.faces.empty()) {
      graph = connect_isolated(ctx, cloud.positions, graph_from_mesh(m), o.graph_k);
      if (normals.empty()) {
        ctx.warn("{}: no normals; using PCA normals of 16 neighbours", o.in);
        normals = pca_normals_standin(ctx, cloud.positions, 16);
      }
    } else {
      graph = knn_graph(ctx, cloud.positions, o.graph_k);
      if (normals.empty()) normals = pca_normals_standin(ctx, cloud.positions, 16);
    }
    r = segment_on_graph(ctx, cloud, normals, graph, o.params);
  } else {
    if (cloud.size() < 10)
      throw InputError(o.in + ": primitive detection needs at least 10 points (got " + std::to_string(cloud.size()) + ")");
    r = segment_points(ctx, cloud, o.stage1, o.params);
    ctx.info("stage 1: {:.2f} s; {} points in no face of the point graph", r.seconds_t1, r.hidden_points);
  }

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
           "noise {:.3g} ({:.2f} spacing; normalised frame), normal noise {:.1f} deg; E_fit {:.4f} -> {:.4f} in {} generations; "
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
  cmd->add_option("IN", o->in, "Input points: raw points run stage 1 first; a mesh's faces are the point graph "
                               "(its normals are used when present)")
      ->required();
  cmd->add_option("-o,--output", o->out, "Output point cloud (PLY keeps segment, primitive_type, colours, normals)")
      ->required();
  cmd->add_option("--primitives", o->primitives, "primitives.json to write (default: primitives.json beside OUT)");
  cmd->add_option("--graph-k", o->graph_k,
                  "Neighbours of the kNN graph (--knn-standin) and of the edges added to isolated points")
      ->capture_default_str();
  cmd->add_flag("--knn-standin", o->knn_standin,
                "Raw points: skip stage 1 and use PCA normals (or the input's) with the symmetric kNN graph");
  cmd->add_flag("--use-input-normals", o->stage1.use_input_normals,
                "Stage 1: use the input's normals (when present) instead of estimating them");
  cmd->add_flag("--ascii", o->ascii, "PLY output: ascii instead of binary little-endian");
  std::vector<std::shared_ptr<ParamGroup>> groups = {
      std::make_shared<ParamGroup>(cmd, "segment", o->params),
      std::make_shared<ParamGroup>(cmd, "normals", o->stage1.normals, "normals"),
      std::make_shared<ParamGroup>(cmd, "poisson", o->stage1.poisson, "poisson"),
      std::make_shared<ParamGroup>(cmd, "rvd", o->stage1.rvd, "rvd")};
  cmd->callback([o, groups] { exit_status() = run_guarded([&] { run_segment(*o, groups); }); });
}

}  // namespace primrecon::cli
