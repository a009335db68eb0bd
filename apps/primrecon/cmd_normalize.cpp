// `primrecon normalize IN OUT`: the paper's convention (bounding box centred at the origin,
// longest side 1). The transform goes to OUT.json so results can be mapped back.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "cli.hpp"
#include "commands.hpp"

#include "core/normalize.hpp"
#include "io/io.hpp"

#include <nlohmann/json.hpp>

#include <cstdio>

namespace primrecon::cli {

namespace {

struct NormalizeOptions {
  std::string in, out;
  bool ascii = false;
  bool drop_invalid = false;
};

void run_normalize(const NormalizeOptions& o) {
  load_config({});
  Context ctx;
  configure_context(ctx);
  io::format_from_path(o.out);
  io::ReadOptions ro;
  ro.drop_invalid = o.drop_invalid;
  io::ReadReport report;
  TriangleMesh m = io::read_mesh(o.in, ro, &report);
  if (report.dropped_invalid_points)
    ctx.warn("{}: dropped {} points with NaN/inf coordinates", o.in, report.dropped_invalid_points);
  const Normalization n = normalization_for(bounding_box(m.vertices));
  apply(n, m);
  nlohmann::json t;
  t["input"] = o.in;
  t["output"] = o.out;
  t["convention"] = "normalised = (original - center) * scale; original = normalised / scale + center";
  t["center"] = {n.center.x(), n.center.y(), n.center.z()};
  t["scale"] = n.scale;
  io::WriteOptions wo;
  wo.ascii = o.ascii;
  io::write_mesh(o.out, m, wo);
  try {
    io::write_text(o.out + ".json", t.dump(2) + "\n");
  } catch (...) {
    std::remove(o.out.c_str());  // no output without its transform
    throw;
  }
  ctx.info("wrote {} and {}.json (scale {}, center {} {} {})", o.out, o.out, n.scale, n.center.x(), n.center.y(),
           n.center.z());
}

}  // namespace

void register_normalize(CLI::App& app) {
  auto o = std::make_shared<NormalizeOptions>();
  CLI::App* cmd = app.add_subcommand("normalize", "Centre the bounding box at the origin and scale its longest side "
                                                  "to 1 (the paper's convention); the transform is written to "
                                                  "OUT.json");
  cmd->add_option("IN", o->in, "Input file")->required();
  cmd->add_option("OUT", o->out, "Output file (format from the extension); OUT.json receives center and scale")->required();
  cmd->add_flag("--ascii", o->ascii, "PLY output: ascii instead of binary little-endian (default: off, binary)")->capture_default_str();
  cmd->add_flag("--drop-invalid", o->drop_invalid, "Drop points with NaN/inf coordinates instead of failing (default: off)")
      ->capture_default_str();
  cmd->callback([o] { exit_status() = run_guarded([&] { run_normalize(*o); }); });
}

}  // namespace primrecon::cli
