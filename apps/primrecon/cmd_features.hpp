// What `primrecon features` shares with `primrecon denoise`: reading a segmented point set and
// running stage 3 on it (cmd_features.cpp).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "features/features.hpp"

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
};

// IN: PLY with the int vertex property `label` (stored as "segment"); primitives_path:
// primitives.json. InputError / UsageError with what to give instead.
SegmentedInput load_segmented(Context& ctx, const std::string& in, const std::string& primitives_path, int graph_k,
                              const std::string& label = "segment");
FeatureResult run_features(Context& ctx, const SegmentedInput& s, const FeatureParams& p);
std::string default_curves_path(const std::string& out);

}  // namespace primrecon::cli
