// SPDX-License-Identifier: GPL-3.0-or-later
#include "pipeline/retriangulate.hpp"

#include "core/mesh_topology.hpp"

#include "eval/mesh_validity.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <numeric>
#include <unordered_map>
#include <unordered_set>

namespace primrecon {

namespace {

using Vec2 = Eigen::Vector2d;


double cross2(const Vec2& o, const Vec2& a, const Vec2& b) {
  return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
}

// Whether segments ab and cd meet (touching included).
bool segments_meet(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  const double d1 = cross2(c, d, a), d2 = cross2(c, d, b), d3 = cross2(a, b, c), d4 = cross2(a, b, d);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) return true;
  auto on = [](const Vec2& p, const Vec2& q, const Vec2& r, double o) {  // r on segment pq, given collinear
    return o == 0 && std::min(p.x(), q.x()) <= r.x() && r.x() <= std::max(p.x(), q.x()) &&
           std::min(p.y(), q.y()) <= r.y() && r.y() <= std::max(p.y(), q.y());
  };
  return on(c, d, a, d1) || on(c, d, b, d2) || on(a, b, c, d3) || on(a, b, d, d4);
}

// 4 sqrt(3) area / sum of squared edge lengths: 1 for equilateral, 0 for degenerate.
double quality(const Vec3& a, const Vec3& b, const Vec3& c) {
  const double s = (b - a).squaredNorm() + (c - b).squaredNorm() + (a - c).squaredNorm();
  return s > 0 ? 2.0 * std::sqrt(3.0) * (b - a).cross(c - a).norm() / s : 0.0;
}

struct Work {
  TriangleMesh& mesh;
  std::vector<char> alive;
  std::vector<std::vector<int>> vf;             // vertex -> faces (dead ones included)
  std::unordered_map<std::uint64_t, int> uses;  // alive faces on each edge

  explicit Work(TriangleMesh& m) : mesh(m), alive(m.faces.size(), 1), vf(m.vertices.size()) {
    for (std::size_t f = 0; f < m.faces.size(); ++f) {
      const Triangle& t = m.faces[f];
      for (int e = 0; e < 3; ++e) {
        vf[std::size_t(t[e])].push_back(int(f));
        ++uses[undirected_edge_key(t[e], t[(e + 1) % 3])];
      }
    }
  }
  void add(const Triangle& t) {
    mesh.faces.push_back(t);
    alive.push_back(1);
    for (int e = 0; e < 3; ++e) {
      vf[std::size_t(t[e])].push_back(int(mesh.faces.size()) - 1);
      ++uses[undirected_edge_key(t[e], t[(e + 1) % 3])];
    }
  }
  void remove(int f) {
    alive[std::size_t(f)] = 0;
    const Triangle& t = mesh.faces[std::size_t(f)];
    for (int e = 0; e < 3; ++e) --uses[undirected_edge_key(t[e], t[(e + 1) % 3])];
  }
};

// The boundary loop of `region` in its faces' orientation, when the region is a disc (one loop,
// each vertex once, Euler characteristic 1); empty otherwise.
std::vector<int> disc_boundary(const Work& w, const std::vector<int>& region) {
  const std::unordered_set<int> in(region.begin(), region.end());
  std::vector<std::pair<int, int>> edges;
  std::unordered_set<std::uint64_t> all_edges;
  std::unordered_set<int> verts;
  for (int f : region) {
    const Triangle& t = w.mesh.faces[std::size_t(f)];
    for (int e = 0; e < 3; ++e) {
      const int x = t[e], y = t[(e + 1) % 3];
      verts.insert(x);
      all_edges.insert(undirected_edge_key(x, y));
      bool inner = false;  // the other face on (x, y) is in the region too
      for (int g : w.vf[std::size_t(x)])
        if (g != f && w.alive[std::size_t(g)] && in.count(g)) {
          const Triangle& u = w.mesh.faces[std::size_t(g)];
          inner |= u[0] == y || u[1] == y || u[2] == y;
        }
      if (!inner) edges.push_back({x, y});
    }
  }
  if (long(verts.size()) - long(all_edges.size()) + long(region.size()) != 1 || edges.size() < 3) return {};
  std::sort(edges.begin(), edges.end());
  for (std::size_t k = 1; k < edges.size(); ++k)
    if (edges[k].first == edges[k - 1].first) return {};
  std::vector<int> loop{edges[0].first};
  for (int v = edges[0].second; v != loop[0];) {
    if (loop.size() >= edges.size()) return {};
    loop.push_back(v);
    auto it = std::lower_bound(edges.begin(), edges.end(), std::make_pair(v, std::numeric_limits<int>::min()));
    if (it == edges.end() || it->first != v) return {};
    v = it->second;
  }
  if (loop.size() != edges.size()) return {};
  return loop;
}

// Ear clipping of the loop projected onto the region's mean plane: only convex corners with no
// other loop vertex in their triangle, best-shaped ear first, never an edge the rest of the mesh
// has. Empty if the projection is not a simple counter-clockwise polygon or no ear is left.
std::vector<Triangle> flat_triangulation(const Work& w, const std::vector<int>& region, std::vector<int> loop) {
  const auto& p = w.mesh.vertices;
  Vec3 n = Vec3::Zero();
  for (int f : region) {
    const Triangle& t = w.mesh.faces[std::size_t(f)];
    n += (p[std::size_t(t[1])] - p[std::size_t(t[0])]).cross(p[std::size_t(t[2])] - p[std::size_t(t[0])]);
  }
  if (!(n.norm() > 0)) return {};
  n.normalize();
  const Vec3 u = n.unitOrthogonal(), v = n.cross(u);
  std::unordered_map<int, Vec2> q;
  for (int x : loop) q[x] = Vec2(p[std::size_t(x)].dot(u), p[std::size_t(x)].dot(v));
  const std::size_t m = loop.size();
  double area = 0;
  for (std::size_t i = 0; i < m; ++i) area += cross2(Vec2::Zero(), q[loop[i]], q[loop[(i + 1) % m]]);
  if (!(area > 0)) return {};
  for (std::size_t i = 0; i < m; ++i)
    for (std::size_t j = i + 2; j < m; ++j) {
      if (i == 0 && j == m - 1) continue;  // adjacent through the wrap
      if (segments_meet(q[loop[i]], q[loop[(i + 1) % m]], q[loop[j]], q[loop[(j + 1) % m]])) return {};
    }
  std::unordered_map<std::uint64_t, int> region_uses;
  for (int f : region)
    for (int e = 0; e < 3; ++e) ++region_uses[undirected_edge_key(w.mesh.faces[std::size_t(f)][e], w.mesh.faces[std::size_t(f)][(e + 1) % 3])];
  auto exists_outside = [&](int a, int c) {
    const std::uint64_t key = undirected_edge_key(a, c);
    auto it = w.uses.find(key);
    auto r = region_uses.find(key);
    return it != w.uses.end() && it->second - (r == region_uses.end() ? 0 : r->second) > 0;
  };
  std::vector<Triangle> out;
  while (loop.size() > 3) {
    const std::size_t k = loop.size();
    double best = 1e-3;  // below: (nearly) zero area, never made
    std::size_t best_i = k;
    for (std::size_t i = 0; i < k; ++i) {
      const int a = loop[(i + k - 1) % k], b = loop[i], c = loop[(i + 1) % k];
      if (cross2(q[a], q[b], q[c]) <= 0 || exists_outside(a, c)) continue;
      bool empty = true;
      for (int x : loop) {
        if (x == a || x == b || x == c) continue;
        if (cross2(q[a], q[b], q[x]) >= 0 && cross2(q[b], q[c], q[x]) >= 0 && cross2(q[c], q[a], q[x]) >= 0) {
          empty = false;
          break;
        }
      }
      if (!empty) continue;
      const double qa = quality(p[std::size_t(a)], p[std::size_t(b)], p[std::size_t(c)]);
      if (qa > best) best = qa, best_i = i;
    }
    if (best_i == k) return {};
    out.push_back({loop[(best_i + k - 1) % k], loop[best_i], loop[(best_i + 1) % k]});
    loop.erase(loop.begin() + std::ptrdiff_t(best_i));
  }
  if (quality(p[std::size_t(loop[0])], p[std::size_t(loop[1])], p[std::size_t(loop[2])]) <= 1e-3) return {};
  out.push_back({loop[0], loop[1], loop[2]});
  return out;
}

// Whether the new faces meet any face outside the region near it, or each other, beyond what
// they share (exact predicates).
bool meets_others(Context& ctx, const Work& w, const std::vector<int>& region, const std::vector<Triangle>& added) {
  const auto& p = w.mesh.vertices;
  Eigen::AlignedBox3d box;
  for (int f : region)
    for (int x : w.mesh.faces[std::size_t(f)]) box.extend(p[std::size_t(x)]);
  const double pad = 0.25 * box.diagonal().norm();
  box.min().array() -= pad;
  box.max().array() += pad;
  const std::unordered_set<int> in(region.begin(), region.end());
  return added_faces_meet_others(
      ctx, p, w.mesh.faces, [&](std::size_t f) { return w.alive[f] && !in.count(int(f)); }, box, added);
}

}  // namespace

RetriangulateResult retriangulate_crossings(Context& ctx, TriangleMesh& mesh,
                                            const std::vector<std::pair<int, int>>& pairs, int max_rings) {
  RetriangulateResult res;
  if (pairs.empty() || max_rings <= 0) return res;
  Work w(mesh);
  const std::size_t original_faces = mesh.faces.size();
  for (const auto& [a, b] : pairs) {
    if (!w.alive[std::size_t(a)] || !w.alive[std::size_t(b)]) continue;  // inside an earlier disc
    std::vector<int> region;
    std::unordered_set<int> in;
    std::vector<int> frontier;
    for (int f : {a, b})
      for (int x : mesh.faces[std::size_t(f)]) frontier.push_back(x);
    bool fixed = false;
    for (int ring = 0; ring < max_rings && !fixed; ++ring) {
      std::vector<int> next;
      for (int x : frontier)
        for (int f : w.vf[std::size_t(x)])
          if (w.alive[std::size_t(f)] && in.insert(f).second) {
            region.push_back(f);
            for (int y : mesh.faces[std::size_t(f)]) next.push_back(y);
          }
      std::sort(next.begin(), next.end());
      next.erase(std::unique(next.begin(), next.end()), next.end());
      frontier = std::move(next);
      std::sort(region.begin(), region.end());
      const std::vector<int> loop = disc_boundary(w, region);
      if (loop.empty()) continue;
      const std::vector<Triangle> added = flat_triangulation(w, region, loop);
      if (added.empty() || meets_others(ctx, w, region, added)) continue;
      std::unordered_set<int> on_loop(loop.begin(), loop.end());
      std::unordered_set<int> inner;
      for (int f : region)
        for (int x : mesh.faces[std::size_t(f)])
          if (!on_loop.count(x)) inner.insert(x);
      for (int f : region) w.remove(f);
      for (const Triangle& t : added) w.add(t);
      ++res.regions;
      res.faces_removed += region.size();
      res.faces_added += added.size();
      res.vertices_dropped += inner.size();
      fixed = true;
    }
    if (!fixed) ++res.pairs_failed;
  }
  if (res.regions == 0) return res;
  // Compact the faces; a face label of a new face is its disc's first removed face's (they lie
  // on the same surface patch, or next to each other across an edge).
  std::vector<Triangle> faces;
  std::map<std::string, std::vector<int>> labels;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    if (!w.alive[f]) continue;
    faces.push_back(mesh.faces[f]);
    for (auto& [name, values] : mesh.face_labels)
      labels[name].push_back(f < original_faces ? values[f] : -1);
  }
  mesh.faces = std::move(faces);
  mesh.face_labels = std::move(labels);
  return res;
}

namespace {
// Compacts a per-element array (vertex or face attributes) to the elements `kept(i)` accepts;
// arrays of another length (an attribute the mesh does not carry) are left alone.
template <class Values, class Kept>
void keep_where(Values& values, std::size_t n, const Kept& kept) {
  if (values.size() != n) return;
  std::size_t w = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (kept(i)) values[w++] = values[i];
  values.resize(w);
}
}  // namespace

std::size_t drop_unused_vertices(TriangleMesh& mesh) {
  std::vector<int> index(mesh.vertices.size(), -1);
  for (const Triangle& t : mesh.faces)
    for (int v : t) index[std::size_t(v)] = 0;
  int next = 0;
  for (int& i : index)
    if (i == 0) i = next++;
  const std::size_t dropped = mesh.vertices.size() - std::size_t(next);
  if (dropped == 0) return 0;
  auto keep = [&](auto& values) { keep_where(values, index.size(), [&](std::size_t v) { return index[v] >= 0; }); };
  keep(mesh.vertices);
  keep(mesh.vertex_normals);
  keep(mesh.vertex_colors);
  for (auto& [name, values] : mesh.vertex_labels) keep(values);
  for (auto& [name, values] : mesh.vertex_scalars) keep(values);
  for (Triangle& t : mesh.faces)
    for (int& v : t) v = index[std::size_t(v)];
  return dropped;
}

std::size_t remove_pillows(TriangleMesh& mesh) {
  std::unordered_map<std::uint64_t, int> edge_uses;
  std::map<std::array<int, 3>, std::vector<std::size_t>> by_vertices;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Triangle& t = mesh.faces[f];
    for (int k = 0; k < 3; ++k) ++edge_uses[undirected_edge_key(t[k], t[(k + 1) % 3])];
    std::array<int, 3> key{t[0], t[1], t[2]};
    std::sort(key.begin(), key.end());
    by_vertices[key].push_back(f);
  }
  std::vector<char> drop(mesh.faces.size(), 0);
  std::size_t pairs = 0;
  for (const auto& [key, faces] : by_vertices) {
    if (faces.size() != 2) continue;
    const Triangle& a = mesh.faces[faces[0]];
    const Triangle& b = mesh.faces[faces[1]];
    // Opposite orientation: b traverses a's edge (a0, a1) as (a1, a0).
    bool opposite = false;
    for (int k = 0; k < 3; ++k)
      if (b[k] == a[1] && b[(k + 1) % 3] == a[0]) opposite = true;
    bool isolated = true;
    for (int k = 0; k < 3; ++k) isolated = isolated && edge_uses[undirected_edge_key(a[k], a[(k + 1) % 3])] == 2;
    if (!opposite || !isolated) continue;
    drop[faces[0]] = drop[faces[1]] = 1;
    ++pairs;
  }
  if (pairs > 0) remove_faces(mesh, drop);
  return pairs;
}

void remove_faces(TriangleMesh& mesh, const std::vector<char>& drop) {
  auto keep = [&](auto& values) { keep_where(values, drop.size(), [&](std::size_t f) { return !drop[f]; }); };
  for (auto& [name, values] : mesh.face_labels) keep(values);
  keep(mesh.faces);
}

}  // namespace primrecon
