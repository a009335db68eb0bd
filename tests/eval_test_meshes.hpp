// Meshes and brute-force distances built in code for the tests (eval, base-surface checks).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/types.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <utility>
#include <vector>

namespace primrecon::test {

// [0,1]^3 with 12 outward-facing triangles.
inline TriangleMesh unit_cube() {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) m.vertices.emplace_back(i & 1, (i >> 1) & 1, (i >> 2) & 1);
  m.faces = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
             {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

// Icosahedron subdivided `levels` times, projected on the sphere (centre, radius); outward.
inline TriangleMesh icosphere(int levels, double radius = 0.5, Vec3 centre = Vec3::Zero()) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vec3> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                         {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<Triangle> f = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                             {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
                             {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
  for (Vec3& p : v) p.normalize();
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      return mid[key] = int(v.size()) - 1;
    };
    std::vector<Triangle> next;
    for (const Triangle& tr : f) {
      const int a = midpoint(tr[0], tr[1]), b = midpoint(tr[1], tr[2]), c = midpoint(tr[2], tr[0]);
      next.insert(next.end(), {Triangle{tr[0], a, c}, Triangle{tr[1], b, a}, Triangle{tr[2], c, b}, Triangle{a, b, c}});
    }
    f = std::move(next);
  }
  TriangleMesh m;
  for (const Vec3& p : v) m.vertices.push_back(centre + radius * p);
  m.faces = f;
  return m;
}

// A right-angled crease along y, as a smooth surface rounds it: the plane z = 0 for x <= -r, a
// quarter circle of radius r about (-r, ., -r), the plane x = 0 for z <= -r; over y in [-1, 1],
// wound outward (+z on top, +x on the side). The sharp part it stands for is x <= 0, z <= 0.
inline TriangleMesh rounded_crease(double r) {
  std::vector<std::pair<double, double>> profile;  // (x, z)
  const int line = 40, arc = 24;
  for (int k = 0; k < line; ++k) profile.emplace_back(-1.0 + (1.0 - r) * k / line, 0.0);
  for (int k = 0; k < arc; ++k) {
    const double a = M_PI / 2 * (1.0 - double(k) / arc);
    profile.emplace_back(-r + r * std::cos(a), -r + r * std::sin(a));
  }
  for (int k = 0; k <= line; ++k) profile.emplace_back(0.0, -r - (1.0 - r) * k / line);
  TriangleMesh m;
  const int ny = 40, np = int(profile.size());
  for (int j = 0; j <= ny; ++j)
    for (const auto& [x, z] : profile) m.vertices.emplace_back(x, -1.0 + 2.0 * j / ny, z);
  auto v = [&](int k, int j) { return j * np + k; };
  for (int j = 0; j < ny; ++j)
    for (int k = 0; k + 1 < np; ++k) {
      m.faces.push_back({v(k, j), v(k + 1, j), v(k + 1, j + 1)});
      m.faces.push_back({v(k, j), v(k + 1, j + 1), v(k, j + 1)});
    }
  return m;
}

inline double point_segment_distance(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double l2 = ab.squaredNorm();
  const double t = l2 > 0.0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

// Inside the prism: distance to the plane; outside: nearest of the three edges.
inline double point_triangle_distance(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 n = (b - a).cross(c - a);
  const double nn = n.squaredNorm();
  if (nn > 0.0) {
    const Vec3 q = p - n * ((p - a).dot(n) / nn);
    const double wa = (b - q).cross(c - q).dot(n), wb = (c - q).cross(a - q).dot(n), wc = (a - q).cross(b - q).dot(n);
    if (wa >= 0 && wb >= 0 && wc >= 0) return (p - q).norm();
  }
  return std::min({point_segment_distance(p, a, b), point_segment_distance(p, b, c), point_segment_distance(p, c, a)});
}

inline double brute_mesh_distance(const TriangleMesh& m, const Vec3& p, int* face = nullptr) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t f = 0; f < m.faces.size(); ++f) {
    const Triangle& t = m.faces[f];
    const double d = point_triangle_distance(p, m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]]);
    if (d < best) {
      best = d;
      if (face) *face = int(f);
    }
  }
  return best;
}

}  // namespace primrecon::test
