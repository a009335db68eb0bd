// `primrecon normals IN -o OUT`: PCA normals, consistently oriented outward (stage 1, §2.4).
// SPDX-License-Identifier: GPL-3.0-or-later
#include "cli.hpp"
#include "commands.hpp"

#include "connectivity/normals.hpp"
#include "io/io.hpp"

namespace primrecon::cli {

namespace {

struct NormalsOptions {
  std::string in, out;
  bool ascii = false;
  NormalParams params;
};

void run(NormalsOptions& o, const ParamGroup& group) {
  group.apply(load_config({"normals"}));
  Context ctx;
  configure_context(ctx);
  io::format_from_path(o.out);  // a bad extension fails before the work
  PointCloud cloud = io::read_point_cloud(o.in);
  if (cloud.has_normals()) ctx.info("{}: replacing the input's normals", o.in);
  const NormalsResult r = estimate_normals(ctx, cloud.positions, o.params);
  cloud.normals = r.normals;
  cloud.scalars["planarity"] = r.planarity;
  io::WriteOptions wo;
  wo.ascii = o.ascii;
  io::write_point_cloud(o.out, cloud, wo);
  const auto& d = r.diagnostics;
  ctx.info("{} points, {} orientation component(s), {} signed by the inside/outside grid, {} flipped, {} "
           "low-confidence tree edges, {} edges across thin walls dropped; PCA {:.3f} s, orientation {:.3f} s; wrote {}",
           d.points, d.components, d.visibility_seeds, d.flipped, d.low_confidence, d.sheet_edges, d.pca_seconds,
           d.orient_seconds, o.out);
}

}  // namespace

void register_normals(CLI::App& app) {
  auto o = std::make_shared<NormalsOptions>();
  CLI::App* cmd = app.add_subcommand("normals", "Estimate PCA normals and orient them consistently outward");
  cmd->add_option("IN", o->in, "Input points (any supported format)")->required();
  cmd->add_option("-o,--output", o->out, "Output points with normals (.ply keeps the 'planarity' scalar; .xyz)")
      ->required();
  cmd->add_flag("--ascii", o->ascii, "PLY output: ascii instead of binary little-endian");
  auto group = std::make_shared<ParamGroup>(cmd, "normals", o->params);
  cmd->callback([o, group] { exit_status() = run_guarded([&] { run(*o, *group); }); });
}

}  // namespace primrecon::cli
