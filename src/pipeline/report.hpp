// What `reconstruct` tells its user: primitives.json, report.json and the one-screen summary.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "pipeline/pipeline.hpp"

#include <nlohmann/json.hpp>

#include <string>

namespace primrecon {

// {"primitives": [{"id", "type", "origin", "axis", "radius", "angle", "points", "rms"}]}, the
// schema of the ground-truth folders (docs/ground-truth.md).
nlohmann::json primitives_json(const std::vector<Primitive>& primitives, const std::vector<int>& points,
                               const std::vector<double>& rms);

// Stage times T1–T5 (paper §3.5), counts, repairs, warnings and the stages' diagnostics.
nlohmann::json pipeline_report(const PipelineResult& r);

// A few lines for the terminal.
std::string pipeline_summary(const PipelineResult& r, const std::string& mesh_path, double peak_memory_mb);

}  // namespace primrecon
