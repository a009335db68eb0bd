// `primrecon synth PART|FILE -o DIR`: a ground-truth folder from a built-in part, a STEP/BREP
// file or a triangle mesh (docs/ground-truth.md).
// SPDX-License-Identifier: GPL-3.0-or-later
#include "cli.hpp"
#include "commands.hpp"

#include "core/errors.hpp"
#include "io/io.hpp"
#include "synth/synth.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <filesystem>

namespace primrecon::cli {

namespace {

struct SynthOptions {
  std::string input;
  std::string output;
  bool variant = false;
  bool list = false;
  std::vector<std::string> set;
  synth::SynthParams params;
  std::shared_ptr<ParamGroup> group;
};

std::string lower_extension(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return e;
}

void print_list() {
  for (const synth::PartSpec& s : synth::part_library()) {
    std::printf("%s: %s\n", s.name.c_str(), s.description.c_str());
    for (const synth::PartParameter& p : s.params)
      std::printf("    %-14s %-8g [%g, %g]  %s\n", p.name.c_str(), p.value, p.min, p.max, p.help.c_str());
  }
}

void run_synth(SynthOptions& o) {
  if (o.list) {
    print_list();
    return;
  }
  if (o.input.empty()) throw UsageError("give a part name (see --list) or a STEP/BREP/mesh file");
  if (o.output.empty()) throw UsageError("-o DIR is required");
  const nlohmann::json config = load_config({"synth"});
  o.group->apply(config);
  Context ctx;
  configure_context(ctx);
  const auto start = std::chrono::steady_clock::now();

  synth::GroundTruth gt;
  const std::string ext = lower_extension(o.input);
  if (const synth::PartSpec* spec = synth::find_part(o.input)) {
    std::map<std::string, double> values = synth::part_parameters(*spec, o.variant, ctx.seed);
    for (const std::string& kv : o.set) {
      const auto eq = kv.find('=');
      if (eq == std::string::npos) throw UsageError("--set expects NAME=VALUE, got '" + kv + "'");
      const std::string key = kv.substr(0, eq);
      if (!values.count(key)) throw UsageError("part " + spec->name + " has no parameter '" + key + "' (see --list)");
      try {
        values[key] = std::stod(kv.substr(eq + 1));
      } catch (const std::exception&) {
        throw UsageError("--set " + kv + ": the value is not a number");
      }
    }
    gt = synth::synthesize_part(ctx, spec->name, values, o.params);
  } else if (!o.set.empty()) {
    throw UsageError("--set applies to built-in parts only");
  } else if (ext == ".step" || ext == ".stp" || ext == ".brep") {
    gt = synth::synthesize_brep(ctx, o.input, o.params);
  } else if (std::filesystem::exists(o.input)) {
    io::format_from_path(o.input);  // UsageError naming the supported extensions
    gt = synth::synthesize_mesh(ctx, o.input, o.params);
  } else {
    throw UsageError("'" + o.input + "' is neither a built-in part (see --list) nor an existing file");
  }
  std::vector<synth::PerturbedCopy> copies;
  if (o.params.perturbed) copies = synth::perturbed_copies(ctx, gt, o.params);
  synth::write_ground_truth(o.output, gt, copies);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  std::size_t prims = 0;
  for (const auto& f : gt.faces) prims += f.primitive.has_value();
  std::printf("%s (%s): %zu faces (%zu with exact primitive), %zu triangles, %zu points, %zu sharp segments, "
              "%zu sharp points, %zu perturbed copies -> %s in %.2f s\n",
              gt.name.c_str(), gt.source.c_str(), gt.faces.size(), prims, gt.mesh.faces.size(), gt.points.size(),
              gt.sharp_edges.edges.size(), gt.sharp_points.size(), copies.size(), o.output.c_str(), seconds);
  if (gt.fallback_faces > 0)
    ctx.warn("{} analytic faces: parameters not recovered exactly; typed but left out of primitives.json",
             gt.fallback_faces);
}

}  // namespace

void register_synth(CLI::App& app) {
  auto o = std::make_shared<SynthOptions>();
  CLI::App* cmd = app.add_subcommand("synth", "Make a ground-truth folder (mesh, exact samples, primitives, sharp "
                                              "edges, noisy/non-uniform/sparse/outlier copies) from a built-in "
                                              "part, a STEP/BREP file or a triangle mesh");
  cmd->add_option("INPUT", o->input, "Built-in part name (see --list), .step/.stp/.brep file, or mesh (" +
                                         io::supported_extensions() + ")");
  cmd->add_option("-o,--output", o->output, "Output folder (created; existing files are replaced)");
  cmd->add_flag("--variant", o->variant, "Draw the part's parameters from --seed instead of using the defaults");
  cmd->add_option("--set", o->set, "Set a part parameter, NAME=VALUE (repeatable)");
  cmd->add_flag("--list", o->list, "List the built-in parts and their parameters");
  o->group = std::make_shared<ParamGroup>(cmd, "synth", o->params);
  cmd->callback([o] { exit_status() = run_guarded([&] { run_synth(*o); }); });
}

}  // namespace primrecon::cli
