// SPDX-License-Identifier: GPL-3.0-or-later
#include "core/errors.hpp"
#include "core/mesh_topology.hpp"
#include "core/random.hpp"
#include "reconstruction/edge_flips.hpp"
#include "reconstruction/power_weights.hpp"
#include "reconstruction/reconstruction.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <map>

using namespace primrecon;

namespace {

// Two perpendicular planar strips meeting along the y axis (a 90° edge at x = z = 0).
void folded_strip(std::vector<Vec3>& p, std::vector<Vec3>& n, double h) {
  for (int i = 0; i <= 20; ++i)
    for (int j = 0; j <= 20; ++j) {
      p.emplace_back(i * h, j * h, 0.0);  // floor, normal +z
      n.emplace_back(0, 0, 1);
      if (i > 0) {
        p.emplace_back(0.0, j * h, i * h);  // wall, normal +x... pointing away from the floor's side
        n.emplace_back(-1, 0, 0);
      }
    }
}

PointCloud sphere_cloud(int n, std::uint64_t seed) {
  PointCloud c;
  Rng rng = make_rng(seed);
  for (int i = 0; i < n; ++i) {
    Vec3 v(standard_normal(rng), standard_normal(rng), standard_normal(rng));
    v.normalize();
    c.positions.push_back(0.5 * v);
    c.normals.push_back(v);
  }
  return c;
}

// The surface of the cube [0, n]³ as an n × n grid of split squares per face, outward.
TriangleMesh grid_cube(int n) {
  TriangleMesh m;
  std::map<std::array<int, 3>, int> index;
  auto vertex = [&](std::array<int, 3> p) {
    auto [it, added] = index.emplace(p, int(m.vertices.size()));
    if (added) m.vertices.emplace_back(p[0], p[1], p[2]);
    return it->second;
  };
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          std::array<int, 4> q;
          for (int c = 0; c < 4; ++c) {
            std::array<int, 3> p{};
            p[axis] = side * n;
            p[u] = i + (c == 1 || c == 2);
            p[v] = j + (c >= 2);
            q[c] = vertex(p);
          }
          // (u, v, axis) is right-handed: counter-clockwise in (u, v) faces +axis.
          if (side == 1) {
            m.faces.push_back({q[0], q[1], q[2]});
            m.faces.push_back({q[0], q[2], q[3]});
          } else {
            m.faces.push_back({q[0], q[2], q[1]});
            m.faces.push_back({q[0], q[3], q[2]});
          }
        }
    }
  return m;
}

bool on_cube_edge(const Vec3& p, int n) {
  int extreme = 0;
  for (int k = 0; k < 3; ++k) extreme += p[k] == 0 || p[k] == n;
  return extreme >= 2;
}

// Mesh edges whose faces meet at more than 30°: (those with both ends on a cube edge, all).
std::pair<int, int> creases(const TriangleMesh& m, int n) {
  std::map<std::pair<int, int>, std::vector<Vec3>> normals;
  for (const Triangle& f : m.faces) {
    const Vec3 nf = (m.vertices[f[1]] - m.vertices[f[0]]).cross(m.vertices[f[2]] - m.vertices[f[0]]).normalized();
    for (int c = 0; c < 3; ++c) normals[{std::min(f[c], f[(c + 1) % 3]), std::max(f[c], f[(c + 1) % 3])}].push_back(nf);
  }
  int on = 0, all = 0;
  for (const auto& [e, ns] : normals)
    if (ns.size() == 2 && ns[0].dot(ns[1]) < std::cos(M_PI / 6)) {
      ++all;
      on += on_cube_edge(m.vertices[std::size_t(e.first)], n) && on_cube_edge(m.vertices[std::size_t(e.second)], n);
    }
  return {on, all};
}

}  // namespace

TEST(EdgeFlips, UndoTrianglesThatCutTheCubesEdges) {
  const int n = 6;
  TriangleMesh m = grid_cube(n);
  ASSERT_TRUE(mesh_topology(m).closed_manifold());
  ASSERT_EQ(creases(m, n), std::make_pair(12 * n, 12 * n));
  // Replace every other cube-edge segment (a, b) by the diagonal between its two opposite
  // vertices: a pair of triangles cutting the corner, as the power diagram's dual does.
  std::map<std::pair<int, int>, int> face_of;  // directed edge -> face
  for (std::size_t f = 0; f < m.faces.size(); ++f)
    for (int c = 0; c < 3; ++c) face_of[{m.faces[f][c], m.faces[f][(c + 1) % 3]}] = int(f);
  int cut = 0;
  std::vector<char> touched(m.faces.size(), 0);
  for (const auto& [e, f1] : face_of) {
    const auto [a, b] = e;
    if (a > b || !on_cube_edge(m.vertices[std::size_t(a)], n) || !on_cube_edge(m.vertices[std::size_t(b)], n)) continue;
    const int f2 = face_of.at({b, a});
    const Vec3 mid = (m.vertices[std::size_t(a)] + m.vertices[std::size_t(b)]) / 2;
    double along = 0;  // the half-integer coordinate along the cube edge
    for (int k = 0; k < 3; ++k)
      if (mid[k] != 0 && mid[k] != n) along = mid[k];
    // Segments at a corner are left: there the new diagonal may already be an edge of the third face.
    if (touched[std::size_t(f1)] || touched[std::size_t(f2)] || int(std::floor(along)) % 2 || along < 1 ||
        along > n - 1)
      continue;
    auto third = [&](int f) {
      for (int v : m.faces[std::size_t(f)])
        if (v != a && v != b) return v;
      return -1;
    };
    // f1 holds a -> b, f2 holds b -> a: (a, b, c) and (b, a, d) become (c, a, d) and (d, b, c).
    const int c = third(f1), d = third(f2);
    m.faces[std::size_t(f1)] = {c, a, d};
    m.faces[std::size_t(f2)] = {d, b, c};
    touched[std::size_t(f1)] = touched[std::size_t(f2)] = 1;
    ++cut;
  }
  ASSERT_GT(cut, 12);
  ASSERT_TRUE(mesh_topology(m).closed_manifold());
  ASSERT_LT(creases(m, n).first, 12 * n);

  const EdgeFlipResult r = flip_edges_to_features(m, std::vector<char>(m.vertices.size(), 1), EdgeFlipParams{});
  EXPECT_EQ(r.flips, std::size_t(cut));
  EXPECT_TRUE(mesh_topology(m).closed_manifold());
  EXPECT_EQ(creases(m, n), std::make_pair(12 * n, 12 * n));

  // Outside the zone nothing moves.
  TriangleMesh untouched = grid_cube(n);
  const TriangleMesh copy = untouched;
  EXPECT_EQ(flip_edges_to_features(untouched, std::vector<char>(untouched.vertices.size(), 0), {}).flips, 0u);
  EXPECT_EQ(untouched.faces, copy.faces);
}

// thin_plate at 50k, 0.5% noise: near the rims the flip zone holds both sheets, and a flip that
// lowers the dihedral angle can put a diagonal from one sheet to the other. Two faces of a bent
// quad (43.6 degrees across edge a-b, 22.6 across c-d): the flip is made when c and d face the same
// way, refused when their normals are opposite (beyond max_normal_angle, 120 by default).
TEST(EdgeFlips, NoFlipJoinsVerticesWhoseNormalsAreOpposite) {
  auto quad = [] {
    TriangleMesh m;
    m.vertices = {{0.5, 1, -0.2}, {0.5, -1, -0.2}, {1, 0, 0}, {0, 0, 0}};  // a, b, c, d
    m.faces = {{0, 1, 2}, {1, 0, 3}};
    return m;
  };
  const std::vector<char> zone(4, 1);
  const Vec3 up(0, 0, 1);
  TriangleMesh same = quad();
  const EdgeFlipResult r = flip_edges_to_features(same, zone, {}, {up, up, up, up});
  EXPECT_EQ(r.fold_flips, 0u);
  EXPECT_EQ(r.flips, 1u);
  EXPECT_NEAR(r.gain, 2 * std::atan(0.4) - 2 * std::atan(0.2), 1e-9);
  EXPECT_EQ(same.faces, (std::vector<Triangle>{{2, 0, 3}, {3, 1, 2}}));

  TriangleMesh sheets = quad();
  const EdgeFlipResult s = flip_edges_to_features(sheets, zone, {}, {up, up, up, -up});
  EXPECT_EQ(s.fold_flips, 0u);
  EXPECT_EQ(s.flips, 0u);
  EXPECT_EQ(sheets.faces, quad().faces);
  EdgeFlipParams off;
  off.max_normal_angle = 180;
  EXPECT_EQ(flip_edges_to_features(sheets, zone, off, {up, up, up, -up}).flips, 1u);

  EdgeFlipParams bad;
  bad.max_normal_angle = 0;
  EXPECT_THROW(validate(bad), UsageError);
  bad.max_normal_angle = 181;
  EXPECT_THROW(validate(bad), UsageError);
}

TEST(PowerWeights, AdaptiveFollowsTheMaximumNormalAngle) {
  std::vector<Vec3> p, n;
  const double h = 0.01;
  folded_strip(p, n, h);
  std::vector<int> feature(p.size(), 0);
  feature[0] = 1;  // (0,0,0) lies on the edge
  Context ctx;
  PowerWeightParams params;
  params.k = 8;
  const auto w = power_weights(ctx, p, n, feature, h, params);
  ASSERT_EQ(w.size(), p.size());
  EXPECT_DOUBLE_EQ(w[0], h * h);
  for (std::size_t i = 1; i < p.size(); ++i) {
    const double edge_distance = p[i].x() + p[i].z();  // one of the two is 0
    if (edge_distance > 3 * h) {
      EXPECT_DOUBLE_EQ(w[i], 0.0) << i;  // all 8 neighbours on the same plane
    } else if (edge_distance == 0.0) {
      EXPECT_NEAR(w[i], 0.5 * h * h, 1e-12) << i;  // a 90° neighbour: angle/π = 1/2
    }
  }
  params.omega = 2.0;
  const auto w2 = power_weights(ctx, p, n, feature, h, params);
  for (std::size_t i = 0; i < p.size(); ++i) EXPECT_DOUBLE_EQ(w2[i], 2.0 * w[i]);
}

TEST(PowerWeights, RfepsAndNone) {
  std::vector<Vec3> p, n;
  folded_strip(p, n, 0.01);
  std::vector<int> feature(p.size(), 0);
  feature[3] = 1;
  Context ctx;
  PowerWeightParams params;
  params.scheme = "rfeps";
  params.rfeps_radius = 3.0;
  const auto w = power_weights(ctx, p, n, feature, 0.01, params);
  EXPECT_NEAR(w[3], 9e-4, 1e-15);
  EXPECT_NEAR(w[4], 1e-4, 1e-15);
  params.scheme = "none";
  EXPECT_TRUE(power_weights(ctx, p, n, feature, 0.01, params).empty());
  params.scheme = "bogus";
  EXPECT_THROW(power_weights(ctx, p, n, feature, 0.01, params), UsageError);
}

TEST(Reconstruction, SphereGivesAClosedManifoldOnThePoints) {
  const PointCloud cloud = sphere_cloud(3000, 11);
  Context ctx;
  ctx.set_threads(2);
  ReconstructionParams params;
  params.poisson.depth = 6;
  const ReconstructionResult r = reconstruct_surface(ctx, cloud, 0.0, params);
  EXPECT_TRUE(r.topology.closed_manifold());
  EXPECT_EQ(r.topology.components, 1u);
  EXPECT_LT(r.unused_points, cloud.size() / 100);
  // Vertices are input points at their input positions.
  const auto& origin = r.mesh.vertex_labels.at("point");
  for (std::size_t v = 0; v < r.mesh.vertices.size(); ++v)
    EXPECT_EQ(r.mesh.vertices[v], cloud.positions[std::size_t(origin[v])]);
  // Outward: the signed volume is close to the sphere's.
  double volume = 0;
  for (const Triangle& f : r.mesh.faces)
    volume += r.mesh.vertices[f[0]].dot(r.mesh.vertices[f[1]].cross(r.mesh.vertices[f[2]])) / 6.0;
  EXPECT_NEAR(volume, 4.0 / 3.0 * M_PI * 0.125, 0.03);
}

TEST(Reconstruction, RejectsMissingNormals) {
  PointCloud c = sphere_cloud(100, 1);
  c.normals.clear();
  Context ctx;
  EXPECT_THROW(reconstruct_surface(ctx, c, 0.0, {}), InputError);
}
