// What `primrecon features` shares with `primrecon denoise`: reading a segmented point set and
// running stage 3 on it (cmd_features.cpp).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "cli.hpp"
#include "connectivity/connectivity.hpp"
#include "core/context.hpp"
#include "features/features.hpp"
#include "segmentation/segmentation.hpp"

#include <memory>

#include <string>
#include <vector>

namespace primrecon::cli {

// A segmented point set as stages 3 and 4 take it.
struct SegmentedInput {
  PointCloud cloud;                   // normals = primitive normals, oriented like the input's
  std::vector<Primitive> primitives;  // per segment id
  std::vector<double> rms;            // per segment id (length)
  std::vector<int> counts;            // per segment id
  std::vector<Edge> edges;            // symmetric kNN graph
  TriangleMesh base_surface;          // stage 1's Poisson surface when stages 1-2 ran here, else empty
  std::vector<char> wall_sheet;       // per segment id, when stages 1-2 ran here (SegmentationResult::wall_sheet)
};

// The parameters of stages 1 and 2, run when IN is raw points (flags --normals-*, --poisson-*,
// --rvd-*, --segment-*; config groups of the same names).
struct EarlierStages {
  ConnectivityParams stage1;
  DetectionParams stage2;
};
std::vector<std::shared_ptr<ParamGroup>> add_earlier_stage_flags(CLI::App* cmd, EarlierStages& p);

// IN: PLY with the int vertex property `label` (stored as "segment") and primitives_path:
// primitives.json; or raw points (no such property, no primitives_path, label "segment"): then
// stages 1 and 2 run first and the point graph is stage 1's. InputError / UsageError with what to
// give instead.
SegmentedInput load_segmented(Context& ctx, const std::string& in, const std::string& primitives_path, int graph_k,
                              const std::string& label, const EarlierStages& earlier);
FeatureResult run_features(Context& ctx, const SegmentedInput& s, const FeatureParams& p);
std::string default_curves_path(const std::string& out);

}  // namespace primrecon::cli
