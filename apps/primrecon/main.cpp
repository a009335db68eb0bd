// primrecon: command-line front end. Exit codes: 0 success, 2 usage, 3 bad input,
// 4 internal error, 5 cancelled.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "cli.hpp"
#include "commands.hpp"

#include "core/errors.hpp"

#include <cstdio>

int main(int argc, char** argv) {
  using namespace primrecon;
  CLI::App app{"primrecon: feature-preserving surface reconstruction of CAD parts from point clouds"};
  app.set_version_flag("--version", "primrecon " PRIMRECON_VERSION);
  app.require_subcommand(1);
  auto& g = cli::globals();
  app.add_option("--threads", g.threads, "Worker threads (0 = all cores)")->capture_default_str();
  app.add_option("--seed", g.seed, "Seed of every random choice; the same seed gives the same output")->capture_default_str();
  app.add_flag("--quiet,-q", g.quiet, "Print only warnings and errors; no progress");
  app.add_flag("--verbose,-v", g.verbose, "Print debug messages");
  app.add_option("--config", g.config_path, "JSON file of parameter groups, e.g. {\"poisson\": {\"depth\": 9}}; "
                 "command-line flags take precedence")->check(CLI::ExistingFile);
  app.fallthrough();  // global options may follow the subcommand
  cli::register_info(app);
  cli::register_normals(app);
  cli::register_poisson(app);
  cli::register_rvd(app);
  cli::register_connectivity(app);
  cli::register_convert(app);
  cli::register_normalize(app);
  cli::register_features(app);
  cli::register_denoise(app);
  cli::register_synth(app);
  cli::register_eval(app);
  cli::register_reconstruct(app);
  cli::register_segment(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return int(ExitCode::usage);
  }
  return cli::exit_status();
}
