// SPDX-License-Identifier: GPL-3.0-or-later
#include "core/mesh_topology.hpp"

#include "core/errors.hpp"

#include <algorithm>
#include <numeric>

namespace primrecon {

namespace {

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(int a, int b) { parent[find(a)] = find(b); }
};

// One half-edge per face side, sorted so that the sides of one undirected edge are adjacent.
struct Side {
  int lo, hi, face, corner_lo, corner_hi;
  bool forward;  // traversed lo -> hi
};

std::vector<Side> sorted_sides(const TriangleMesh& mesh) {
  const int nv = int(mesh.vertices.size());
  std::vector<Side> sides;
  sides.reserve(mesh.faces.size() * 3);
  for (int f = 0; f < int(mesh.faces.size()); ++f) {
    const Triangle& t = mesh.faces[f];
    for (int k = 0; k < 3; ++k) {
      if (t[k] < 0 || t[k] >= nv) throw InternalError("mesh_topology: face index out of range");
    }
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      const int ca = 3 * f + k, cb = 3 * f + (k + 1) % 3;
      if (a < b) sides.push_back({a, b, f, ca, cb, true});
      else sides.push_back({b, a, f, cb, ca, false});
    }
  }
  std::sort(sides.begin(), sides.end(), [](const Side& x, const Side& y) {
    return x.lo != y.lo ? x.lo < y.lo : x.hi != y.hi ? x.hi < y.hi : x.face < y.face;
  });
  return sides;
}

template <class F>
void for_each_edge(const std::vector<Side>& sides, F f) {
  for (std::size_t i = 0; i < sides.size();) {
    std::size_t j = i;
    while (j < sides.size() && sides[j].lo == sides[i].lo && sides[j].hi == sides[i].hi) ++j;
    f(&sides[i], j - i);
    i = j;
  }
}

}  // namespace

std::vector<int> face_components(const TriangleMesh& mesh, std::size_t* count) {
  const auto sides = sorted_sides(mesh);
  UnionFind uf(mesh.faces.size());
  for_each_edge(sides, [&](const Side* e, std::size_t n) {
    for (std::size_t k = 1; k < n; ++k) uf.unite(e[0].face, e[k].face);
  });
  std::vector<int> id(mesh.faces.size(), -1), root_id(mesh.faces.size(), -1);
  int n = 0;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const int r = uf.find(int(f));
    if (root_id[r] < 0) root_id[r] = n++;
    id[f] = root_id[r];
  }
  if (count) *count = std::size_t(n);
  return id;
}

MeshTopology mesh_topology(const TriangleMesh& mesh) {
  MeshTopology t;
  const auto sides = sorted_sides(mesh);
  UnionFind corners(mesh.faces.size() * 3);
  for_each_edge(sides, [&](const Side* e, std::size_t n) {
    ++t.edges;
    if (n == 1) ++t.boundary_edges;
    if (n >= 3) ++t.non_manifold_edges;
    if (n == 2 && e[0].forward == e[1].forward) ++t.inconsistent_edges;
    for (std::size_t k = 1; k < n; ++k) {
      corners.unite(e[0].corner_lo, e[k].corner_lo);
      corners.unite(e[0].corner_hi, e[k].corner_hi);
    }
  });

  // A vertex is manifold when all its corners are joined into one fan.
  std::vector<int> first_root(mesh.vertices.size(), -1);
  std::vector<char> bad(mesh.vertices.size(), 0);
  std::vector<std::array<int, 3>> sorted_faces;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Triangle& tri = mesh.faces[f];
    if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) {
      ++t.degenerate_faces;
      continue;
    }
    std::array<int, 3> s = tri;
    std::sort(s.begin(), s.end());
    sorted_faces.push_back(s);
    for (int k = 0; k < 3; ++k) {
      const int r = corners.find(int(3 * f + k));
      int& fr = first_root[tri[k]];
      if (fr < 0) fr = r;
      else if (fr != r) bad[tri[k]] = 1;
    }
  }
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    if (first_root[v] < 0) ++t.isolated_vertices;
    t.non_manifold_vertices += bad[v];
  }
  std::sort(sorted_faces.begin(), sorted_faces.end());
  for (std::size_t i = 1; i < sorted_faces.size(); ++i)
    if (sorted_faces[i] == sorted_faces[i - 1]) ++t.duplicate_faces;
  face_components(mesh, &t.components);
  return t;
}

double surface_area(const TriangleMesh& mesh) {
  double a = 0.0;
  for (const Triangle& f : mesh.faces)
    a += 0.5 * (mesh.vertices[f[1]] - mesh.vertices[f[0]]).cross(mesh.vertices[f[2]] - mesh.vertices[f[0]]).norm();
  return a;
}

}  // namespace primrecon
