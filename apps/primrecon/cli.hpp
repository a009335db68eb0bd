// Shared machinery of the primrecon subcommands: global options, the Context's log and
// progress sinks on stderr, Params <-> CLI flags / JSON config binding, exit codes.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/params.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace primrecon::cli {

struct GlobalOptions {
  int threads = 0;            // 0 = all cores
  std::uint64_t seed = 1;
  bool quiet = false;
  bool verbose = false;
  std::string config_path;    // --config FILE.json
};

// The options every subcommand shares, owned by main().
GlobalOptions& globals();

// Binds a Params struct's fields to flags `--<prefix>-<field>` (underscores become hyphens; no
// prefix: `--<field>`) on `cmd`, each with its help and its default. After parsing, apply() fills
// the fields that were not given on the command line from the JSON config's object `group`.
class ParamGroup {
 public:
  template <class Params>
  ParamGroup(CLI::App* cmd, std::string group, Params& params, std::string prefix = "")
      : ParamGroup(cmd, std::move(group), std::function<void(ParamVisitor&)>([&params](ParamVisitor& v) { params.visit(v); }),
                   std::move(prefix)) {}
  ParamGroup(CLI::App* cmd, std::string group, std::function<void(ParamVisitor&)> visit, std::string prefix);

  const std::string& group() const { return group_; }
  // Applies the config file's section (fields absent from the command line only).
  void apply(const nlohmann::json& config) const;
  // Current values, for reports.
  nlohmann::json to_json() const;

 private:
  std::string group_;
  std::function<void(ParamVisitor&)> visit_;
  std::vector<std::pair<std::string, CLI::Option*>> options_;
};

// Reads --config (or returns an empty object). Throws UsageError for unreadable or invalid JSON
// and for sections no subcommand knows (`known_groups`).
nlohmann::json load_config(const std::vector<std::string>& known_groups);

// A Context set up from the global options: thread count, seed, log and progress on stderr
// (a bar on a terminal, plain lines otherwise; nothing with --quiet), Ctrl-C cancels.
void configure_context(Context& ctx);

// Runs a subcommand body, turning exceptions into messages on stderr and exit codes.
int run_guarded(const std::function<void()>& body);

// UsageError unless the directory `path` would be written in exists: fail before minutes of work,
// not at the write.
void check_output_directory(const std::string& path);

// Subcommand bodies set this; main() returns it.
int& exit_status();

}  // namespace primrecon::cli
