// Format dispatch, file loading, the checks every reader shares (zero points, invalid points)
// and the conversions between meshes and point clouds.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "io/io.hpp"

#include "io/io_detail.hpp"

#include <cerrno>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>

namespace primrecon::io {

namespace {

std::string lower_extension(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  const std::size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot + 1);
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

// The whole file in memory, read in one pass of large blocks (no per-byte stream overhead).
struct FileBytes {
  std::unique_ptr<char[]> data;
  std::size_t size = 0;
  std::string_view view() const { return {data.get(), size}; }
};

FileBytes load_file(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    throw InputError(fmt::format("{}: cannot open: {}", path, std::strerror(errno)));
  if (S_ISDIR(st.st_mode)) throw InputError(fmt::format("{}: is a directory, not a file", path));
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw InputError(fmt::format("{}: cannot open: {}", path, std::strerror(errno)));
  FileBytes f;
  try {
    const std::size_t expected = S_ISREG(st.st_mode) ? std::size_t(st.st_size) : 0;
    std::size_t capacity = std::max<std::size_t>(expected, 1 << 16);
    f.data = std::make_unique_for_overwrite<char[]>(capacity);
    for (;;) {
      if (f.size == capacity) {
        // Full: a probe read tells whether there is more (pipes, files that grew) before paying
        // for a bigger buffer and a copy.
        char probe;
        ssize_t p;
        while ((p = ::read(fd, &probe, 1)) < 0 && errno == EINTR) {
        }
        if (p < 0) throw InputError(fmt::format("{}: read error at byte offset {}: {}", path, f.size, std::strerror(errno)));
        if (p == 0) break;
        auto bigger = std::make_unique_for_overwrite<char[]>(capacity * 2);
        std::memcpy(bigger.get(), f.data.get(), f.size);
        f.data = std::move(bigger);
        capacity *= 2;
        f.data[f.size++] = probe;
      }
      const std::size_t chunk = std::min<std::size_t>(capacity - f.size, std::size_t(1) << 30);
      const ssize_t r = ::read(fd, f.data.get() + f.size, chunk);
      if (r < 0) {
        if (errno == EINTR) continue;
        throw InputError(fmt::format("{}: read error at byte offset {}: {}", path, f.size, std::strerror(errno)));
      }
      if (r == 0) break;
      f.size += std::size_t(r);
    }
  } catch (...) {
    ::close(fd);
    throw;
  }
  ::close(fd);
  if (f.size == 0) throw InputError(fmt::format("{}: the file is empty", path));
  return f;
}

detail::Parsed parse(std::string_view bytes, Format format, const std::string& name, const ReadOptions& options) {
  if (bytes.empty()) throw InputError(fmt::format("{}: the file is empty", name));
  const detail::Source src{bytes, name, options};
  switch (format) {
    case Format::ply: return detail::read_ply(src);
    case Format::xyz: return detail::read_xyz(src);
    case Format::off: return detail::read_off(src);
    case Format::obj: return detail::read_obj(src);
    case Format::stl: return detail::read_stl(src);
  }
  throw InternalError("unknown format");
}

// Drops points with a non-finite coordinate or normal, and the faces and edges using them.
void drop_invalid(detail::Parsed& p, ReadReport& report) {
  TriangleMesh& m = p.mesh;
  const std::size_t n = m.vertices.size();
  std::vector<bool> keep(n, true);
  std::size_t bad = 0;
  for (std::size_t i = 0; i < n; ++i) {
    keep[i] = detail::finite(m.vertices[i]) && (m.vertex_normals.empty() || detail::finite(m.vertex_normals[i]));
    bad += !keep[i];
  }
  report.dropped_invalid_points += bad;
  if (bad == 0) return;
  std::vector<int> remap(n, -1);
  int next = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (keep[i]) remap[i] = next++;
  const auto compact = [&](auto& v) {
    if (v.empty()) return;
    std::size_t j = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (keep[i]) v[j++] = v[i];
    v.resize(j);
  };
  compact(m.vertices);
  compact(m.vertex_normals);
  compact(m.vertex_colors);
  for (auto& [name, v] : m.vertex_labels) compact(v);
  for (auto& [name, v] : m.vertex_scalars) compact(v);
  std::size_t kept = 0;
  for (std::size_t f = 0; f < m.faces.size(); ++f) {
    Triangle t = m.faces[f];
    bool ok = true;
    for (int& c : t) ok = ok && (c = remap[std::size_t(c)]) >= 0;
    if (!ok) continue;
    for (auto& [name, v] : m.face_labels) v[kept] = v[f];
    m.faces[kept++] = t;
  }
  report.dropped_faces += m.faces.size() - kept;
  m.faces.resize(kept);
  for (auto& [name, v] : m.face_labels) v.resize(kept);
  std::size_t kept_edges = 0;
  for (std::size_t e = 0; e < p.edges.size(); ++e) {
    const int a = remap[std::size_t(p.edges[e][0])], b = remap[std::size_t(p.edges[e][1])];
    if (a < 0 || b < 0) continue;
    for (auto& [name, v] : p.edge_labels) v[kept_edges] = v[e];
    p.edges[kept_edges++] = {a, b};
  }
  p.edges.resize(kept_edges);
  for (auto& [name, v] : p.edge_labels) v.resize(kept_edges);
}

detail::Parsed read_checked(std::string_view bytes, Format format, const std::string& name, const ReadOptions& options,
                            ReadReport* report) {
  detail::Parsed p = parse(bytes, format, name, options);
  ReadReport local;
  ReadReport& r = report ? *report : local;
  r = ReadReport{};
  r.merged_vertices = p.merged_vertices;
  if (options.drop_invalid) drop_invalid(p, r);
  if (p.mesh.vertices.empty())
    throw InputError(r.dropped_invalid_points > 0
                         ? fmt::format("{}: no valid points ({} with NaN or infinite coordinates dropped)", name,
                                       r.dropped_invalid_points)
                         : fmt::format("{}: the file holds no points", name));
  p.mesh.check_consistent();
  return p;
}

}  // namespace

Format format_from_path(const std::string& path) {
  const std::string ext = lower_extension(path);
  if (ext == "ply") return Format::ply;
  if (ext == "xyz" || ext == "pts" || ext == "txt") return Format::xyz;
  if (ext == "off") return Format::off;
  if (ext == "obj") return Format::obj;
  if (ext == "stl") return Format::stl;
  throw UsageError(fmt::format("{}: unknown file extension '{}' (supported: {})", path, ext.empty() ? "" : "." + ext,
                               supported_extensions()));
}

std::string supported_extensions() { return ".ply, .xyz, .pts, .txt, .off, .obj, .stl"; }

TriangleMesh read_mesh_from_memory(std::string_view bytes, Format format, const std::string& name,
                                   const ReadOptions& options, ReadReport* report) {
  return std::move(read_checked(bytes, format, name, options, report).mesh);
}

CurveNetwork read_curves_from_memory(std::string_view bytes, Format format, const std::string& name,
                                     const ReadOptions& options, ReadReport* report) {
  if (format != Format::ply && format != Format::obj)
    throw UsageError(fmt::format("{}: curves are read from PLY (edge element) or OBJ (l lines) files", name));
  detail::Parsed p = read_checked(bytes, format, name, options, report);
  if (p.edges.empty())
    throw InputError(fmt::format("{}: no curve edges (expected a PLY 'edge' element or OBJ 'l' lines)", name));
  CurveNetwork c;
  c.vertices = std::move(p.mesh.vertices);
  c.edges = std::move(p.edges);
  c.edge_labels = std::move(p.edge_labels);
  return c;
}

TriangleMesh read_mesh(const std::string& path, const ReadOptions& options, ReadReport* report) {
  const Format format = format_from_path(path);
  const FileBytes f = load_file(path);
  return read_mesh_from_memory(f.view(), format, path, options, report);
}

PointCloud read_point_cloud(const std::string& path, const ReadOptions& options, ReadReport* report) {
  return to_point_cloud(read_mesh(path, options, report));  // moves: no copy of big clouds
}

CurveNetwork read_curves(const std::string& path, const ReadOptions& options, ReadReport* report) {
  const Format format = format_from_path(path);
  const FileBytes f = load_file(path);
  return read_curves_from_memory(f.view(), format, path, options, report);
}

void write_text(const std::string& path, std::string_view text) {
  detail::AtomicFile out(path);
  out.write(text);
  out.commit();
}

PointCloud to_point_cloud(const TriangleMesh& mesh) {
  PointCloud c;
  c.positions = mesh.vertices;
  c.normals = mesh.vertex_normals;
  c.colors = mesh.vertex_colors;
  c.labels = mesh.vertex_labels;
  c.scalars = mesh.vertex_scalars;
  return c;
}

PointCloud to_point_cloud(TriangleMesh&& mesh) {
  PointCloud c;
  c.positions = std::move(mesh.vertices);
  c.normals = std::move(mesh.vertex_normals);
  c.colors = std::move(mesh.vertex_colors);
  c.labels = std::move(mesh.vertex_labels);
  c.scalars = std::move(mesh.vertex_scalars);
  return c;
}

namespace {

void write_view(const std::string& path, const detail::OutputView& v, const WriteOptions& options) {
  const Format format = format_from_path(path);
  if (format == Format::stl) throw UsageError(fmt::format("{}: writing STL is not supported (use .ply, .obj or .off)", path));
  if (v.edges && format != Format::ply && format != Format::obj)
    throw UsageError(fmt::format("{}: curves can be written as .ply or .obj only", path));
  // Validate before creating anything so bad data never leaves a file behind.
  const std::size_t n = v.positions.size();
  const auto check_indices = [&](const auto& items, const char* what) {
    for (const auto& item : items)
      for (int c : item)
        if (c < 0 || std::size_t(c) >= n)
          throw InternalError(fmt::format("{}: cannot write: a {} uses vertex {} of {}", path, what, c, n));
  };
  if (v.faces) check_indices(*v.faces, "face");
  if (v.edges) check_indices(*v.edges, "edge");
  detail::AtomicFile out(path);
  switch (format) {
    case Format::ply: detail::write_ply(out, v, options); break;
    case Format::obj: detail::write_obj(out, v); break;
    case Format::off: detail::write_off(out, v); break;
    case Format::xyz: detail::write_xyz(out, v); break;
    case Format::stl: break;
  }
  out.commit();
}

const std::vector<Vec3> no_vec3;
const std::vector<Rgb> no_rgb;
const std::map<std::string, std::vector<int>> no_ints;
const std::map<std::string, std::vector<double>> no_doubles;

}  // namespace

void write_point_cloud(const std::string& path, const PointCloud& cloud, const WriteOptions& options) {
  cloud.check_consistent();
  write_view(path, {cloud.positions, cloud.normals, cloud.colors, cloud.labels, cloud.scalars}, options);
}

void write_mesh(const std::string& path, const TriangleMesh& mesh, const WriteOptions& options) {
  mesh.check_consistent();
  detail::OutputView v{mesh.vertices, mesh.vertex_normals, mesh.vertex_colors, mesh.vertex_labels, mesh.vertex_scalars};
  v.faces = &mesh.faces;
  v.face_labels = &mesh.face_labels;
  write_view(path, v, options);
}

void write_curves(const std::string& path, const CurveNetwork& curves, const WriteOptions& options) {
  for (const auto& [name, v] : curves.edge_labels)
    if (v.size() != curves.edges.size())
      throw InternalError(fmt::format("edge label '{}' has {} entries for {} edges", name, v.size(), curves.edges.size()));
  detail::OutputView v{curves.vertices, no_vec3, no_rgb, no_ints, no_doubles};
  v.edges = &curves.edges;
  v.edge_labels = &curves.edge_labels;
  write_view(path, v, options);
}

}  // namespace primrecon::io
