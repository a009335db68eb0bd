// SPDX-License-Identifier: GPL-3.0-or-later
#include "core/errors.hpp"
#include "core/mesh_topology.hpp"
#include "core/random.hpp"
#include "rpd/restricted_power_diagram.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

using namespace primrecon;

namespace {

// ---- shapes built in code ----

TriangleMesh icosphere(int subdivisions) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  TriangleMesh m;
  m.vertices = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  m.faces = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
             {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
             {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
  for (auto& v : m.vertices) v.normalize();
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      m.vertices.push_back((m.vertices[std::size_t(a)] + m.vertices[std::size_t(b)]).normalized());
      return mid[key] = int(m.vertices.size()) - 1;
    };
    std::vector<Triangle> faces;
    for (const Triangle& f : m.faces) {
      const int a = midpoint(f[0], f[1]), b = midpoint(f[1], f[2]), c = midpoint(f[2], f[0]);
      faces.push_back({f[0], a, c});
      faces.push_back({f[1], b, a});
      faces.push_back({f[2], c, b});
      faces.push_back({a, b, c});
    }
    m.faces = faces;
  }
  return m;
}

// The 12-triangle cube [-0.5, 0.5]^3, outward.
TriangleMesh cube() {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) m.vertices.emplace_back(i & 1 ? 0.5 : -0.5, i & 2 ? 0.5 : -0.5, i & 4 ? 0.5 : -0.5);
  m.faces = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
             {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
  return m;
}

// Seeds on a regular grid on every cube face: four cells meet at every grid-square centre.
std::vector<Vec3> cube_grid_seeds(int m) {
  std::vector<Vec3> s;
  for (int axis = 0; axis < 3; ++axis)
    for (double side : {-0.5, 0.5})
      for (int a = 0; a < m; ++a)
        for (int b = 0; b < m; ++b) {
          Vec3 p;
          p[axis] = side;
          p[(axis + 1) % 3] = -0.5 + (a + 0.5) / m;
          p[(axis + 2) % 3] = -0.5 + (b + 0.5) / m;
          s.push_back(p);
        }
  return s;
}

std::vector<Vec3> sphere_seeds(int n, double noise, std::uint64_t seed) {
  Rng r = make_rng(seed);
  std::vector<Vec3> s;
  for (int i = 0; i < n; ++i) {
    Vec3 p(standard_normal(r), standard_normal(r), standard_normal(r));
    p.normalize();
    s.push_back(p * (1.0 + noise * standard_normal(r)));
  }
  return s;
}

double power(const Vec3& x, const Vec3& p, double w) { return (x - p).squaredNorm() - w; }

// ---- an independent 2D power diagram: naive half-plane clipping of the triangle, O(n^2) ----

using P2 = Eigen::Vector2d;

std::vector<P2> clip_half_plane(const std::vector<P2>& poly, const P2& g, double c) {  // keep g.x <= c
  std::vector<P2> out;
  for (std::size_t t = 0; t < poly.size(); ++t) {
    const P2& a = poly[t];
    const P2& b = poly[(t + 1) % poly.size()];
    const double fa = g.dot(a) - c, fb = g.dot(b) - c;
    if (fa <= 0) out.push_back(a);
    if ((fa < 0 && fb > 0) || (fa > 0 && fb < 0)) out.push_back(a + (b - a) * (fa / (fa - fb)));
  }
  return out;
}

double area2(const std::vector<P2>& poly) {
  double a = 0;
  for (std::size_t t = 0; t < poly.size(); ++t) {
    const P2& p = poly[t];
    const P2& q = poly[(t + 1) % poly.size()];
    a += p.x() * q.y() - p.y() * q.x();
  }
  return 0.5 * a;
}

std::vector<double> brute_power_cell_areas(const std::vector<P2>& tri, const std::vector<P2>& s,
                                           const std::vector<double>& w) {
  std::vector<double> areas;
  for (std::size_t i = 0; i < s.size(); ++i) {
    std::vector<P2> poly = tri;
    for (std::size_t j = 0; j < s.size() && !poly.empty(); ++j) {
      if (j == i) continue;
      // |x-si|^2 - wi <= |x-sj|^2 - wj  <=>  2 x.(sj - si) <= |sj|^2 - |si|^2 - wj + wi
      poly = clip_half_plane(poly, 2.0 * (s[j] - s[i]), s[j].squaredNorm() - s[i].squaredNorm() - w[j] + w[i]);
    }
    areas.push_back(poly.size() >= 3 ? area2(poly) : 0.0);
  }
  return areas;
}

TEST(Rpd, CellsOnOneTriangleMatchIndependentPowerDiagram) {
  // A tilted large triangle in 3D; seeds on its plane, with weights up to ~4 spacings^2.
  const Vec3 o(0.1, -0.2, 0.3), u = Vec3(1, 0.2, 0.1).normalized();
  const Vec3 v = (Vec3(0, 0.3, 1).cross(u)).normalized();
  const std::vector<P2> tri2 = {{0, 0}, {10, 0}, {3, 8}};
  TriangleMesh surface;
  for (const P2& p : tri2) surface.vertices.push_back(o + p.x() * u + p.y() * v);
  surface.faces = {{0, 1, 2}};

  Rng r = make_rng(7);
  std::vector<P2> s2;
  std::vector<Vec3> seeds;
  std::vector<double> w;
  while (s2.size() < 150) {
    const P2 p(uniform01(r) * 10, uniform01(r) * 8);
    const double b0 = area2({tri2[0], tri2[1], p}), b1 = area2({tri2[1], tri2[2], p}), b2 = area2({tri2[2], tri2[0], p});
    if (b0 < 0 || b1 < 0 || b2 < 0) continue;  // keep seeds inside
    s2.push_back(p);
    seeds.push_back(o + p.x() * u + p.y() * v);
    w.push_back(uniform01(r) * 1.5);  // spacing ~0.5 here
  }
  Context ctx;
  RpdParams params;
  params.keep_cells = true;
  params.project_seeds = false;
  for (bool weighted : {false, true}) {
    const std::vector<double> weights = weighted ? w : std::vector<double>{};
    const RpdResult res = restricted_power_diagram(ctx, surface, seeds, weights, params);
    const auto got = cell_areas(res.cells, seeds.size());
    const auto want = brute_power_cell_areas(tri2, s2, weighted ? w : std::vector<double>(seeds.size(), 0.0));
    double sum = 0;
    std::size_t empty_want = 0;
    for (std::size_t i = 0; i < seeds.size(); ++i) {
      EXPECT_NEAR(got[i], want[i], 1e-9 * 40.0) << "seed " << i << " weighted " << weighted;
      sum += got[i];
      if (want[i] == 0.0) ++empty_want;
    }
    EXPECT_NEAR(sum, 40.0, 40.0 * 1e-9);
    EXPECT_EQ(res.hidden_seeds.size(), empty_want);
    if (weighted) {
      EXPECT_GT(empty_want, 0u) << "the weights should hide some seeds";
    }
    // The cells of a planar triangle tile it, so the dual is a planar triangulation with one
    // boundary loop: the raw triangles number 2n - 2 - h for n visible seeds, h on the hull.
    EXPECT_FALSE(res.rdt.empty());
  }
}

TEST(Rpd, CellsPartitionTheSurfaceAndDualIsClosedManifold) {
  const TriangleMesh surface = icosphere(4);  // 5120 triangles
  const std::vector<Vec3> seeds = sphere_seeds(3000, 0.002, 11);
  Context ctx;
  RpdParams params;
  params.keep_cells = true;
  const RpdResult res = restricted_voronoi_diagram(ctx, surface, seeds, params);
  const auto areas = cell_areas(res.cells, seeds.size());
  double sum = 0;
  for (double a : areas) sum += a;
  const double mesh_area = surface_area(surface);
  EXPECT_NEAR(sum, mesh_area, 1e-9 * mesh_area);

  ASSERT_EQ(res.dual.vertices.size(), seeds.size());
  for (std::size_t i = 0; i < seeds.size(); ++i) EXPECT_EQ(res.dual.vertices[i], seeds[i]);
  const MeshTopology topo = mesh_topology(res.dual);
  EXPECT_TRUE(topo.closed_manifold()) << "boundary " << topo.boundary_edges << " nm edges "
                                      << topo.non_manifold_edges << " nm vertices " << topo.non_manifold_vertices
                                      << " inconsistent " << topo.inconsistent_edges;
  EXPECT_EQ(topo.components, 1u);
  EXPECT_EQ(res.diagnostics.isolated_seeds, 0u);
  EXPECT_EQ(res.diagnostics.seeds_projected, seeds.size());
  // Euler characteristic of a sphere: V - E + F = 2.
  EXPECT_EQ(long(seeds.size()) - long(topo.edges) + long(res.dual.faces.size()), 2);
  // Outward: the signed volume is positive.
  double vol = 0;
  for (const Triangle& t : res.dual.faces)
    vol += seeds[std::size_t(t[0])].dot(seeds[std::size_t(t[1])].cross(seeds[std::size_t(t[2])])) / 6.0;
  EXPECT_GT(vol, 4.0);  // a unit sphere holds 4.19
}

TEST(Rpd, EveryDualTriangleIsWitnessed) {
  const TriangleMesh surface = icosphere(3);
  const std::vector<Vec3> seeds = sphere_seeds(600, 0.0, 5);
  std::vector<double> w(seeds.size());
  Rng r = make_rng(3);
  for (double& x : w) x = uniform01(r) * 0.004;  // spacing ~0.15 on the unit sphere: ~0.2 spacing^2
  Context ctx;
  RpdParams params;
  params.project_seeds = false;  // witnesses are measured against the seeds as given
  const RpdResult res = restricted_power_diagram(ctx, surface, seeds, w, params);
  ASSERT_EQ(res.rdt.size(), res.rdt_witness.size());
  ASSERT_GT(res.rdt.size(), 1000u);
  for (std::size_t t = 0; t < res.rdt.size(); ++t) {
    const Vec3& x = res.rdt_witness[t];
    const Triangle& tri = res.rdt[t];
    const double p0 = power(x, seeds[std::size_t(tri[0])], w[std::size_t(tri[0])]);
    for (int k = 1; k < 3; ++k)
      EXPECT_NEAR(power(x, seeds[std::size_t(tri[k])], w[std::size_t(tri[k])]), p0, 1e-12);
    double best = 1e300;
    for (std::size_t j = 0; j < seeds.size(); ++j) best = std::min(best, power(x, seeds[j], w[j]));
    EXPECT_GE(best, p0 - 1e-12) << "a fourth seed is closer to the witness of triangle " << t;
    // The witness lies on its surface face.
    const Triangle& f = surface.faces[std::size_t(res.rdt_face[t])];
    const Vec3 a = surface.vertices[std::size_t(f[0])], b = surface.vertices[std::size_t(f[1])],
               c = surface.vertices[std::size_t(f[2])];
    const Vec3 n = (b - a).cross(c - a).normalized();
    EXPECT_NEAR(n.dot(x - a), 0.0, 1e-12);
  }
}

TEST(Rpd, GridSeedsOnACubeResolveFourCellTiesConsistently) {
  const std::vector<Vec3> seeds = cube_grid_seeds(8);
  Context ctx;
  const RpdResult res = restricted_voronoi_diagram(ctx, cube(), seeds, {});
  EXPECT_GT(res.diagnostics.perturbed_ties, 0u);
  const MeshTopology topo = mesh_topology(res.dual);
  EXPECT_TRUE(topo.closed_manifold()) << "boundary " << topo.boundary_edges << " nm edges "
                                      << topo.non_manifold_edges << " nm vertices " << topo.non_manifold_vertices;
  EXPECT_EQ(res.diagnostics.isolated_seeds, 0u);
  EXPECT_EQ(long(seeds.size()) - long(topo.edges) + long(res.dual.faces.size()), 2);
  // Exact ties resolved by the perturbation leave nothing to repair on a face's interior: each
  // grid square gives exactly two triangles.
  EXPECT_EQ(res.diagnostics.nonmanifold_removed, 0u);
  EXPECT_EQ(res.diagnostics.dual_duplicates, 0u);
}

TEST(Rpd, HiddenAndDuplicateSeedsAreReported) {
  const TriangleMesh surface = icosphere(3);
  std::vector<Vec3> seeds = sphere_seeds(400, 0.0, 9);
  std::vector<double> w(seeds.size(), 0.0);
  // Seed 17 very light amid its neighbours; seed 400 duplicates seed 3 (the lower index wins).
  w[17] = -1.0;
  seeds.push_back(seeds[3]);
  w.push_back(0.0);
  Context ctx;
  const RpdResult res = restricted_power_diagram(ctx, surface, seeds, w, {});
  EXPECT_EQ(res.hidden_seeds, (std::vector<int>{17, 400}));
  EXPECT_EQ(res.diagnostics.isolated_seeds, 2u);
  const MeshTopology topo = mesh_topology(res.dual);
  EXPECT_EQ(topo.boundary_edges, 0u);
  EXPECT_EQ(topo.non_manifold_edges, 0u);
  EXPECT_EQ(topo.isolated_vertices, 2u);
}

// Without weights a cell is empty only when two seeds project to the same surface point; the
// hidden one is still an input point and is inserted into the nearest dual triangle.
TEST(Rpd, DuplicateSeedOfAVoronoiDiagramIsInserted) {
  const TriangleMesh surface = icosphere(3);
  std::vector<Vec3> seeds = sphere_seeds(400, 0.0, 9);
  seeds.push_back(seeds[3]);
  Context ctx;
  const RpdResult res = restricted_voronoi_diagram(ctx, surface, seeds, {});
  EXPECT_EQ(res.hidden_seeds, (std::vector<int>{400}));
  EXPECT_EQ(res.diagnostics.isolated_seeds, 0u);
  EXPECT_EQ(res.diagnostics.isolated_inserted, 1u);
  const MeshTopology topo = mesh_topology(res.dual);
  EXPECT_TRUE(topo.closed_manifold());
  EXPECT_EQ(topo.isolated_vertices, 0u);
  EXPECT_EQ(long(seeds.size()) - long(topo.edges) + long(res.dual.faces.size()), 2);
}

TEST(Rpd, WeightsChangeTheDual) {
  const TriangleMesh surface = icosphere(3);
  const std::vector<Vec3> seeds = sphere_seeds(500, 0.0, 21);
  std::vector<double> w(seeds.size(), 0.0);
  for (std::size_t i = 0; i < seeds.size(); i += 10) w[i] = 0.01;  // ~0.6 spacing^2
  Context ctx;
  const RpdResult rvd = restricted_voronoi_diagram(ctx, surface, seeds, {});
  const RpdResult rpd = restricted_power_diagram(ctx, surface, seeds, w, {});
  std::set<std::array<int, 3>> a(rvd.rdt.begin(), rvd.rdt.end()), b(rpd.rdt.begin(), rpd.rdt.end());
  std::size_t differ = 0;
  for (const auto& t : b) differ += a.count(t) ? 0 : 1;
  EXPECT_GT(differ, 50u);
  // Heavier seeds get more neighbours.
  auto degree = [](const std::vector<Triangle>& faces, int v) {
    return std::count_if(faces.begin(), faces.end(), [&](const Triangle& t) {
      return t[0] == v || t[1] == v || t[2] == v;
    });
  };
  long heavy_rvd = 0, heavy_rpd = 0;
  for (std::size_t i = 0; i < seeds.size(); i += 10) {
    heavy_rvd += degree(rvd.dual.faces, int(i));
    heavy_rpd += degree(rpd.dual.faces, int(i));
  }
  EXPECT_GT(heavy_rpd, heavy_rvd + 50);
  EXPECT_TRUE(mesh_topology(rpd.dual).closed_manifold());
}

TEST(Rpd, SameOutputWhateverTheThreadCount) {
  const TriangleMesh surface = icosphere(4);
  const std::vector<Vec3> seeds = sphere_seeds(2000, 0.003, 4);
  Context one, two;
  one.set_threads(1);
  two.set_threads(2);
  RpdParams params;
  params.keep_cells = true;
  const RpdResult a = restricted_voronoi_diagram(one, surface, seeds, params);
  const RpdResult b = restricted_voronoi_diagram(two, surface, seeds, params);
  EXPECT_EQ(a.dual.faces, b.dual.faces);
  EXPECT_EQ(a.rdt, b.rdt);
  ASSERT_EQ(a.cells.size(), b.cells.size());
  for (std::size_t c = 0; c < a.cells.size(); ++c) EXPECT_EQ(a.cells[c].polygon, b.cells[c].polygon);
}

TEST(Rpd, CellsObjIsWrittenAndBadInputIsRejected) {
  const TriangleMesh surface = icosphere(1);
  const std::vector<Vec3> seeds = sphere_seeds(30, 0.0, 2);
  Context ctx;
  RpdParams params;
  params.keep_cells = true;
  const RpdResult res = restricted_voronoi_diagram(ctx, surface, seeds, params);
  const std::string path = (std::filesystem::temp_directory_path() / "primrecon_test_cells.obj").string();
  write_cells_obj(path, res.cells);
  std::ifstream in(path);
  std::string line;
  std::size_t v = 0, f = 0;
  while (std::getline(in, line)) {
    v += line.rfind("v ", 0) == 0;
    f += line.rfind("f ", 0) == 0;
  }
  std::size_t corners = 0;
  for (const auto& c : res.cells) corners += c.polygon.size();
  EXPECT_EQ(f, res.cells.size());
  EXPECT_EQ(v, corners);
  std::filesystem::remove(path);
  EXPECT_THROW(write_cells_obj("/nonexistent-dir/x.obj", res.cells), InputError);

  EXPECT_THROW(restricted_power_diagram(ctx, surface, seeds, {1.0, 2.0}, {}), InputError);
  EXPECT_THROW(restricted_voronoi_diagram(ctx, TriangleMesh{}, seeds, {}), InputError);
  EXPECT_THROW(restricted_voronoi_diagram(ctx, surface, {}, {}), InputError);
  std::vector<Vec3> bad = seeds;
  bad[4].x() = std::nan("");
  EXPECT_THROW(restricted_voronoi_diagram(ctx, surface, bad, {}), InputError);
  RpdParams wrong;
  wrong.neighbours = 0;
  EXPECT_THROW(restricted_voronoi_diagram(ctx, surface, seeds, wrong), UsageError);
}

}  // namespace
