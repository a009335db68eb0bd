// SPDX-License-Identifier: GPL-3.0-or-later
#include "rpd/hole_fill.hpp"

#include "core/mesh_topology.hpp"
#include "eval/mesh_validity.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

namespace primrecon::rpd_detail {
namespace {

using P2 = Eigen::Vector2d;

double cross(const P2& o, const P2& a, const P2& b) { return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x(); }

// Proper or touching intersection of segments ab and cd (collinear overlaps included).
bool segments_meet(const P2& a, const P2& b, const P2& c, const P2& d, double eps) {
  const double d1 = cross(c, d, a), d2 = cross(c, d, b), d3 = cross(a, b, c), d4 = cross(a, b, d);
  if (((d1 > eps && d2 < -eps) || (d1 < -eps && d2 > eps)) && ((d3 > eps && d4 < -eps) || (d3 < -eps && d4 > eps)))
    return true;
  auto on = [&](const P2& x, const P2& y, const P2& q, double s) {
    return std::abs(s) <= eps && q.x() >= std::min(x.x(), y.x()) - eps && q.x() <= std::max(x.x(), y.x()) + eps &&
           q.y() >= std::min(x.y(), y.y()) - eps && q.y() <= std::max(x.y(), y.y()) + eps;
  };
  return on(c, d, a, d1) || on(c, d, b, d2) || on(a, b, c, d3) || on(a, b, d, d4);
}

}  // namespace

std::vector<Triangle> fill_planar_loop(const std::vector<int>& loop, const std::vector<Vec3>& p,
                                       const std::function<bool(std::uint64_t)>& exists) {
  const std::size_t n = loop.size();
  if (n < 3) return {};
  {
    std::vector<int> sorted = loop;
    std::sort(sorted.begin(), sorted.end());
    if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) return {};  // pinched
  }
  // Newell's normal: the loop runs counter-clockwise seen from it.
  Vec3 normal = Vec3::Zero(), centre = Vec3::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& a = p[std::size_t(loop[i])];
    const Vec3& b = p[std::size_t(loop[(i + 1) % n])];
    normal += a.cross(b);
    centre += a;
  }
  centre /= double(n);
  if (!(normal.norm() > 0)) return {};
  normal.normalize();
  const Vec3 u = normal.unitOrthogonal(), v = normal.cross(u);
  std::vector<P2> q(n);
  double extent = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 d = p[std::size_t(loop[i])] - centre;
    q[i] = {d.dot(u), d.dot(v)};
    extent = std::max(extent, q[i].norm());
  }
  const double eps = 1e-12 * extent * extent;
  // Simple polygon: no two non-adjacent edges meet (O(n²), only for the rare long holes).
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 2; j < n; ++j) {
      if (i == 0 && j == n - 1) continue;
      if (segments_meet(q[i], q[(i + 1) % n], q[j], q[(j + 1) % n], eps)) return {};
    }

  std::vector<std::size_t> idx(n);
  for (std::size_t i = 0; i < n; ++i) idx[i] = i;
  std::vector<Triangle> added;
  while (idx.size() > 3) {
    const std::size_t m = idx.size();
    std::size_t best = m;
    double best_angle = std::numeric_limits<double>::infinity();
    for (std::size_t t = 0; t < m; ++t) {
      const std::size_t a = idx[(t + m - 1) % m], b = idx[t], c = idx[(t + 1) % m];
      if (cross(q[a], q[b], q[c]) <= eps) continue;  // reflex or flat
      if (exists(undirected_edge_key(loop[a], loop[c]))) continue;
      bool empty = true;
      for (std::size_t s = 0; s < m && empty; ++s) {
        const std::size_t x = idx[s];
        if (x == a || x == b || x == c) continue;
        empty = !(cross(q[a], q[b], q[x]) >= -eps && cross(q[b], q[c], q[x]) >= -eps && cross(q[c], q[a], q[x]) >= -eps);
      }
      if (!empty) continue;
      const P2 e1 = q[a] - q[b], e2 = q[c] - q[b];
      const double angle = std::atan2(std::abs(e1.x() * e2.y() - e1.y() * e2.x()), e1.dot(e2));
      if (angle < best_angle) {
        best_angle = angle;
        best = t;
      }
    }
    if (best == m) return {};
    const std::size_t a = idx[(best + m - 1) % m], b = idx[best], c = idx[(best + 1) % m];
    added.push_back({loop[a], loop[b], loop[c]});
    idx.erase(idx.begin() + std::ptrdiff_t(best));
  }
  added.push_back({loop[idx[0]], loop[idx[1]], loop[idx[2]]});
  return added;
}

bool fill_meets_others(Context& ctx, const std::vector<Triangle>& faces, const std::function<bool(std::size_t)>& alive,
                       const std::vector<Vec3>& p, const std::vector<Triangle>& added) {
  Eigen::AlignedBox3d box;
  for (const Triangle& t : added)
    for (int x : t) box.extend(p[std::size_t(x)]);
  const double pad = 0.25 * box.diagonal().norm();
  box.min().array() -= pad;
  box.max().array() += pad;
  return added_faces_meet_others(ctx, p, faces, alive, box, added);
}

}  // namespace primrecon::rpd_detail
