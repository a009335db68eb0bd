// SPDX-License-Identifier: GPL-3.0-or-later
#include "connectivity/sheet_edges.hpp"

#include "core/parallel.hpp"

#include <cmath>

namespace primrecon::normals_detail {

Graph drop_cross_sheet_edges(Context& ctx, const std::vector<Vec3>& points, const std::vector<Vec3>& normals,
                             const Graph& g, double elevation, double offset, std::size_t* dropped) {
  const std::size_t n = points.size();
  constexpr double parallel_lines = 0.8660254037844387;  // cos 30°
  auto across = [&](std::size_t i, std::size_t j) {
    if (std::abs(normals[i].dot(normals[j])) < parallel_lines) return false;
    const Vec3 d = points[j] - points[i];
    const double len = d.norm(), oi = std::abs(normals[i].dot(d)), oj = std::abs(normals[j].dot(d));
    // Coincident points (len 0, and offset 0 on clean input) share a sheet.
    return len > 0 && std::min(oi, oj) >= std::max(elevation * len, offset);
  };
  std::vector<std::size_t> keep(n, 0);
  std::vector<char> cut(g.adj.size(), 0);
  parallel_for(ctx, n, [&](std::size_t i) {
    for (std::size_t a = g.start[i]; a < g.start[i + 1]; ++a) {
      cut[a] = across(i, std::size_t(g.adj[a]));
      keep[i] += !cut[a];
    }
  }, 1024);
  Graph out;
  out.start.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) out.start[i + 1] = out.start[i] + keep[i];
  out.adj.reserve(out.start[n]);
  for (std::size_t a = 0; a < g.adj.size(); ++a)
    if (!cut[a]) out.adj.push_back(g.adj[a]);
  if (dropped) *dropped = (g.adj.size() - out.adj.size()) / 2;
  return out;
}

}  // namespace primrecon::normals_detail
