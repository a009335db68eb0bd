// `primrecon convert IN OUT`: between formats, keeping faces and attributes the target can hold.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "cli.hpp"
#include "commands.hpp"

#include "io/io.hpp"

namespace primrecon::cli {

namespace {

struct ConvertOptions {
  std::string in, out;
  bool ascii = false;
  bool single = false;
  bool drop_invalid = false;
};

void run_convert(const ConvertOptions& o) {
  load_config({});
  Context ctx;
  configure_context(ctx);
  io::format_from_path(o.out);  // an unknown output extension fails before reading
  io::ReadOptions ro;
  ro.drop_invalid = o.drop_invalid;
  io::ReadReport report;
  const TriangleMesh m = io::read_mesh(o.in, ro, &report);
  if (report.dropped_invalid_points)
    ctx.warn("{}: dropped {} points with NaN/inf coordinates and {} faces using them", o.in,
             report.dropped_invalid_points, report.dropped_faces);
  io::WriteOptions wo;
  wo.ascii = o.ascii;
  wo.single_precision = o.single;
  io::write_mesh(o.out, m, wo);
  ctx.info("wrote {}: {} points, {} faces", o.out, m.vertices.size(), m.faces.size());
}

}  // namespace

void register_convert(CLI::App& app) {
  auto o = std::make_shared<ConvertOptions>();
  CLI::App* cmd = app.add_subcommand("convert", "Convert a point cloud or mesh between formats (" +
                                                    io::supported_extensions() + "; STL is read-only)");
  cmd->add_option("IN", o->in, "Input file")->required();
  cmd->add_option("OUT", o->out, "Output file; the format follows the extension; written atomically")->required();
  cmd->add_flag("--ascii", o->ascii, "PLY output: ascii instead of binary little-endian (default: off, binary)")->capture_default_str();
  cmd->add_flag("--float", o->single, "PLY output: float instead of double coordinates (default: off, double)")->capture_default_str();
  cmd->add_flag("--drop-invalid", o->drop_invalid, "Drop points with NaN/inf coordinates (and their faces) instead "
                                                   "of failing (default: off, such points are an error)")->capture_default_str();
  cmd->callback([o] { exit_status() = run_guarded([&] { run_convert(*o); }); });
}

}  // namespace primrecon::cli
