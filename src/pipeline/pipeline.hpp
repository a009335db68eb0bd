// The whole method (paper §2.3): raw points in; point graph, primitives, feature curves,
// denoised points and the reconstructed mesh out. The only module that depends on several stages.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "connectivity/connectivity.hpp"
#include "core/context.hpp"
#include "core/types.hpp"
#include "denoise/denoise.hpp"
#include "features/features.hpp"
#include "reconstruction/reconstruction.hpp"
#include "pipeline/projection.hpp"
#include "pipeline/untangle.hpp"
#include "segmentation/segmentation.hpp"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace primrecon {

// Stage 4's defaults in the pipeline: DenoiseParams' with the free-form fallback on (R = 10δ), and a
// patch approximating once 5 % of its fits are off it (docs/method.md "Free-form move margin": with
// the move margin 0 it lifts fandisk's mesh F1 at 0.5 % 0.9898 -> 0.9908, every part of the 16 >= 0.99).
inline DenoiseParams pipeline_denoise_defaults() {
  DenoiseParams d;
  d.freeform_radius = 10.0;
  d.freeform_min_fraction = 0.05;
  return d;
}

// Stage 2's defaults in the pipeline: DetectionParams' own, so the coaxial snap is off here while
// `primrecon segment` snaps (docs/method.md "Coaxial snap"). With it on and stage 4's free-form move
// margin 0 (ff14) both, anchor_dense at 1 % loses its reversed bore again (no inverted shell found,
// two surface retries: F1 0.8298, 60 crossing pairs; either one alone 0.890-0.895, closed, none);
// the margin keeps fandisk and freeform at 0.5 % at F1 0.990 / 0.991, the snap would add 0.012 EF1.
inline DetectionParams pipeline_detection_defaults() { return DetectionParams{}; }

struct PipelineParams {
  ConnectivityParams connectivity;   // T1
  DetectionParams detection = pipeline_detection_defaults();  // T2
  FeatureParams features;            // T3
  // T4. The free-form fallback (denoise freeform_radius) is on in the pipeline, where the projection
  // smooths its points (ProjectionParams::freeform_smooth_radius); `primrecon denoise` starts from the same defaults.
  DenoiseParams denoise = pipeline_denoise_defaults();
  ProjectionParams projection;       // T4, last step
  ReconstructionParams reconstruction;  // T5
  UntangleParams untangle;           // T5, last step
};

struct PipelineTimes {
  double t1 = 0, t2 = 0, t3 = 0, t4 = 0, t5 = 0, total = 0;  // seconds, as in the paper's §3.5
};

// The process's resident-memory high-water mark (MB) at the end of each stage: the stage whose
// value first reaches the final peak is the one that needed it.
struct PipelinePeakMemory {
  double t1 = 0, t2 = 0, t3 = 0, t4 = 0, t5 = 0;
};

struct PipelineResult {
  // Denoised input points followed by the feature points, in the input frame: normals; labels
  // "segment" (-1 none), "primitive_type" (-1 none), "is_feature", "source_index" (-1 for feature
  // points).
  PointCloud points;
  TriangleMesh mesh;                 // stage 5's mesh on `points` (vertex label "point" indexes them)
  CurveNetwork feature_curves;       // input frame
  std::vector<Primitive> primitives; // per segment, input frame
  std::vector<int> segment_size;
  std::vector<double> segment_rms;   // input length units
  double spacing = 0;                // δ of the input, input length units
  PipelineTimes times;
  PipelineTimes cpu_times;  // process CPU seconds (user + sys, all threads) per stage: comparable under load
  PipelinePeakMemory peak_memory_mb;
  std::vector<std::string> warnings;
  nlohmann::json diagnostics;        // per stage, for report.json
};

// Throws InputError for unusable input (fewer than 10 points, non-finite coordinates),
// Cancelled through the Context's progress callback.
PipelineResult run_pipeline(Context& ctx, const PointCloud& raw, const PipelineParams& params);

// Transforms a primitive by x -> (x - center) * scale (scale > 0) or its inverse.
Primitive transform(const Primitive& p, const Vec3& center, double scale);
Primitive inverse_transform(const Primitive& p, const Vec3& center, double scale);

}  // namespace primrecon
