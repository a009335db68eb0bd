// SPDX-License-Identifier: GPL-3.0-or-later
// The only file that includes Open3D (it injects compile definitions and is slow to parse).
#include "poisson/screened_poisson.hpp"

#include "core/errors.hpp"
#include "core/normalize.hpp"

#include <open3d/geometry/PointCloud.h>
#include <open3d/geometry/TriangleMesh.h>
#include <open3d/utility/Logging.h>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include <unistd.h>

namespace primrecon {

void PoissonParams::visit(ParamVisitor& v) {
  v.field("depth", depth, "octree depth: 2^depth cells along the bounding cube (default 8)");
  v.field("scale", scale, "bounding cube size / points' bounding box (default 1.1)");
  v.field("linear_fit", linear_fit, "place iso-vertices by linear interpolation (default true)");
  v.field("trim_quantile", trim_quantile,
          "drop vertices whose density is below this quantile, in [0,1); 0 keeps the surface closed (default 0)");
  v.field("min_component_area", min_component_area,
          "drop components smaller than this fraction of the largest one's area (default 0.01)");
  v.field("threads", threads, "solver threads; 0 = the global thread count (default 1: the solver's pool spins)");
}

namespace {

void check(const PointCloud& cloud, const PoissonParams& p) {
  if (p.threads < 0) throw UsageError(fmt::format("poisson: threads must be >= 0 (got {})", p.threads));
  if (p.depth < 1 || p.depth > 14) throw UsageError(fmt::format("poisson: depth must be in [1, 14] (got {})", p.depth));
  if (!(p.scale >= 1.0)) throw UsageError(fmt::format("poisson: scale must be >= 1 (got {})", p.scale));
  if (!(p.trim_quantile >= 0 && p.trim_quantile < 1))
    throw UsageError(fmt::format("poisson: trim_quantile must be in [0, 1) (got {})", p.trim_quantile));
  if (!(p.min_component_area >= 0 && p.min_component_area <= 1))
    throw UsageError(fmt::format("poisson: min_component_area must be in [0, 1] (got {})", p.min_component_area));
  if (cloud.size() < 3) throw InputError(fmt::format("poisson: needs at least 3 points, got {}", cloud.size()));
  if (cloud.normals.size() != cloud.size())
    throw InputError("poisson: the points have no normals (estimate them first, e.g. `primrecon normals`)");
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (!cloud.positions[i].allFinite()) throw InputError(fmt::format("poisson: point {} is not finite", i));
    if (!cloud.normals[i].allFinite() || cloud.normals[i].norm() < 1e-12)
      throw InputError(fmt::format("poisson: the normal of point {} is zero or not finite", i));
  }
}

// Open3D's copy of PoissonRecon writes its warnings ("bad average roots: N", "Found bad data")
// straight to the console, past Open3D's verbosity level; the library must print nothing. While
// the solver runs, the process's stdout and stderr descriptors point at a temporary file, whose
// lines then go to the logger. Descriptors are process-wide: a mutex serialises the captures,
// and whatever another thread prints meanwhile reaches the log instead of the console, not the
// void. If a descriptor cannot be redirected, nothing is captured (output passes through).
class ConsoleCapture {
 public:
  ConsoleCapture() : lock_(mutex()) {
    file_ = std::tmpfile();
    if (!file_) return;
    flush_all();
    saved_out_ = ::dup(STDOUT_FILENO);
    saved_err_ = ::dup(STDERR_FILENO);
    if (saved_out_ < 0 || saved_err_ < 0 || ::dup2(::fileno(file_), STDOUT_FILENO) < 0 ||
        ::dup2(::fileno(file_), STDERR_FILENO) < 0)
      restore();
  }
  ConsoleCapture(const ConsoleCapture&) = delete;
  ConsoleCapture& operator=(const ConsoleCapture&) = delete;
  ~ConsoleCapture() {
    restore();
    if (file_) std::fclose(file_);
  }

  // Restores the console and returns what was written meanwhile.
  std::string finish() {
    restore();
    std::string text;
    if (!file_) return text;
    std::rewind(file_);
    char buf[4096];
    for (std::size_t got; (got = std::fread(buf, 1, sizeof buf, file_)) > 0;) text.append(buf, got);
    return text;
  }

 private:
  static std::mutex& mutex() {
    static std::mutex m;
    return m;
  }
  static void flush_all() {
    std::cout.flush();
    std::cerr.flush();
    std::fflush(stdout);
    std::fflush(stderr);
  }
  void restore() {
    if (saved_out_ < 0 && saved_err_ < 0) return;
    flush_all();
    if (saved_out_ >= 0) ::dup2(saved_out_, STDOUT_FILENO), ::close(saved_out_);
    if (saved_err_ >= 0) ::dup2(saved_err_, STDERR_FILENO), ::close(saved_err_);
    saved_out_ = saved_err_ = -1;
  }

  std::lock_guard<std::mutex> lock_;
  std::FILE* file_ = nullptr;
  int saved_out_ = -1, saved_err_ = -1;
};

// PoissonRecon's notes are numerical remarks (ambiguous iso-crossings), not problems of the
// user's data that the diagnostics do not already show: debug level, one line each.
void log_solver_output(Context& ctx, const std::string& text) {
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    if (!line.empty()) ctx.debug("poisson (PoissonRecon): {}", line);
  }
}

double signed_volume(const TriangleMesh& m) {
  double v = 0;
  for (const Triangle& f : m.faces)
    v += m.vertices[std::size_t(f[0])].dot(m.vertices[std::size_t(f[1])].cross(m.vertices[std::size_t(f[2])]));
  return v / 6.0;
}

double triangle_area(const TriangleMesh& m, const Triangle& f) {
  const Vec3& a = m.vertices[std::size_t(f[0])];
  return 0.5 * (m.vertices[std::size_t(f[1])] - a).cross(m.vertices[std::size_t(f[2])] - a).norm();
}

// Keeps the faces with keep[f], then drops the vertices no face uses (attributes follow).
std::size_t compact(TriangleMesh& m, const std::vector<bool>& keep_face, std::vector<double>& density) {
  std::vector<Triangle> faces;
  for (std::size_t f = 0; f < m.faces.size(); ++f)
    if (keep_face[f]) faces.push_back(m.faces[f]);
  std::vector<int> remap(m.vertices.size(), -1);
  for (const Triangle& f : faces)
    for (int v : f) remap[std::size_t(v)] = 0;
  std::vector<Vec3> verts, normals;
  std::vector<double> dens;
  std::size_t dropped = 0;
  for (std::size_t v = 0; v < m.vertices.size(); ++v) {
    if (remap[v] < 0) {
      ++dropped;
      continue;
    }
    remap[v] = int(verts.size());
    verts.push_back(m.vertices[v]);
    dens.push_back(density[v]);
  }
  for (Triangle& f : faces)
    for (int& v : f) v = remap[std::size_t(v)];
  m.vertices = std::move(verts);
  m.faces = std::move(faces);
  density = std::move(dens);
  return dropped;
}

}  // namespace

PoissonResult screened_poisson(Context& ctx, const PointCloud& cloud, const PoissonParams& params) {
  check(cloud, params);
  const auto t0 = std::chrono::steady_clock::now();
  PoissonResult r;
  auto& d = r.diagnostics;
  d.input_points = cloud.size();
  ctx.report("poisson", 0.0);

  // PoissonRecon works in single precision: solve in the normalised frame so that far-off
  // coordinates do not lose digits.
  const Normalization norm = normalization_for(bounding_box(cloud.positions));
  open3d::geometry::PointCloud pcd;
  pcd.points_.reserve(cloud.size());
  pcd.normals_.reserve(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    pcd.points_.push_back(norm.apply(cloud.positions[i]));
    pcd.normals_.push_back(cloud.normals[i].normalized());
  }
  // Open3D's default (-1) uses every hardware thread whatever else runs; pin it.
  const int ctx_threads = ctx.threads() > 0 ? ctx.threads() : int(std::max(1u, std::thread::hardware_concurrency()));
  d.threads = params.threads > 0 ? std::min(params.threads, ctx_threads) : ctx_threads;
  open3d::utility::SetVerbosityLevel(open3d::utility::VerbosityLevel::Error);  // the library prints nothing
  std::shared_ptr<open3d::geometry::TriangleMesh> o3d_mesh;
  std::vector<double> o3d_density;
  {
    ConsoleCapture capture;
    std::tie(o3d_mesh, o3d_density) = open3d::geometry::TriangleMesh::CreateFromPointCloudPoisson(
        pcd, std::size_t(params.depth), 0.0f, float(params.scale), params.linear_fit, d.threads);
    log_solver_output(ctx, capture.finish());
  }
  ctx.report("poisson", 0.8);
  if (!o3d_mesh || o3d_mesh->triangles_.empty())
    throw InputError("poisson: the reconstruction is empty (are the normals oriented consistently?)");

  TriangleMesh& m = r.mesh;
  m.vertices.reserve(o3d_mesh->vertices_.size());
  for (const auto& v : o3d_mesh->vertices_) m.vertices.push_back(norm.invert(v));
  m.faces.reserve(o3d_mesh->triangles_.size());
  for (const auto& f : o3d_mesh->triangles_) m.faces.push_back({f[0], f[1], f[2]});
  std::vector<double> density(o3d_density.begin(), o3d_density.end());
  density.resize(m.vertices.size(), 0.0);
  o3d_mesh.reset();

  std::vector<bool> keep(m.faces.size(), true);
  if (params.trim_quantile > 0) {
    std::vector<double> sorted = density;
    const auto q = std::size_t(params.trim_quantile * double(sorted.size() - 1));
    std::nth_element(sorted.begin(), sorted.begin() + long(q), sorted.end());
    const double threshold = sorted[q];
    for (std::size_t v = 0; v < density.size(); ++v) d.trimmed_vertices += density[v] < threshold;
    for (std::size_t f = 0; f < m.faces.size(); ++f)
      for (int v : m.faces[f])
        if (density[std::size_t(v)] < threshold) keep[f] = false;
  }
  if (params.min_component_area > 0) {
    std::size_t count = 0;
    const std::vector<int> comp = face_components(m, &count);
    std::vector<double> area(count, 0.0);
    for (std::size_t f = 0; f < m.faces.size(); ++f)
      if (keep[f]) area[std::size_t(comp[f])] += triangle_area(m, m.faces[f]);
    const double largest = count ? *std::max_element(area.begin(), area.end()) : 0.0;
    for (std::size_t c = 0; c < count; ++c)
      d.removed_components += area[c] > 0 && area[c] < params.min_component_area * largest;
    for (std::size_t f = 0; f < m.faces.size(); ++f)
      if (area[std::size_t(comp[f])] < params.min_component_area * largest) keep[f] = false;
  }
  d.removed_unreferenced = compact(m, keep, density) - d.trimmed_vertices;
  if (m.faces.empty()) throw InputError("poisson: nothing is left of the reconstruction after trimming");

  // The solver's indicator is positive inside; make the faces point outward whatever its
  // winding convention is.
  d.signed_volume = signed_volume(m);
  if (d.signed_volume < 0) {
    for (Triangle& f : m.faces) std::swap(f[1], f[2]);
    d.signed_volume = -d.signed_volume;
    d.flipped = true;
  }
  m.vertex_scalars["density"] = std::move(density);
  d.vertices = m.vertices.size();
  d.faces = m.faces.size();
  d.topology = mesh_topology(m);
  d.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ctx.report("poisson", 1.0);
  return r;
}

int poisson_depth_for_spacing(const PoissonParams& params, const PoissonResolution& resolution, double longest_side,
                              double spacing) {
  if (!(resolution.cell_spacing > 0) || !(spacing > 0) || !(longest_side > 0)) return params.depth;
  const double cells = params.scale * longest_side / (resolution.cell_spacing * spacing);
  return std::clamp(int(std::ceil(std::log2(std::max(cells, 1.0)))), 5, 10);
}

}  // namespace primrecon
