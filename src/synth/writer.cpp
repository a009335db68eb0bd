// The ground-truth folder: the contract between `primrecon synth` and `primrecon eval`
// (docs/ground-truth.md).
// SPDX-License-Identifier: GPL-3.0-or-later
#include "synth/synth.hpp"

#include "core/errors.hpp"
#include "io/io.hpp"

#include <filesystem>
#include <fstream>

namespace primrecon::synth {

namespace {

nlohmann::json vec(const Vec3& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }

// Atomic like the io writers: a failure never leaves a half-written file.
void write_json(const std::filesystem::path& path, const nlohmann::json& j) {
  const std::filesystem::path tmp = path.string() + ".tmp-synth";
  {
    std::ofstream out(tmp);
    out << j.dump(2) << '\n';
    if (!out) throw InputError("cannot write " + tmp.string());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw InputError("cannot write " + path.string());
  }
}

nlohmann::json primitive_json(const FaceInfo& f) {
  const Primitive& p = *f.primitive;
  nlohmann::json j = {{"id", f.id}, {"type", to_string(p.type)}, {"origin", vec(p.origin)}, {"axis", vec(p.axis)},
                      {"radius", p.radius}, {"angle", p.angle}};
  return j;
}

}  // namespace

nlohmann::json write_ground_truth(const std::string& dir, const GroundTruth& gt,
                                  const std::vector<PerturbedCopy>& copies) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) throw InputError("cannot create the output folder " + dir);
  const fs::path root(dir);

  nlohmann::json files = nlohmann::json::object();
  auto put = [&](const std::string& key, const std::string& file) {
    files[key] = file;
    return (root / file).string();
  };
  io::write_mesh(put("mesh", "mesh.ply"), gt.mesh);
  io::write_point_cloud(put("points", "points.ply"), gt.points);
  nlohmann::json prims = nlohmann::json::array();
  for (const FaceInfo& f : gt.faces)
    if (f.primitive) prims.push_back(primitive_json(f));
  write_json(put("primitives", "primitives.json"), {{"primitives", prims}});
  io::write_curves(put("sharp_edges", "sharp_edges.ply"), gt.sharp_edges);
  io::write_point_cloud(put("sharp_points", "sharp_points.ply"), gt.sharp_points);
  for (const PerturbedCopy& c : copies) io::write_point_cloud(put(c.name, c.name + ".ply"), c.cloud);

  nlohmann::json faces = nlohmann::json::array();
  for (const FaceInfo& f : gt.faces) {
    nlohmann::json j = {{"id", f.id}, {"type", to_string(f.type)}};
    if (f.primitive) j["residual"] = f.fit_residual;
    faces.push_back(j);
  }
  nlohmann::json part = {
      {"name", gt.name},
      {"source", gt.source},
      {"params", gt.part_params},
      {"seed", gt.seed},
      {"normalization", {{"center", vec(gt.normalization.center)}, {"scale", gt.normalization.scale}}},
      {"diagonal", gt.diagonal},
      {"points", gt.points.size()},
      {"faces", faces},
      {"files", files},
      {"counts",
       {{"mesh_vertices", gt.mesh.vertices.size()},
        {"mesh_triangles", gt.mesh.faces.size()},
        {"primitives", prims.size()},
        {"sharp_edge_segments", gt.sharp_edges.edges.size()},
        {"sharp_points", gt.sharp_points.size()}}},
      {"diagnostics",
       {{"max_projection_distance", gt.max_projection_distance},
        {"normals_disagreeing_with_tessellation", gt.normals_disagreeing},
        {"analytic_faces_without_parameters", gt.fallback_faces}}},
  };
  // part.json last: its presence marks a complete folder.
  write_json(root / "part.json", part);
  return part;
}

}  // namespace primrecon::synth
