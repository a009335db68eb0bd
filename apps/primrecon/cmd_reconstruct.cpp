// `primrecon reconstruct IN -o OUTDIR`: the whole pipeline, raw points in, mesh and everything
// learned on the way out.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "cli.hpp"
#include "commands.hpp"

#include "core/errors.hpp"
#include "core/memory.hpp"
#include "io/io.hpp"
#include "pipeline/pipeline.hpp"
#include "pipeline/report.hpp"

#include <fmt/format.h>

#include <cstdio>
#include <filesystem>

namespace primrecon::cli {

namespace {

struct ReconstructOptions {
  std::string input;
  std::string output_dir;
  std::string mesh_format = "ply";
  bool ascii = false;
  bool drop_invalid = false;
  PipelineParams params;
  std::vector<ParamGroup> groups;
};

void run_reconstruct(ReconstructOptions& o) {
  std::vector<std::string> names;
  for (const ParamGroup& g : o.groups) names.push_back(g.group());
  const nlohmann::json config = load_config(names);
  for (const ParamGroup& g : o.groups) g.apply(config);
  if (o.mesh_format != "ply" && o.mesh_format != "obj" && o.mesh_format != "off")
    throw UsageError("--mesh-format must be ply, obj or off");

  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(o.output_dir, ec) && !fs::is_directory(o.output_dir, ec))
    throw UsageError(fmt::format("{}: exists and is not a directory", o.output_dir));

  Context ctx;
  configure_context(ctx);
  io::ReadOptions ro;
  ro.drop_invalid = o.drop_invalid;
  io::ReadReport read_report;
  const PointCloud raw = io::read_point_cloud(o.input, ro, &read_report);
  if (read_report.dropped_invalid_points)
    ctx.warn("{}: dropped {} points with NaN/infinite coordinates", o.input, read_report.dropped_invalid_points);

  const PipelineResult r = run_pipeline(ctx, raw, o.params);

  // Outputs are written only once everything has succeeded, each file atomically.
  fs::create_directories(o.output_dir, ec);
  if (ec) throw InputError(fmt::format("{}: cannot create the output directory: {}", o.output_dir, ec.message()));
  io::WriteOptions wo;
  wo.ascii = o.ascii;
  const std::string mesh_path = (fs::path(o.output_dir) / ("mesh." + o.mesh_format)).string();
  io::write_mesh(mesh_path, r.mesh, wo);
  io::write_point_cloud((fs::path(o.output_dir) / "points.ply").string(), r.points, wo);
  io::write_curves((fs::path(o.output_dir) / "features.ply").string(), r.feature_curves, wo);
  io::write_text((fs::path(o.output_dir) / "primitives.json").string(),
                 primitives_json(r.primitives, r.segment_size, r.segment_rms).dump(2));

  nlohmann::json report = pipeline_report(r);
  report["input"] = {{"file", o.input}, {"points", raw.size()}, {"dropped_invalid", read_report.dropped_invalid_points}};
  report["seed"] = ctx.seed;
  report["threads"] = ctx.threads();
  nlohmann::json params = nlohmann::json::object();
  for (const ParamGroup& g : o.groups) params[g.group()] = g.to_json();
  report["parameters"] = params;
  report["peak_memory_mb"] = peak_resident_memory_mb();
  io::write_text((fs::path(o.output_dir) / "report.json").string(), report.dump(2));

  if (!globals().quiet) std::fputs(pipeline_summary(r, mesh_path, peak_resident_memory_mb()).c_str(), stderr);
}

}  // namespace

void register_reconstruct(CLI::App& app) {
  auto o = std::make_shared<ReconstructOptions>();
  CLI::App* cmd = app.add_subcommand(
      "reconstruct", "Raw points in (any orientation, with or without normals), a closed sharp-featured mesh out, "
                     "with segmentation, feature curves, denoised points and a report");
  cmd->add_option("IN", o->input, "Input point cloud (" + io::supported_extensions() + ")")->required();
  cmd->add_option("-o,--output", o->output_dir, "Output directory: mesh, points.ply, features.ply, "
                                                "primitives.json, report.json")->required();
  cmd->add_option("--mesh-format", o->mesh_format, "Mesh file format: ply, obj or off")->capture_default_str();
  cmd->add_flag("--ascii", o->ascii, "Write ascii PLY instead of binary");
  cmd->add_flag("--drop-invalid", o->drop_invalid, "Drop points with NaN/inf coordinates instead of failing");
  PipelineParams& p = o->params;
  o->groups.emplace_back(cmd, "normals", p.connectivity.normals, "normals");
  o->groups.emplace_back(cmd, "poisson", p.connectivity.poisson, "poisson");
  o->groups.emplace_back(cmd, "poisson_resolution", p.connectivity.resolution, "poisson");
  o->groups.emplace_back(cmd, "rvd", p.connectivity.rvd, "rvd");
  o->groups.emplace_back(cmd, "detection", p.detection, "detection");
  o->groups.emplace_back(cmd, "features", p.features, "features");
  o->groups.emplace_back(cmd, "denoise", p.denoise, "denoise");
  o->groups.emplace_back(cmd, "projection", p.projection, "projection");
  o->groups.emplace_back(cmd, "surface", p.reconstruction.poisson, "surface");
  o->groups.emplace_back(cmd, "surface_resolution", p.reconstruction.resolution, "surface");
  o->groups.emplace_back(cmd, "weights", p.reconstruction.weights, "weights");
  o->groups.emplace_back(cmd, "rpd", p.reconstruction.rpd, "rpd");
  o->groups.emplace_back(cmd, "flips", p.reconstruction.flips, "flips");
  o->groups.emplace_back(cmd, "untangle", p.untangle, "untangle");
  cmd->callback([o] { exit_status() = run_guarded([&] { run_reconstruct(*o); }); });
}

}  // namespace primrecon::cli
