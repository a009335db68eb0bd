// Each subcommand lives in cmd_<name>.cpp and registers itself on the app here.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <CLI/CLI.hpp>

namespace primrecon::cli {

// Registration functions, one per subcommand (cmd_<name>.cpp).
void register_info(CLI::App& app);
void register_convert(CLI::App& app);
void register_normalize(CLI::App& app);
void register_normals(CLI::App& app);
void register_poisson(CLI::App& app);
void register_rvd(CLI::App& app);
void register_connectivity(CLI::App& app);
void register_features(CLI::App& app);
void register_denoise(CLI::App& app);
void register_synth(CLI::App& app);
void register_eval(CLI::App& app);
void register_reconstruct(CLI::App& app);
void register_segment(CLI::App& app);

}  // namespace primrecon::cli
