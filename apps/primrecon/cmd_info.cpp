// `primrecon info FILE`: what a point cloud or mesh file holds, and what is wrong with it.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "cli.hpp"
#include "commands.hpp"

#include "core/mesh_topology.hpp"
#include "io/io.hpp"
#include "spatial/kdtree.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>

namespace primrecon::cli {

namespace {

constexpr int spacing_k = 6;

struct InfoOptions {
  std::string path;
  bool json = false;
  bool drop_invalid = false;
};

std::vector<std::string> keys(const auto& map) {
  std::vector<std::string> k;
  for (const auto& [name, v] : map) k.push_back(name);
  return k;
}

const char* format_name(io::Format f) {
  switch (f) {
    case io::Format::ply: return "ply";
    case io::Format::xyz: return "xyz";
    case io::Format::off: return "off";
    case io::Format::obj: return "obj";
    case io::Format::stl: return "stl";
  }
  return "?";
}

void run_info(const InfoOptions& o) {
  load_config({});
  Context ctx;
  configure_context(ctx);
  const io::Format format = io::format_from_path(o.path);
  io::ReadOptions ro;
  ro.drop_invalid = o.drop_invalid;
  io::ReadReport report;
  const TriangleMesh m = io::read_mesh(o.path, ro, &report);
  const Box3 box = bounding_box(m.vertices);
  nlohmann::json j;
  j["file"] = o.path;
  j["format"] = format_name(format);
  j["points"] = m.vertices.size();
  j["faces"] = m.faces.size();
  j["bbox_min"] = {box.min.x(), box.min.y(), box.min.z()};
  j["bbox_max"] = {box.max.x(), box.max.y(), box.max.z()};
  j["diagonal"] = box.diagonal();
  j["spacing_k"] = spacing_k;
  j["spacing"] = m.vertices.size() >= 2 ? nlohmann::json(average_spacing(ctx, m.vertices, spacing_k)) : nlohmann::json();
  j["normals"] = !m.vertex_normals.empty();
  j["colors"] = !m.vertex_colors.empty();
  j["labels"] = keys(m.vertex_labels);
  j["scalars"] = keys(m.vertex_scalars);
  j["face_labels"] = keys(m.face_labels);
  j["duplicate_points"] = count_duplicate_points(m.vertices);
  j["invalid_points_dropped"] = report.dropped_invalid_points;
  j["faces_dropped"] = report.dropped_faces;
  if (format == io::Format::stl) j["merged_vertices"] = report.merged_vertices;
  if (!m.faces.empty()) {
    const MeshTopology t = mesh_topology(m);
    j["mesh"] = {{"edges", t.edges},
                 {"boundary_edges", t.boundary_edges},
                 {"non_manifold_edges", t.non_manifold_edges},
                 {"non_manifold_vertices", t.non_manifold_vertices},
                 {"inconsistently_oriented_edges", t.inconsistent_edges},
                 {"degenerate_faces", t.degenerate_faces},
                 {"duplicate_faces", t.duplicate_faces},
                 {"isolated_vertices", t.isolated_vertices},
                 {"components", t.components},
                 {"closed_manifold", t.closed_manifold()}};
  }
  if (o.json) {
    std::printf("%s\n", j.dump(2).c_str());
    return;
  }
  const auto list = [](const nlohmann::json& a) {
    return a.empty() ? std::string("none") : fmt::format("{}", fmt::join(a.get<std::vector<std::string>>(), ", "));
  };
  std::string s;
  s += fmt::format("file:               {}\nformat:             {}\n", o.path, format_name(format));
  s += fmt::format("points:             {}\nfaces:              {}\n", m.vertices.size(), m.faces.size());
  s += fmt::format("bounding box:       ({:.6g}, {:.6g}, {:.6g}) .. ({:.6g}, {:.6g}, {:.6g})\n", box.min.x(), box.min.y(),
                   box.min.z(), box.max.x(), box.max.y(), box.max.z());
  s += fmt::format("diagonal:           {:.6g}\n", box.diagonal());
  if (j["spacing"].is_null()) s += fmt::format("spacing (k={}):      n/a (fewer than 2 points)\n", spacing_k);
  else s += fmt::format("spacing (k={}):      {:.6g} (mean distance to the {} nearest points)\n", spacing_k,
                        j["spacing"].get<double>(), spacing_k);
  s += fmt::format("normals:            {}\ncolors:             {}\n", m.vertex_normals.empty() ? "no" : "yes",
                   m.vertex_colors.empty() ? "no" : "yes");
  s += fmt::format("labels:             {}\nscalars:            {}\n", list(j["labels"]), list(j["scalars"]));
  if (!m.face_labels.empty()) s += fmt::format("face labels:        {}\n", list(j["face_labels"]));
  s += fmt::format("duplicate points:   {} (exactly equal to an earlier point)\n", j["duplicate_points"].get<std::size_t>());
  s += fmt::format("invalid points:     {} dropped (NaN/inf; an error unless --drop-invalid)\n",
                   report.dropped_invalid_points);
  if (report.dropped_faces) s += fmt::format("faces dropped:      {} (used an invalid point)\n", report.dropped_faces);
  if (format == io::Format::stl) s += fmt::format("merged vertices:    {} (coincident STL corners)\n", report.merged_vertices);
  if (j.contains("mesh")) {
    const auto& t = j["mesh"];
    s += fmt::format("edges:              {}\nboundary edges:     {}\nnon-manifold edges: {}\n", t["edges"].get<std::size_t>(),
                     t["boundary_edges"].get<std::size_t>(), t["non_manifold_edges"].get<std::size_t>());
    s += fmt::format("non-manifold verts: {}\ninconsistent edges: {} (faces disagree on orientation)\n",
                     t["non_manifold_vertices"].get<std::size_t>(), t["inconsistently_oriented_edges"].get<std::size_t>());
    s += fmt::format("degenerate faces:   {}\nduplicate faces:    {}\nisolated vertices:  {}\ncomponents:         {}\n",
                     t["degenerate_faces"].get<std::size_t>(), t["duplicate_faces"].get<std::size_t>(),
                     t["isolated_vertices"].get<std::size_t>(), t["components"].get<std::size_t>());
    s += fmt::format("closed manifold:    {}\n", t["closed_manifold"].get<bool>() ? "yes" : "no");
  }
  std::fputs(s.c_str(), stdout);
}

}  // namespace

void register_info(CLI::App& app) {
  auto o = std::make_shared<InfoOptions>();
  CLI::App* cmd = app.add_subcommand("info", "Describe a point cloud or mesh file: counts, bounding box, spacing, "
                                             "attributes, duplicates, and for meshes boundary/non-manifold edges and "
                                             "components");
  cmd->add_option("FILE", o->path, "Input file (" + io::supported_extensions() + ")")->required();
  cmd->add_flag("--json", o->json, "Print a JSON object instead of text (default: off)")->capture_default_str();
  cmd->add_flag("--drop-invalid", o->drop_invalid, "Drop points with NaN/inf coordinates (and their faces) instead "
                                                   "of failing; the count is reported (default: off, such points are an error)")->capture_default_str();
  cmd->callback([o] { exit_status() = run_guarded([&] { run_info(*o); }); });
}

}  // namespace primrecon::cli
