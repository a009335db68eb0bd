// SPDX-License-Identifier: GPL-3.0-or-later
#include "eval/mesh_metrics.hpp"
#include "eval/mesh_validity.hpp"
#include "eval/point_metrics.hpp"
#include "eval/sampling.hpp"
#include "eval/surface_distance.hpp"

#include "core/errors.hpp"
#include "core/random.hpp"
#include "eval_test_meshes.hpp"

#include <gtest/gtest.h>

#include <numbers>

namespace primrecon {
namespace {

using test::brute_mesh_distance;
using test::icosphere;
using test::unit_cube;

std::vector<Vec3> random_points(std::size_t n, double lo, double hi, std::uint64_t stream) {
  Rng rng = make_rng(7, stream);
  std::vector<Vec3> p(n);
  for (Vec3& x : p)
    for (int k = 0; k < 3; ++k) x[k] = lo + (hi - lo) * uniform01(rng);
  return p;
}

TEST(SurfaceDistance, AgreesWithBruteForce) {
  Context ctx;
  // Random triangles (a soup, some nearly degenerate) and random queries around them.
  TriangleMesh m;
  m.vertices = random_points(60, -1.0, 1.0, 1);
  for (int f = 0; f < 20; ++f) m.faces.push_back({3 * f, 3 * f + 1, 3 * f + 2});
  const SurfaceDistance sd(m);
  const std::vector<Vec3> q = random_points(500, -1.5, 1.5, 2);
  const std::vector<ClosestPoint> c = sd.closest_all(ctx, q);
  for (std::size_t i = 0; i < q.size(); ++i) {
    const double brute = brute_mesh_distance(m, q[i]);
    ASSERT_NEAR(c[i].distance, brute, 1e-9) << i;
    const Triangle& t = m.faces[std::size_t(c[i].face)];
    EXPECT_NEAR(test::point_triangle_distance(q[i], m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]]), brute, 1e-9);
    EXPECT_NEAR((c[i].point - q[i]).norm(), c[i].distance, 1e-12);
  }
}

TEST(SurfaceDistance, RejectsMeshWithoutArea) {
  TriangleMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  m.faces = {{0, 1, 2}};
  EXPECT_THROW(SurfaceDistance{m}, InputError);
  EXPECT_THROW(SurfaceDistance{TriangleMesh{}}, InputError);
}

TEST(SegmentDistance, AgreesWithBruteForce) {
  Context ctx;
  CurveNetwork c;
  c.vertices = random_points(30, -1.0, 1.0, 3);
  for (int e = 0; e + 1 < 30; ++e) c.edges.push_back({e, e + 1});
  const SegmentDistance sd(c);
  const std::vector<Vec3> q = random_points(300, -1.5, 1.5, 4);
  const std::vector<ClosestPoint> r = sd.closest_all(ctx, q);
  for (std::size_t i = 0; i < q.size(); ++i) {
    double brute = 1e300;
    for (const Edge& e : c.edges) brute = std::min(brute, test::point_segment_distance(q[i], c.vertices[e[0]], c.vertices[e[1]]));
    ASSERT_NEAR(r[i].distance, brute, 1e-9);
  }
}

TEST(Sampling, UniformByAreaOnTheSurfaceAndThreadIndependent) {
  Context ctx;
  const TriangleMesh cube = unit_cube();
  const SurfaceSamples s = sample_surface(ctx, cube, 60000, 1);
  std::vector<int> per_side(6, 0);
  for (std::size_t i = 0; i < s.positions.size(); ++i) {
    ASSERT_LT(brute_mesh_distance(cube, s.positions[i]), 1e-12);
    ++per_side[std::size_t(s.faces[i] / 2)];
    const Triangle& t = cube.faces[std::size_t(s.faces[i])];
    ASSERT_LT(test::point_triangle_distance(s.positions[i], cube.vertices[t[0]], cube.vertices[t[1]], cube.vertices[t[2]]), 1e-12);
  }
  // Binomial(60000, 1/6): σ ≈ 91, so ±500 is > 5σ.
  for (int n : per_side) EXPECT_NEAR(n, 10000, 500);
  Context one;
  one.set_threads(1);
  const SurfaceSamples s1 = sample_surface(one, cube, 60000, 1);
  EXPECT_EQ(s1.positions, s.positions);
  EXPECT_NE(sample_surface(ctx, cube, 100, 2).positions, sample_surface(ctx, cube, 100, 1).positions);
}

TEST(Sampling, SharpEdgesOfCubeAndIcosphere) {
  Context ctx;
  const CurveNetwork e = sharp_edges(unit_cube(), 30.0);
  EXPECT_EQ(e.edges.size(), 12u);
  double length = 0.0;
  for (const Edge& x : e.edges) length += (e.vertices[x[1]] - e.vertices[x[0]]).norm();
  EXPECT_NEAR(length, 12.0, 1e-12);
  // Icosahedron: normals of adjacent faces differ by 41.8°; after two subdivisions by < 12°.
  EXPECT_EQ(sharp_edges(icosphere(0), 30.0).edges.size(), 30u);
  EXPECT_EQ(sharp_edges(icosphere(0), 45.0).edges.size(), 0u);
  EXPECT_EQ(sharp_edges(icosphere(2), 30.0).edges.size(), 0u);
  for (const Vec3& p : sample_curves(ctx, e, 1000, 1)) {
    double d = 1e300;
    for (const Edge& x : e.edges) d = std::min(d, test::point_segment_distance(p, e.vertices[x[0]], e.vertices[x[1]]));
    ASSERT_LT(d, 1e-12);
  }
}

MeshMetricsParams small() {
  MeshMetricsParams p;
  p.samples = 20000;
  p.edge_samples = 5000;
  return p;
}

TEST(MeshMetrics, MeshAgainstItself) {
  Context ctx;
  const TriangleMesh cube = unit_cube();
  const MeshMetrics m = compare_meshes(ctx, cube, cube, small());
  EXPECT_LT(m.cd_l1, 1e-12);
  EXPECT_LT(m.cd_l2, 1e-20);
  EXPECT_LT(m.hausdorff, 1e-12);
  EXPECT_EQ(m.f1.f1, 1.0);
  EXPECT_EQ(m.f1_small.f1, 1.0);
  EXPECT_NEAR(m.nc, 1.0, 1e-12);
  EXPECT_EQ(m.edge_samples_out, 5000u);
  EXPECT_EQ(m.edge_samples_gt, 5000u);
  EXPECT_LT(m.ecd, 1e-12);
  EXPECT_EQ(m.ef1.f1, 1.0);
}

TEST(MeshMetrics, EdgeMetricsOfAShiftedCube) {
  Context ctx;
  TriangleMesh out = unit_cube();
  for (Vec3& v : out.vertices) v += Vec3(0.0, 0.0024, 0.0032);
  MeshMetricsParams p = small();
  const MeshMetrics m = compare_meshes(ctx, out, unit_cube(), p);
  // Edges along x are 0.004 away, along y 0.0032, along z 0.0024 (plus short end pieces).
  EXPECT_NEAR(m.ecd, 0.0032, 5e-5);
  EXPECT_EQ(m.ef1.f1, 1.0);
  p.edge_tau = 0.003;
  const MeshMetrics t = compare_meshes(ctx, out, unit_cube(), p);
  EXPECT_NEAR(t.ef1.precision, 1.0 / 3.0, 0.03);
  EXPECT_NEAR(t.ef1.recall, 1.0 / 3.0, 0.03);
}

TEST(MeshMetrics, SquareShiftedAlongItsNormalByOneHundredth) {
  Context ctx;
  TriangleMesh a;
  a.vertices = {{-0.5, -0.5, 0}, {0.5, -0.5, 0}, {0.5, 0.5, 0}, {-0.5, 0.5, 0}};
  a.faces = {{0, 1, 2}, {0, 2, 3}};
  TriangleMesh b = a;
  for (Vec3& v : b.vertices) v.z() += 0.01;
  const MeshMetrics m = compare_meshes(ctx, b, a, small());
  EXPECT_NEAR(m.cd_l1, 0.01, 1e-12);
  EXPECT_NEAR(m.cd_out_to_gt, 0.01, 1e-12);
  EXPECT_NEAR(m.cd_l2, 2e-4, 1e-12);
  EXPECT_NEAR(m.hausdorff, 0.01, 1e-12);
  EXPECT_EQ(m.f1.f1, 0.0);
  EXPECT_EQ(m.f1_small.f1, 0.0);
  EXPECT_NEAR(m.nc, 1.0, 1e-12);
  // Boundary edges are not sharp edges: nothing to compare on either side.
  EXPECT_EQ(m.edge_samples_gt, 0u);
  EXPECT_EQ(m.ef1.f1, 1.0);
}

TEST(MeshMetrics, ConcentricSphereOneHundredthLarger) {
  Context ctx;
  const TriangleMesh gt = icosphere(3, 0.5), out = icosphere(3, 0.51);
  const MeshMetrics m = compare_meshes(ctx, out, gt, small());
  // Faces are parallel; the flat faces sit ~0.3% inside the sphere, hence the tolerance.
  EXPECT_NEAR(m.cd_l1, 0.01, 1e-4);
  EXPECT_NEAR(m.cd_l2, 2e-4, 5e-6);
  EXPECT_EQ(m.f1.f1, 0.0);
  EXPECT_GT(m.nc, 0.999);
}

TEST(MeshMetrics, AgreesWithBruteForceOnSmallInputs) {
  Context ctx;
  const TriangleMesh gt = unit_cube();
  TriangleMesh out = icosphere(1, 0.55, Vec3(0.5, 0.5, 0.5));
  MeshMetricsParams p;
  p.samples = 400;
  p.edge_samples = 100;
  const MeshMetrics m = compare_meshes(ctx, out, gt, p);
  // The same seeded samples, with brute-force distances and normals.
  const SurfaceSamples so = sample_surface(ctx, out, 400, 1), sg = sample_surface(ctx, gt, 400, 2);
  auto face_normal = [](const TriangleMesh& mesh, int f) {
    const Triangle& t = mesh.faces[std::size_t(f)];
    return Vec3((mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]).normalized());
  };
  // Where the closest point is on an edge or corner, several faces tie and any of their normals is
  // a correct n'; the brute force keeps the range over the tied faces.
  auto nc_range = [&](const TriangleMesh& to, const Vec3& x, const Vec3& n, double d, double& lo, double& hi) {
    double a = 2.0, b = -1.0;
    for (std::size_t f = 0; f < to.faces.size(); ++f) {
      const Triangle& t = to.faces[f];
      if (test::point_triangle_distance(x, to.vertices[t[0]], to.vertices[t[1]], to.vertices[t[2]]) > d + 1e-12) continue;
      const double c = std::abs(n.dot(face_normal(to, int(f))));
      a = std::min(a, c);
      b = std::max(b, c);
    }
    lo += a;
    hi += b;
  };
  double s1 = 0, s2 = 0, q1 = 0, q2 = 0, h = 0, nc_lo = 0, nc_hi = 0;
  int near5 = 0;
  for (std::size_t i = 0; i < 400; ++i) {
    const double d1 = brute_mesh_distance(gt, so.positions[i]), d2 = brute_mesh_distance(out, sg.positions[i]);
    s1 += d1;
    s2 += d2;
    q1 += d1 * d1;
    q2 += d2 * d2;
    h = std::max({h, d1, d2});
    nc_range(gt, so.positions[i], so.normals[i], d1, nc_lo, nc_hi);
    nc_range(out, sg.positions[i], sg.normals[i], d2, nc_lo, nc_hi);
    near5 += d1 < 0.005;
  }
  EXPECT_NEAR(m.cd_l1, 0.5 * (s1 + s2) / 400, 1e-9);
  EXPECT_NEAR(m.cd_l2, (q1 + q2) / 400, 1e-9);
  EXPECT_NEAR(m.hausdorff, h, 1e-9);
  EXPECT_NEAR(m.f1.precision, near5 / 400.0, 1e-12);
  EXPECT_GE(m.nc, 0.5 * nc_lo / 400 - 1e-9);
  EXPECT_LE(m.nc, 0.5 * nc_hi / 400 + 1e-9);
  EXPECT_LT(nc_hi - nc_lo, 100.0);  // the ties are a minority of the samples
  EXPECT_GT(m.cd_l1, 0.01);
}

TEST(MeshMetrics, SameSeedSameNumbersWhateverTheThreadCount) {
  Context all, one, other;
  one.set_threads(1);
  other.seed = 2;
  const TriangleMesh gt = unit_cube(), out = icosphere(2, 0.55, Vec3(0.5, 0.5, 0.5));
  const MeshMetrics a = compare_meshes(all, out, gt, small()), b = compare_meshes(one, out, gt, small());
  EXPECT_EQ(a.cd_l1, b.cd_l1);
  EXPECT_EQ(a.cd_l2, b.cd_l2);
  EXPECT_EQ(a.hausdorff, b.hausdorff);
  EXPECT_EQ(a.nc, b.nc);
  EXPECT_EQ(a.f1.f1, b.f1.f1);
  EXPECT_EQ(a.ecd, b.ecd);
  const MeshMetrics c = compare_meshes(other, out, gt, small());
  EXPECT_NE(a.cd_l1, c.cd_l1);
  EXPECT_NEAR(a.cd_l1, c.cd_l1, 0.05 * a.cd_l1);  // another draw of the same quantity
}

TEST(MeshMetrics, RejectsBadInput) {
  Context ctx;
  MeshMetricsParams p = small();
  p.samples = 0;
  EXPECT_THROW(compare_meshes(ctx, unit_cube(), unit_cube(), p), UsageError);
  TriangleMesh bad = unit_cube();
  bad.faces.push_back({0, 1, 99});
  EXPECT_THROW(compare_meshes(ctx, bad, unit_cube(), small()), InputError);
  EXPECT_THROW(compare_meshes(ctx, TriangleMesh{}, unit_cube(), small()), InputError);
}

TEST(MeshValidity, ClosedMeshesAreValid) {
  Context ctx;
  const MeshValidity c = mesh_validity(ctx, unit_cube());
  EXPECT_TRUE(c.valid);
  EXPECT_EQ(c.topology.components, 1u);
  EXPECT_EQ(c.self_intersections.pairs, 0u);
  EXPECT_NEAR(c.signed_volume, 1.0, 1e-12);
  const MeshValidity s = mesh_validity(ctx, icosphere(2));
  EXPECT_TRUE(s.valid);
  EXPECT_GT(s.signed_volume, 0.0);
}

TEST(MeshValidity, FlippedFaceHoleAndDegenerateFaces) {
  Context ctx;
  TriangleMesh flipped = unit_cube();
  std::swap(flipped.faces[3][0], flipped.faces[3][1]);
  const MeshValidity f = mesh_validity(ctx, flipped);
  EXPECT_EQ(f.topology.inconsistent_edges, 3u);
  EXPECT_FALSE(f.valid);

  TriangleMesh hole = unit_cube();
  hole.faces.pop_back();
  const MeshValidity h = mesh_validity(ctx, hole);
  EXPECT_EQ(h.topology.boundary_edges, 3u);
  EXPECT_FALSE(h.closed_manifold);

  TriangleMesh deg = unit_cube();
  deg.vertices.push_back({0.5, 0.0, 0.0});         // midpoint of edge 0-1
  deg.faces.push_back({0, 8, 1});                   // zero area
  deg.faces.push_back({2, 2, 3});                   // repeated index
  const MeshValidity d = mesh_validity(ctx, deg);
  EXPECT_EQ(d.zero_area_faces, 1u);
  EXPECT_EQ(d.topology.degenerate_faces, 1u);
  EXPECT_EQ(d.self_intersections.pairs, 0u);
  EXPECT_FALSE(d.valid);

  // Two components, each closed.
  TriangleMesh two = unit_cube();
  const TriangleMesh s = icosphere(1, 0.3, Vec3(3, 0, 0));
  const int base = int(two.vertices.size());
  two.vertices.insert(two.vertices.end(), s.vertices.begin(), s.vertices.end());
  for (Triangle t : s.faces) two.faces.push_back({t[0] + base, t[1] + base, t[2] + base});
  const MeshValidity tv = mesh_validity(ctx, two);
  EXPECT_EQ(tv.topology.components, 2u);
  EXPECT_TRUE(tv.valid);
}

TEST(MeshValidity, SelfIntersectingPairs) {
  Context ctx;
  auto soup = [](std::vector<Vec3> v, std::vector<Triangle> f) {
    TriangleMesh m;
    m.vertices = std::move(v);
    m.faces = std::move(f);
    return m;
  };
  // Two triangles crossing each other, no shared vertex.
  EXPECT_EQ(self_intersections(ctx, soup({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0.2, 0.2, -1}, {0.2, 0.2, 1}, {2, 2, 0}},
                                         {{0, 1, 2}, {3, 4, 5}})).pairs, 1u);
  // Sharing an edge: folded at 90° is fine, folded flat onto each other is not.
  EXPECT_EQ(self_intersections(ctx, soup({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, {{0, 1, 2}, {1, 0, 3}})).pairs, 0u);
  EXPECT_EQ(self_intersections(ctx, soup({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0.5, 0.5, 0}}, {{0, 1, 2}, {1, 0, 3}})).pairs, 1u);
  // Sharing one vertex: apart is fine, coplanar overlap and piercing are not.
  EXPECT_EQ(self_intersections(ctx, soup({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}}, {{0, 1, 2}, {0, 3, 4}})).pairs, 0u);
  EXPECT_EQ(self_intersections(ctx, soup({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0.5, 0.8, 0}}, {{0, 1, 2}, {0, 3, 4}})).pairs, 1u);
  EXPECT_EQ(self_intersections(ctx, soup({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0.3, 0.3, -1}, {0.3, 0.3, 1}}, {{0, 1, 2}, {0, 3, 4}})).pairs, 1u);
  // Sharing one vertex, not coplanar: wholly on one side of the other's plane, or crossing that
  // plane only outside the other triangle, is fine.
  EXPECT_EQ(self_intersections(ctx, soup({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0.5, 0.5, 0.5}, {0.6, 0.2, 0.3}}, {{0, 1, 2}, {0, 3, 4}})).pairs, 0u);
  EXPECT_EQ(self_intersections(ctx, soup({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {-1, 2, 1}, {-1, 2, -1}}, {{0, 1, 2}, {0, 3, 4}})).pairs, 0u);
  EXPECT_EQ(self_intersections(ctx, soup({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 2, 1}, {1, 2, -1}}, {{0, 1, 2}, {0, 3, 4}})).pairs, 1u);

  // A cube with a vertex pushed through the opposite side.
  TriangleMesh dent = unit_cube();
  dent.vertices[7] = Vec3(0.4, 0.4, -0.5);
  const MeshValidity d = mesh_validity(ctx, dent);
  EXPECT_GT(d.self_intersections.pairs, 0u);
  EXPECT_TRUE(d.closed_manifold);
  EXPECT_FALSE(d.valid);

  // Unwelded cube (each face its own vertices): touching copies are not intersections.
  TriangleMesh loose;
  for (const Triangle& t : unit_cube().faces) {
    const int b = int(loose.vertices.size());
    for (int k = 0; k < 3; ++k) loose.vertices.push_back(unit_cube().vertices[t[k]]);
    loose.faces.push_back({b, b + 1, b + 2});
  }
  const MeshValidity l = mesh_validity(ctx, loose);
  EXPECT_EQ(l.self_intersections.pairs, 0u);
  EXPECT_EQ(l.topology.boundary_edges, 36u);
}

TEST(PointMetrics, AgreesWithBruteForce) {
  Context ctx;
  const TriangleMesh cube = unit_cube();
  std::vector<Vec3> pts = sample_surface(ctx, cube, 300, 9).positions;
  Rng rng = make_rng(3, 1);
  for (Vec3& p : pts) p += 0.004 * Vec3(standard_normal(rng), standard_normal(rng), standard_normal(rng));
  PointMetricsParams params;
  params.samples = 500;
  const PointCloudMetrics m = point_cloud_metrics(ctx, pts, cube, params);
  double sum = 0, sq = 0, hmax = 0;
  int within = 0;
  for (const Vec3& p : pts) {
    const double d = brute_mesh_distance(cube, p);
    sum += d;
    sq += d * d;
    hmax = std::max(hmax, d);
    within += d < 0.005;
  }
  double back = 0;
  for (const Vec3& s : sample_surface(ctx, cube, 500, 5).positions) {
    double best = 1e300;
    for (const Vec3& p : pts) best = std::min(best, (p - s).norm());
    back = std::max(back, best);
  }
  EXPECT_NEAR(m.ocd, sum / 300, 1e-9);
  EXPECT_NEAR(m.ocd_sq, sq / 300, 1e-12);
  EXPECT_NEAR(m.hausdorff_points_to_gt, hmax, 1e-9);
  EXPECT_NEAR(m.hausdorff_gt_to_points, back, 1e-9);
  EXPECT_NEAR(m.hausdorff, std::max(hmax, back), 1e-9);
  EXPECT_NEAR(m.precision, within / 300.0, 1e-12);
  EXPECT_GT(m.precision, 0.3);
  EXPECT_LT(m.precision, 1.0);
}

TEST(FeatureMetrics, ExactAndOffsetFeatures) {
  Context ctx;
  const CurveNetwork edges = sharp_edges(unit_cube(), 30.0);
  const std::vector<Vec3> gt = sample_curves(ctx, edges, 2000, 1);
  const FeatureMetrics same = feature_metrics(ctx, gt, edges, gt, 1.0);
  EXPECT_LT(same.ocd, 1e-12);
  EXPECT_EQ(same.cd_l1, 0.0);
  EXPECT_EQ(same.f1.f1, 1.0);

  // Feature points pushed 0.002 off the edges, outwards along the diagonal of the two faces.
  std::vector<Vec3> off = gt;
  for (Vec3& p : off) {
    Vec3 dir = Vec3::Zero();
    for (int k = 0; k < 3; ++k)
      if (p[k] < 1e-9 || p[k] > 1 - 1e-9) dir[k] = p[k] < 0.5 ? -1 : 1;
    p += 0.002 * dir.normalized();
  }
  const FeatureMetrics o = feature_metrics(ctx, off, edges, gt, 1.0);
  double brute = 0.0;
  for (const Vec3& p : off) {
    double d = 1e300;
    for (const Edge& e : edges.edges) d = std::min(d, test::point_segment_distance(p, edges.vertices[e[0]], edges.vertices[e[1]]));
    brute += d;
  }
  EXPECT_NEAR(o.ocd, brute / double(off.size()), 1e-9);
  EXPECT_NEAR(o.ocd, 0.002, 1e-4);  // a few samples land on corners, where the offset differs
  EXPECT_NEAR(o.cd_out_to_gt, 0.002, 1e-4);
  EXPECT_EQ(o.f1.f1, 1.0);

  const FeatureMetrics none = feature_metrics(ctx, {}, edges, gt, 1.0);
  EXPECT_EQ(none.f1.f1, 0.0);
  EXPECT_TRUE(std::isinf(none.ocd));
}

}  // namespace
}  // namespace primrecon
