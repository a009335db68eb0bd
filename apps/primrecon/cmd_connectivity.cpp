// `primrecon connectivity IN -o GRAPH`: stage 1 end to end: oriented normals, screened Poisson
// base surface, restricted Voronoi diagram, and its dual, the point graph.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "cli.hpp"
#include "commands.hpp"

#include "connectivity/connectivity.hpp"
#include "core/errors.hpp"
#include "io/io.hpp"

#include <fmt/format.h>

#include <cstdio>

namespace primrecon::cli {

namespace {

struct ConnectivityOptions {
  std::string in, out, base_surface, normals_out;
  bool ascii = false;
  ConnectivityParams params;
};

void run(ConnectivityOptions& o, const std::vector<std::shared_ptr<ParamGroup>>& groups) {
  const auto config = load_config({"normals", "poisson", "rvd"});
  for (const auto& g : groups) g->apply(config);
  Context ctx;
  configure_context(ctx);
  io::format_from_path(o.out);
  if (!o.base_surface.empty()) io::format_from_path(o.base_surface);
  if (!o.normals_out.empty()) io::format_from_path(o.normals_out);
  PointCloud cloud = io::read_point_cloud(o.in);
  const ConnectivityResult r = build_connectivity(ctx, cloud, o.params);

  io::WriteOptions wo;
  wo.ascii = o.ascii;
  std::vector<std::string> written;
  try {
    io::write_mesh(o.out, r.graph, wo);
    written.push_back(o.out);
    if (!o.base_surface.empty()) io::write_mesh(o.base_surface, r.base_surface, wo), written.push_back(o.base_surface);
    if (!o.normals_out.empty()) {
      cloud.normals = r.normals;
      io::write_point_cloud(o.normals_out, cloud, wo);
      written.push_back(o.normals_out);
    }
  } catch (...) {
    for (const auto& f : written) std::remove(f.c_str());  // all outputs or none
    throw;
  }
  const auto& d = r.diagnostics;
  const auto& t = d.graph_topology;
  ctx.info("normals: {} component(s), {} flipped ({:.3f} s); poisson: {} faces ({:.3f} s); rvd: {} cell pieces "
           "({} cells in several pieces, {} pieces dropped), {} raw dual faces ({:.3f} s)",
           d.normals.components, d.normals.flipped, d.seconds_normals, d.poisson.faces, d.seconds_poisson,
           d.rvd.cell_pieces, d.rvd.split_cells, d.rvd.dropped_pieces, d.rvd.dual_raw, d.seconds_rvd);
  ctx.info("graph: {} vertices, {} faces, {} edges, {} component(s); {} boundary, {} non-manifold edges, {} "
           "non-manifold vertices; {} points in no face; repairs: {} non-manifold faces removed, {} holes filled "
           "({} left), {} flips, {} points inserted; total {:.3f} s; wrote {}",
           r.graph.vertices.size(), r.graph.faces.size(), t.edges, t.components, t.boundary_edges, t.non_manifold_edges,
           t.non_manifold_vertices, d.hidden_points, d.rvd.nonmanifold_removed + d.rvd.nonmanifold_vertex_removed,
           d.rvd.holes_filled, d.rvd.holes_left, d.rvd.orientation_flips,
           d.rvd.pinched_seeds_inserted + d.rvd.isolated_inserted, d.seconds_total, fmt::join(written, ", "));
  if (!t.closed_manifold()) ctx.warn("the point graph is not a closed 2-manifold");
}

}  // namespace

void register_connectivity(CLI::App& app) {
  auto o = std::make_shared<ConnectivityOptions>();
  CLI::App* cmd = app.add_subcommand("connectivity", "Stage 1: oriented normals, Poisson base surface, restricted "
                                                     "Voronoi diagram; writes its dual, the point graph");
  cmd->add_option("IN", o->in, "Input points (any supported format)")->required();
  cmd->add_option("-o,--output", o->out, "Output point graph: vertices = the input points in order, with normals")
      ->required();
  cmd->add_option("--base-surface", o->base_surface, "Also write the Poisson base surface");
  cmd->add_option("--normals-out", o->normals_out, "Also write the points with their oriented normals");
  cmd->add_flag("--use-input-normals", o->params.use_input_normals,
                "Use the input's normals (when present) instead of estimating them");
  cmd->add_flag("--ascii", o->ascii, "PLY output: ascii instead of binary little-endian");
  std::vector<std::shared_ptr<ParamGroup>> groups = {
      std::make_shared<ParamGroup>(cmd, "normals", o->params.normals, "normals"),
      std::make_shared<ParamGroup>(cmd, "poisson", o->params.poisson, "poisson"),
      std::make_shared<ParamGroup>(cmd, "poisson_resolution", o->params.resolution, "poisson"),
      std::make_shared<ParamGroup>(cmd, "rvd", o->params.rvd, "rvd")};
  cmd->callback([o, groups] { exit_status() = run_guarded([&] { run(*o, groups); }); });
}

}  // namespace primrecon::cli
