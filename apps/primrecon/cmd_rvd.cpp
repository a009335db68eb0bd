// `primrecon rvd IN --surface MESH -o GRAPH`: restricted Voronoi (or, with --weights, power)
// diagram of the points on a surface, and its dual mesh on the points.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "cli.hpp"
#include "commands.hpp"

#include "core/errors.hpp"
#include "core/mesh_topology.hpp"
#include "io/io.hpp"
#include "rpd/restricted_power_diagram.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace primrecon::cli {

namespace {

struct RvdOptions {
  std::string in, surface, out, cells, weights;
  bool ascii = false;
  RpdParams params;
};

// One number per line; blank lines and lines starting with '#' are skipped.
std::vector<double> read_weights(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(fmt::format("{}: cannot open the weights file", path));
  std::vector<double> w;
  std::string line;
  for (std::size_t no = 1; std::getline(in, line); ++no) {
    std::istringstream ss(line);
    std::string tok;
    if (!(ss >> tok) || tok[0] == '#') continue;
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(tok, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    std::string rest;
    if (used != tok.size() || (ss >> rest) || !std::isfinite(v))
      throw InputError(fmt::format("{}:{}: expected one finite number, got '{}'", path, no, line));
    w.push_back(v);
  }
  return w;
}

void run(RvdOptions& o, const ParamGroup& group) {
  group.apply(load_config({"rvd"}));
  Context ctx;
  configure_context(ctx);
  io::format_from_path(o.out);
  if (!o.cells.empty() && io::format_from_path(o.cells) != io::Format::obj)
    throw UsageError(fmt::format("--cells {}: the cells are written as OBJ (.obj)", o.cells));
  const PointCloud cloud = io::read_point_cloud(o.in);
  const TriangleMesh surface = io::read_mesh(o.surface);
  if (surface.faces.empty()) throw InputError(fmt::format("{}: the surface has no faces", o.surface));
  std::vector<double> weights;
  if (!o.weights.empty()) {
    weights = read_weights(o.weights);
    if (weights.size() != cloud.size())
      throw InputError(fmt::format("{}: {} weights for {} points in {}", o.weights, weights.size(), cloud.size(), o.in));
  }
  o.params.keep_cells = !o.cells.empty();
  RpdResult r = restricted_power_diagram(ctx, surface, cloud.positions, weights, o.params);
  if (cloud.has_normals()) r.dual.vertex_normals = cloud.normals;
  io::WriteOptions wo;
  wo.ascii = o.ascii;
  io::write_mesh(o.out, r.dual, wo);
  if (!o.cells.empty()) {
    try {
      write_cells_obj(o.cells, r.cells);
    } catch (...) {
      std::remove(o.out.c_str());  // all outputs or none
      throw;
    }
  }
  const auto& d = r.diagnostics;
  const MeshTopology t = mesh_topology(r.dual);
  ctx.info("{} seeds ({} hidden, {} isolated), {} cell pieces ({} cells in several pieces, {} pieces dropped); "
           "dual: {} faces ({} raw, {} non-manifold removed, {} holes filled, {} left), {} boundary / {} non-manifold edges; cells {:.3f} s, repair {:.3f} s; wrote {}{}",
           d.seeds, r.hidden_seeds.size(), d.isolated_seeds, d.cell_pieces, d.split_cells, d.dropped_pieces,
           r.dual.faces.size(), d.dual_raw,
           d.nonmanifold_removed + d.nonmanifold_vertex_removed, d.holes_filled, d.holes_left, t.boundary_edges,
           t.non_manifold_edges, d.seconds_cells, d.seconds_repair, o.out, o.cells.empty() ? "" : " and " + o.cells);
}

}  // namespace

void register_rvd(CLI::App& app) {
  auto o = std::make_shared<RvdOptions>();
  CLI::App* cmd = app.add_subcommand("rvd", "Restricted Voronoi (power) diagram of points on a surface and its dual "
                                            "mesh on the points");
  cmd->add_option("IN", o->in, "Seed points (any supported format)")->required();
  cmd->add_option("--surface", o->surface, "Triangle mesh the cells are restricted to")->required();
  cmd->add_option("-o,--output", o->out, "Output dual mesh: vertices = the points in input order")->required();
  cmd->add_option("--cells", o->cells, "Also write the restricted cells as OBJ (one group per seed)");
  cmd->add_option("--weights", o->weights, "Power weights, one number per line per point (squared length units); "
                                           "default: all equal (Voronoi)");
  cmd->add_flag("--ascii", o->ascii, "PLY output: ascii instead of binary little-endian");
  auto group = std::make_shared<ParamGroup>(cmd, "rvd", o->params);
  cmd->callback([o, group] { exit_status() = run_guarded([&] { run(*o, *group); }); });
}

}  // namespace primrecon::cli
