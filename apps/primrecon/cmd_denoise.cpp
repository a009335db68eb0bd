// `primrecon denoise IN -o OUT`: stage 4 on a segmented point set; runs stage 3 first unless IN
// already carries an "is_feature" property. Writes the denoised points (outliers removed) with
// optimised normals and their labels, and the feature curves when stage 3 ran. The points are what
// `reconstruct` hands to stage 5 (and what bench_denoise scores): equation (3.1), then the
// pipeline's projection onto the primitives (--projection-max-rms-ratio 0 leaves it out) and, on
// raw points (stage 1 ran here, so its Poisson base surface is at hand), the pipeline's checks
// against that surface: feature points off it dropped before stage 4, surface points off it moved
// onto it after the projection (pipeline/base_surface.hpp, the same calls as run_pipeline). Stage 4's
// free-form fallback is on as in the pipeline (pipeline_denoise_defaults), its points smoothed the same way.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "cli.hpp"
#include "cmd_features.hpp"
#include "commands.hpp"

#include "core/errors.hpp"
#include "core/statistics.hpp"
#include "denoise/denoise.hpp"
#include "features/features.hpp"
#include "io/io.hpp"
#include "pipeline/base_surface.hpp"
#include "pipeline/freeform_smooth.hpp"
#include "pipeline/pipeline.hpp"
#include "pipeline/projection.hpp"
#include "spatial/kdtree.hpp"

#include <cstdio>
#include <optional>
#include <span>

namespace primrecon::cli {

namespace {

struct DenoiseOptions {
  std::string in, out, primitives, curves;
  int graph_k = 8;
  std::string label = "segment";
  bool ascii = false;
  bool no_features = false;
  FeatureParams features;
  DenoiseParams params = pipeline_denoise_defaults();
  ProjectionParams projection;
  EarlierStages earlier;
};

void run(const DenoiseOptions& o, const ParamGroup& fgroup, const ParamGroup& dgroup, const ParamGroup& pgroup,
         const std::vector<std::shared_ptr<ParamGroup>>& earlier) {
  const nlohmann::json config =
      load_config({"features", "denoise", "projection", "normals", "poisson", "rvd", "segment"});
  fgroup.apply(config);
  dgroup.apply(config);
  pgroup.apply(config);
  for (const auto& g : earlier) g->apply(config);
  Context ctx;
  configure_context(ctx);
  io::format_from_path(o.out);
  check_output_directory(o.out);
  if (!o.no_features) {
    const std::string curves = o.curves.empty() ? default_curves_path(o.out) : o.curves;
    io::format_from_path(curves);
    check_output_directory(curves);
  }
  if (o.graph_k < 3) throw UsageError("--graph-k must be at least 3");
  SegmentedInput s = load_segmented(ctx, o.in, o.primitives, o.graph_k, o.label, o.earlier);
  // The projection judges each patch by its points before stage 3 appends the feature points.
  SegmentationResult seg;
  seg.segment = s.cloud.labels.at("segment");
  seg.primitives = s.primitives;
  seg.segment_rms = s.rms;
  seg.segment_size = s.counts;
  const std::vector<double> patch_scale = robust_patch_scale(s.cloud.positions, seg);
  const double delta = average_spacing(ctx, s.cloud.positions);  // as the pipeline and bench_denoise
  const BaseSurfaceScale base_scale{.noise_scale = patch_scale.empty() ? 0.0 : median(patch_scale), .delta = delta};
  std::optional<FeatureResult> f;
  if (!s.cloud.labels.count("is_feature") && !o.no_features) {
    f = run_features(ctx, s, o.features);
    if (const std::size_t dropped = drop_features_off_base(ctx, *f, s.base_surface, s.cloud.positions, o.projection, base_scale))
      ctx.info("features: {} feature points off stage 1's base surface dropped", dropped);
    s.cloud = augment_with_features(s.cloud, *f);
  }
  const auto flag_it = s.cloud.labels.find("is_feature");
  const std::span<const int> flags =
      flag_it == s.cloud.labels.end() ? std::span<const int>() : std::span<const int>(flag_it->second);
  const DenoiseInput in{s.cloud.positions, s.cloud.normals, s.cloud.labels.at("segment"), s.rms, s.counts, flags, s.primitives};
  const DenoiseResult r = denoise(ctx, in, o.params);
  const auto& d = r.diagnostics;
  ctx.info("denoise: {} outliers removed, {} L-BFGS-B iterations, objective {:.4g} -> {:.4g}, mean |move| {:.3g} "
           "({:.2f} delta), {} normals re-estimated",
           d.outliers, d.iterations, d.objective_before, d.objective_after, d.mean_abs_displacement,
           d.mean_abs_displacement / d.delta, d.normals_updated);
  std::vector<bool> keep(s.cloud.size(), false);
  for (int i : r.index) keep[i] = true;
  PointCloud out = s.cloud.subset(keep);
  out.positions = r.points;
  out.normals = r.normals;
  out.scalars["displacement"] = r.displacement;
  if (o.projection.max_rms_ratio > 0) {
    auto& flag = out.labels["is_feature"];
    flag.resize(out.size(), 0);
    out.labels["primitive_type"] = primitive_types(out.labels.at("segment"), s.primitives);
    std::vector<char> on_primitive;
    const ProjectionCounts pc = project_onto_primitives(ctx, out, seg, patch_scale, f ? *f : FeatureResult{},
                                                        delta, o.projection, r.bias, &on_primitive);
    ctx.info("projection: {} points onto their primitives ({} onto a neighbour's, {} onto a bias-corrected one), {} "
             "clipped onto sharp edges",
             pc.moved, pc.relabelled, pc.shifted, pc.clipped);
    if (!s.base_surface.empty()) {
      mark_wall_sheets(out.labels.at("segment"), s.wall_sheet, on_primitive);
      const BaseSurfaceCheckCounts bc = move_points_onto_base(ctx, out, s.base_surface, f ? f->positions : std::vector<Vec3>{},
                                                              on_primitive, o.projection, base_scale);
      ctx.info("base surface: {} of {} points checked moved onto stage 1's surface ({} spared on their primitive)",
               bc.moved, bc.checked, bc.spared_primitive);
    }
    const std::size_t smoothed = smooth_fitted_points(ctx, out, on_primitive, s.primitives, o.projection, delta,
                                                      base_scale.noise_scale);
    if (smoothed > 0) ctx.info("free-form fits: {} points smoothed", smoothed);
  }
  io::WriteOptions wo;
  wo.ascii = o.ascii;
  io::write_point_cloud(o.out, out, wo);
  if (f) {
    const std::string curves = o.curves.empty() ? default_curves_path(o.out) : o.curves;
    try {
      io::write_curves(curves, f->curves, wo);
    } catch (...) {
      std::remove(o.out.c_str());
      throw;
    }
    ctx.info("wrote {} ({} points) and {}", o.out, out.size(), curves);
  } else {
    ctx.info("wrote {} ({} points)", o.out, out.size());
  }
}

}  // namespace

void register_denoise(CLI::App& app) {
  auto o = std::make_shared<DenoiseOptions>();
  CLI::App* cmd = app.add_subcommand("denoise", "Stage 4: outlier removal, denoising along the normals (equation "
                                                "3.1), normal optimisation and the projection onto the primitives "
                                                "that reconstruct applies; runs stage 3 first when IN has no "
                                                "is_feature property, and stages 1-2 when IN is raw points");
  cmd->add_option("IN", o->in, "Segmented points (PLY with int vertex property 'segment', with --primitives), or raw "
                               "points: then stages 1, 2 and 3 run first")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", o->out, "Denoised points with normals and labels")->required();
  cmd->add_option("--primitives", o->primitives, "primitives.json of the segments (stage 2 / synth schema)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--curves", o->curves, "Feature curves when stage 3 runs; default OUT_curves.ply");
  cmd->add_option("--graph-k", o->graph_k, "Neighbours of the kNN point graph (stage 3)")->capture_default_str();
  cmd->add_option("--segment-label", o->label, "Int vertex property holding the segment ids (e.g. patch)")
      ->capture_default_str();
  cmd->add_flag("--no-features", o->no_features, "Do not run stage 3 (no fixed feature points)");
  cmd->add_flag("--ascii", o->ascii, "PLY output: ascii instead of binary");
  auto fgroup = std::make_shared<ParamGroup>(cmd, "features", o->features, "features");
  auto dgroup = std::make_shared<ParamGroup>(cmd, "denoise", o->params);
  auto pgroup = std::make_shared<ParamGroup>(cmd, "projection", o->projection, "projection");
  const auto earlier = add_earlier_stage_flags(cmd, o->earlier);
  cmd->callback([o, fgroup, dgroup, pgroup, earlier] {
    exit_status() = run_guarded([&] { run(*o, *fgroup, *dgroup, *pgroup, earlier); });
  });
}

}  // namespace primrecon::cli
