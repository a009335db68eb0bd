// `primrecon poisson IN -o MESH`: screened Poisson surface from oriented points (normals are
// estimated when the input has none).
// SPDX-License-Identifier: GPL-3.0-or-later
#include "cli.hpp"
#include "commands.hpp"

#include "connectivity/normals.hpp"
#include "core/errors.hpp"
#include "io/io.hpp"
#include "poisson/screened_poisson.hpp"

namespace primrecon::cli {

namespace {

struct PoissonOptions {
  std::string in, out;
  bool ascii = false;
  bool reestimate = false;
  NormalParams normals;
  PoissonParams params;
};

void run(PoissonOptions& o, const ParamGroup& ngroup, const ParamGroup& pgroup) {
  const auto config = load_config({"normals", "poisson"});
  ngroup.apply(config);
  pgroup.apply(config);
  Context ctx;
  configure_context(ctx);
  io::format_from_path(o.out);
  PointCloud cloud = io::read_point_cloud(o.in);
  if (!cloud.has_normals() || o.reestimate) {
    ctx.info("{}: estimating normals", o.in);
    cloud.normals = estimate_normals(ctx, cloud.positions, o.normals).normals;
  }
  const PoissonResult r = screened_poisson(ctx, cloud, o.params);
  io::WriteOptions wo;
  wo.ascii = o.ascii;
  io::write_mesh(o.out, r.mesh, wo);
  const auto& d = r.diagnostics;
  ctx.info("{} vertices, {} faces, {} component(s), {} boundary / {} non-manifold edges, volume {:.6g}{}; "
           "{} small component(s) removed; {:.3f} s on {} thread(s); wrote {}",
           d.vertices, d.faces, d.topology.components, d.topology.boundary_edges, d.topology.non_manifold_edges,
           d.signed_volume, d.flipped ? " (faces reversed to point outward)" : "", d.removed_components, d.seconds,
           d.threads, o.out);
  if (!d.topology.closed_manifold() && o.params.trim_quantile == 0)
    ctx.warn("the surface is not a closed 2-manifold");
}

}  // namespace

void register_poisson(CLI::App& app) {
  auto o = std::make_shared<PoissonOptions>();
  CLI::App* cmd = app.add_subcommand("poisson", "Screened Poisson surface reconstruction from oriented points");
  cmd->add_option("IN", o->in, "Input points; normals are estimated when absent")->required();
  cmd->add_option("-o,--output", o->out, "Output mesh (.ply keeps the per-vertex 'density'; .obj, .off, .stl)")
      ->required();
  cmd->add_flag("--reestimate-normals", o->reestimate, "Estimate normals even when the input has some");
  cmd->add_flag("--ascii", o->ascii, "PLY output: ascii instead of binary little-endian");
  auto ngroup = std::make_shared<ParamGroup>(cmd, "normals", o->normals, "normals");
  auto pgroup = std::make_shared<ParamGroup>(cmd, "poisson", o->params);
  cmd->callback([o, ngroup, pgroup] { exit_status() = run_guarded([&] { run(*o, *ngroup, *pgroup); }); });
}

}  // namespace primrecon::cli
