// The metric structs as JSON objects, for `primrecon eval --json` and the benchmarks.
// Non-finite values (a missing edge set, an undefined mean) become null.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "eval/mesh_metrics.hpp"
#include "eval/mesh_validity.hpp"
#include "eval/point_metrics.hpp"
#include "eval/segmentation_metrics.hpp"

#include <nlohmann/json.hpp>

namespace primrecon {

nlohmann::json to_json(const FScore& s);
nlohmann::json to_json(const MeshMetrics& m);
nlohmann::json to_json(const MeshValidity& v);
nlohmann::json to_json(const PointCloudMetrics& m);
nlohmann::json to_json(const FeatureMetrics& m);
nlohmann::json to_json(const SegmentationMetrics& m);

}  // namespace primrecon
