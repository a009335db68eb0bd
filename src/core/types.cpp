// SPDX-License-Identifier: GPL-3.0-or-later
#include "core/types.hpp"

#include "core/errors.hpp"

#include <algorithm>
#include <array>

#include <fmt/format.h>

namespace primrecon {

Box3 bounding_box(const std::vector<Vec3>& points) {
  Box3 box;
  for (const Vec3& p : points) box.extend(p);
  return box;
}

namespace {
template <class V>
void check_length(const char* what, const std::string& name, const V& v, std::size_t n) {
  if (!v.empty() && v.size() != n)
    throw InternalError(fmt::format("{} '{}' has {} entries for {} elements", what, name, v.size(), n));
}
template <class V>
std::vector<typename V::value_type> keep_where(const V& v, const std::vector<bool>& keep) {
  std::vector<typename V::value_type> out;
  if (v.empty()) return out;
  for (std::size_t i = 0; i < v.size(); ++i)
    if (keep[i]) out.push_back(v[i]);
  return out;
}
}  // namespace

void PointCloud::check_consistent() const {
  const std::size_t n = positions.size();
  check_length("normals", "", normals, n);
  check_length("colors", "", colors, n);
  for (const auto& [name, v] : labels) check_length("label", name, v, n);
  for (const auto& [name, v] : scalars) check_length("scalar", name, v, n);
}

PointCloud PointCloud::subset(const std::vector<bool>& keep) const {
  check_consistent();
  if (keep.size() != size()) throw InternalError("PointCloud::subset: mask length differs from size");
  PointCloud out;
  out.positions = keep_where(positions, keep);
  out.normals = keep_where(normals, keep);
  out.colors = keep_where(colors, keep);
  for (const auto& [name, v] : labels) out.labels[name] = keep_where(v, keep);
  for (const auto& [name, v] : scalars) out.scalars[name] = keep_where(v, keep);
  return out;
}

void TriangleMesh::check_consistent() const {
  const std::size_t n = vertices.size();
  check_length("vertex normals", "", vertex_normals, n);
  check_length("vertex colors", "", vertex_colors, n);
  for (const auto& [name, v] : vertex_labels) check_length("vertex label", name, v, n);
  for (const auto& [name, v] : vertex_scalars) check_length("vertex scalar", name, v, n);
  for (const auto& [name, v] : face_labels) check_length("face label", name, v, faces.size());
}

std::size_t count_duplicate_points(const std::vector<Vec3>& points) {
  std::vector<std::array<double, 3>> p(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) p[i] = {points[i].x() + 0.0, points[i].y() + 0.0, points[i].z() + 0.0};
  std::sort(p.begin(), p.end());
  std::size_t d = 0;
  for (std::size_t i = 1; i < p.size(); ++i) d += p[i] == p[i - 1];
  return d;
}

}  // namespace primrecon
