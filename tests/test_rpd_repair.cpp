// SPDX-License-Identifier: GPL-3.0-or-later
#include "core/mesh_topology.hpp"
#include "core/random.hpp"
#include "eval/mesh_validity.hpp"
#include "rpd/dual_repair.hpp"
#include "rpd/hole_fill.hpp"
#include "rpd/restricted_power_diagram.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

using namespace primrecon;
using rpd_detail::repair_dual;
using rpd_detail::RepairCounts;

namespace {

// A closed, outward UV sphere: poles 0 and 1, rings of `seg` vertices.
TriangleMesh uv_sphere(int rings, int seg) {
  TriangleMesh m;
  m.vertices = {{0, 0, 1}, {0, 0, -1}};
  const double pi = 3.14159265358979323846;
  for (int r = 1; r < rings; ++r)
    for (int s = 0; s < seg; ++s) {
      const double th = pi * r / rings, ph = 2 * pi * s / seg;
      m.vertices.emplace_back(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
    }
  auto id = [&](int r, int s) { return 2 + (r - 1) * seg + (s % seg); };
  for (int s = 0; s < seg; ++s) m.faces.push_back({0, id(1, s), id(1, s + 1)});
  for (int r = 1; r + 1 < rings; ++r)
    for (int s = 0; s < seg; ++s) {
      m.faces.push_back({id(r, s), id(r + 1, s), id(r + 1, s + 1)});
      m.faces.push_back({id(r, s), id(r + 1, s + 1), id(r, s + 1)});
    }
  for (int s = 0; s < seg; ++s) m.faces.push_back({1, id(rings - 1, s + 1), id(rings - 1, s)});
  return m;
}

TEST(RpdRepair, ClosedMeshIsLeftAlone) {
  TriangleMesh m = uv_sphere(8, 12);
  ASSERT_TRUE(mesh_topology(m).closed_manifold());
  const auto faces = m.faces;
  Context ctx;
  RepairCounts c;
  repair_dual(ctx, m.faces, m.vertices, {}, c);
  EXPECT_EQ(m.faces, faces);
  EXPECT_EQ(c.holes_filled + c.nonmanifold_removed + c.orientation_flips + c.nonmanifold_vertex_removed, 0u);
}

TEST(RpdRepair, HolesAreFilledFlippedFacesReorientedExtraFacesRemoved) {
  TriangleMesh m = uv_sphere(8, 12);
  const std::size_t original = m.faces.size();
  // A hole of 3 edges (one face), a hole of 12 edges (the north cap), a reversed face, and a
  // fin: a third face on an existing edge, towards the sphere's centre-ish vertex.
  m.faces.erase(m.faces.begin() + 40);
  m.faces.erase(m.faces.begin(), m.faces.begin() + 12);
  std::swap(m.faces[60][1], m.faces[60][2]);
  const Triangle fin = {m.faces[70][0], m.faces[70][1], 1};
  m.faces.push_back(fin);
  Context ctx;
  RepairCounts c;
  repair_dual(ctx, m.faces, m.vertices, {}, c);
  const MeshTopology t = mesh_topology(m);
  EXPECT_TRUE(t.closed_manifold()) << t.boundary_edges << " " << t.non_manifold_edges << " "
                                   << t.non_manifold_vertices << " " << t.inconsistent_edges;
  EXPECT_EQ(c.holes_filled, 2u);
  EXPECT_EQ(c.hole_triangles_added, 1u + 10u);  // vertex 0 is gone: the cap hole is a 12-gon
  EXPECT_EQ(c.orientation_flips, 1u);
  EXPECT_GE(c.nonmanifold_removed + c.nonmanifold_vertex_removed, 1u);
  EXPECT_EQ(c.holes_left, 0u);
  // The north pole vertex 0 lost all its faces.
  EXPECT_EQ(m.faces.size(), original - 1 - 12 + 11);
  double vol = 0;
  for (const Triangle& f : m.faces)
    vol += m.vertices[std::size_t(f[0])].dot(m.vertices[std::size_t(f[1])].cross(m.vertices[std::size_t(f[2])]));
  EXPECT_GT(vol, 0.0);
}

TEST(RpdRepair, LargeHolesAreLeftAndCounted) {
  TriangleMesh m = uv_sphere(8, 12);
  m.faces.erase(m.faces.begin(), m.faces.begin() + 12);  // 12-edge hole
  Context ctx;
  RepairCounts c;
  repair_dual(ctx, m.faces, m.vertices, {8, 16, 3, 0}, c);  // the large-hole fill off
  EXPECT_EQ(c.holes_filled, 0u);
  EXPECT_EQ(c.holes_left, 1u);
  EXPECT_EQ(mesh_topology(m).boundary_edges, 12u);
}

double signed_volume(const TriangleMesh& m) {
  double vol = 0;
  for (const Triangle& f : m.faces)
    vol += m.vertices[std::size_t(f[0])].dot(m.vertices[std::size_t(f[1])].cross(m.vertices[std::size_t(f[2])]));
  return vol / 6;
}

// freeform at 1% noise had one 33-edge hole, beyond max_hole_edges: the last-resort fill closes
// such a hole in its own plane, and counts it.
TEST(RpdRepair, AHoleLongerThanTheLimitIsFilledInItsPlane) {
  TriangleMesh m = uv_sphere(8, 12);
  m.faces.erase(m.faces.begin(), m.faces.begin() + 12);  // 12-edge hole
  Context ctx;
  RepairCounts c;
  repair_dual(ctx, m.faces, m.vertices, {8, 16, 3}, c);
  const MeshTopology t = mesh_topology(m);
  EXPECT_TRUE(t.closed_manifold()) << t.boundary_edges;
  EXPECT_EQ(c.holes_filled, 1u);
  EXPECT_EQ(c.holes_filled_large, 1u);
  EXPECT_EQ(c.holes_left, 0u);
  EXPECT_EQ(c.hole_triangles_added, 10u);
  EXPECT_GT(signed_volume(m), 0.0);
  // The cap is closed flat, in the plane of the 12-gon at z = cos(π/8): the volume lost is the
  // pyramid from the removed pole over that polygon.
  const double pi = 3.14159265358979323846, h = 1 - std::cos(pi / 8);
  const double r = std::sin(pi / 8), polygon = 0.5 * 12 * r * r * std::sin(2 * pi / 12);
  EXPECT_NEAR(signed_volume(uv_sphere(8, 12)) - signed_volume(m), polygon * h / 3, 1e-12);
}

// A long loop round a thin wall's rim must not be closed through the other sheet: here a small
// closed sphere sits in the hole's plane and the flat fill would cut it. Without regrowing the hole
// stays open (counted); with it (default) the band under the cap goes and the next ring's 12-gon,
// clear of the small sphere, is filled instead.
TEST(RpdRepair, ALargeHoleFillThatWouldCrossAnotherFaceIsRegrownFirst) {
  auto broken = [] {
    TriangleMesh m = uv_sphere(8, 12);
    m.faces.erase(m.faces.begin(), m.faces.begin() + 12);
    const TriangleMesh small = uv_sphere(4, 6);
    const int base = int(m.vertices.size());
    const double z = std::cos(3.14159265358979323846 / 8);
    for (const Vec3& v : small.vertices) m.vertices.push_back(0.1 * v + Vec3(0, 0, z));
    for (const Triangle& f : small.faces) m.faces.push_back({f[0] + base, f[1] + base, f[2] + base});
    return m;
  };
  ASSERT_GE(uv_sphere(4, 6).faces.size(), 16u);  // not removed as a small piece
  Context ctx;
  TriangleMesh off = broken();
  RepairCounts c0;
  repair_dual(ctx, off.faces, off.vertices, {8, 16, 0, 1024, false}, c0);
  EXPECT_EQ(c0.holes_filled_large, 0u);
  EXPECT_EQ(c0.holes_left, 1u);
  EXPECT_EQ(mesh_topology(off).boundary_edges, 12u);

  TriangleMesh m = broken();
  RepairCounts c;
  repair_dual(ctx, m.faces, m.vertices, {8, 16, 3}, c);
  EXPECT_EQ(c.holes_filled_large, 1u);
  EXPECT_EQ(c.holes_regrown, 1u);
  EXPECT_EQ(c.hole_faces_removed, 24u);  // the band between the first and second rings
  EXPECT_EQ(c.holes_left, 0u);
  const MeshTopology t = mesh_topology(m);
  EXPECT_TRUE(t.closed_manifold()) << t.boundary_edges;
  EXPECT_EQ(t.components, 2u);
  EXPECT_EQ(self_intersections(ctx, m).pairs, 0u);
}

// The guarantee's last resort: when no fill of a long hole misses the other faces and regrowing
// cannot help (off here), the flat fill stays, so the output is closed, and its crossings are
// counted (the pipeline's untangling then works on them) instead of the hole being left open.
TEST(RpdRepair, ALargeHoleEveryFillOfWhichCrossesIsClosedAnywayAndCounted) {
  TriangleMesh m = uv_sphere(8, 12);
  m.faces.erase(m.faces.begin(), m.faces.begin() + 12);
  const TriangleMesh small = uv_sphere(4, 6);
  const int base = int(m.vertices.size());
  const double z = std::cos(3.14159265358979323846 / 8);
  for (const Vec3& v : small.vertices) m.vertices.push_back(0.1 * v + Vec3(0, 0, z));
  for (const Triangle& f : small.faces) m.faces.push_back({f[0] + base, f[1] + base, f[2] + base});
  Context ctx;
  RepairCounts c;
  repair_dual(ctx, m.faces, m.vertices, {8, 16, 0}, c);
  EXPECT_EQ(c.holes_left, 0u);
  EXPECT_EQ(c.holes_filled_large, 1u);
  EXPECT_EQ(c.holes_closed_crossing, 1u);
  EXPECT_EQ(c.holes_regrown, 0u);
  EXPECT_EQ(c.hole_triangles_added, 10u);  // the 12-gon's flat fill, through the small sphere
  const MeshTopology t = mesh_topology(m);
  EXPECT_TRUE(t.closed_manifold()) << t.boundary_edges;
  EXPECT_EQ(t.components, 2u);
  EXPECT_GT(self_intersections(ctx, m).pairs, 0u);
}

// A star-shaped planar loop, where clipping the shortest diagonal first would cut across a spike:
// the planar fill gives n - 2 triangles, all turned like the loop, whose areas add up to the
// polygon's (no overlap, no fold).
TEST(HoleFill, AStarShapedLoopIsTriangulatedWithoutOverlap) {
  std::vector<Vec3> p;
  std::vector<int> loop;
  const double pi = 3.14159265358979323846;
  for (int i = 0; i < 16; ++i) {
    const double r = i % 2 ? 0.3 : 1.0, a = 2 * pi * i / 16;
    p.emplace_back(r * std::cos(a), r * std::sin(a), 0.01 * std::sin(3 * a));  // slightly warped
    loop.push_back(i);
  }
  const auto tris = rpd_detail::fill_planar_loop(loop, p, [](std::uint64_t) { return false; });
  ASSERT_EQ(tris.size(), 14u);
  double area = 0;
  for (const Triangle& t : tris) {
    const Vec3 n = (p[std::size_t(t[1])] - p[std::size_t(t[0])]).cross(p[std::size_t(t[2])] - p[std::size_t(t[0])]);
    EXPECT_GT(n.z(), 0.0);
    area += 0.5 * n.z();
  }
  const double polygon = 16 * 0.5 * 1.0 * 0.3 * std::sin(2 * pi / 16);
  EXPECT_NEAR(area, polygon, 1e-9);
  // A loop that crosses itself in every plane near its own has no planar fill.
  std::vector<Vec3> bow = {{0, 0, 0}, {1, 1, 0}, {1, 0, 0}, {0, 1, 0}};
  EXPECT_TRUE(rpd_detail::fill_planar_loop({0, 1, 2, 3}, bow, [](std::uint64_t) { return false; }).empty());
}

// hex_nut at 50k points, 0.5% noise: the other repairs left one face on three feature points
// apart from the surface, the hole filler closed it with its reverse (a pillow: a duplicate face and
// a second component). Small pieces are now removed instead, and counted.
TEST(RpdRepair, ASmallLoosePieceIsRemovedNotClosedIntoAPillow) {
  TriangleMesh m = uv_sphere(8, 12);
  const std::size_t sphere_faces = m.faces.size();
  const int a = int(m.vertices.size());
  m.vertices.push_back({2.0, 0.0, 0.0});
  m.vertices.push_back({2.1, 0.0, 0.0});
  m.vertices.push_back({2.0, 0.1, 0.0});
  m.faces.push_back({a, a + 1, a + 2});
  Context ctx;
  RepairCounts c;
  repair_dual(ctx, m.faces, m.vertices, {}, c);
  const MeshTopology t = mesh_topology(m);
  EXPECT_TRUE(t.closed_manifold());
  EXPECT_EQ(t.components, 1u);
  EXPECT_EQ(c.small_component_faces_removed, 1u);
  EXPECT_EQ(c.holes_filled, 0u);
  EXPECT_EQ(m.faces.size(), sphere_faces);

  // With the removal off, the old behaviour: closed into a pillow, which is not a valid mesh.
  TriangleMesh p = uv_sphere(8, 12);
  p.vertices = m.vertices;
  p.faces.push_back({a, a + 1, a + 2});
  RepairCounts keep;
  repair_dual(ctx, p.faces, p.vertices, {32, 0, 3}, keep);
  EXPECT_EQ(mesh_topology(p).duplicate_faces, 1u);
  EXPECT_EQ(mesh_topology(p).components, 2u);
}

// A hole whose rim is half turned the wrong way: the north cap is missing, and a strip of the
// band below it is reversed, wide enough that the neighbour-majority re-orientation keeps it. The
// hole's boundary then cannot be traced into one oriented loop; without regrowing it stays open.
// Regrowing removes the band (one ring round the hole's vertices) and clips the ring below.
TEST(RpdRepair, AHoleWithAReversedRimIsClosedByRegrowing) {
  auto broken = [] {
    TriangleMesh m = uv_sphere(8, 12);
    m.faces.erase(m.faces.begin(), m.faces.begin() + 12);  // the cap: a 12-edge hole
    for (int s = 0; s < 6; ++s)
      for (int k : {2 * s, 2 * s + 1}) std::swap(m.faces[std::size_t(k)][1], m.faces[std::size_t(k)][2]);
    return m;
  };
  Context ctx;
  TriangleMesh off = broken();
  RepairCounts c0;
  repair_dual(ctx, off.faces, off.vertices, {32, 16, 0}, c0);
  EXPECT_GE(c0.holes_left, 1u);
  EXPECT_FALSE(mesh_topology(off).closed_manifold());

  TriangleMesh m = broken();
  RepairCounts c;
  repair_dual(ctx, m.faces, m.vertices, {}, c);
  const MeshTopology t = mesh_topology(m);
  EXPECT_TRUE(t.closed_manifold()) << t.boundary_edges << " " << t.inconsistent_edges;
  EXPECT_EQ(c.holes_left, 0u);
  EXPECT_EQ(c.holes_regrown, 1u);
  EXPECT_EQ(c.hole_faces_removed, 24u);   // the whole band under the cap
  EXPECT_EQ(c.hole_triangles_added, 10u);  // the 12-gon of the next ring
  double vol = 0;
  for (const Triangle& f : m.faces)
    vol += m.vertices[std::size_t(f[0])].dot(m.vertices[std::size_t(f[1])].cross(m.vertices[std::size_t(f[2])]));
  EXPECT_GT(vol, 0.0);
}

// anchor_dense at 1% with the coaxial snap: an 82-edge boundary round a face turned the wrong way,
// longer than max_hole_edges, that cannot be traced into one oriented loop, was left open. Here:
// the cap missing (12 edges) and half the band below it reversed, with max_hole_edges 8. The band
// is removed and the next ring's 12-gon filled in its plane, as for a long hole.
TriangleMesh sphere_with_reversed_rim() {
  TriangleMesh m = uv_sphere(8, 12);
  m.faces.erase(m.faces.begin(), m.faces.begin() + 12);
  for (int s = 0; s < 6; ++s)
    for (int k : {2 * s, 2 * s + 1}) std::swap(m.faces[std::size_t(k)][1], m.faces[std::size_t(k)][2]);
  return m;
}

TEST(RpdRepair, ALongBoundaryThatCannotBeTracedIsRegrownAndFilledInItsPlane) {
  Context ctx;
  TriangleMesh m = sphere_with_reversed_rim();
  RepairCounts c;
  repair_dual(ctx, m.faces, m.vertices, {8, 16, 3}, c);
  const MeshTopology t = mesh_topology(m);
  EXPECT_TRUE(t.closed_manifold()) << t.boundary_edges << " " << t.inconsistent_edges;
  EXPECT_EQ(c.holes_left, 0u);
  EXPECT_EQ(c.holes_untraced, 1u);
  EXPECT_EQ(c.holes_regrown, 1u);
  EXPECT_EQ(c.holes_filled_large, 1u);
  EXPECT_EQ(c.holes_closed_crossing, 0u);
  EXPECT_EQ(c.hole_faces_removed, 24u);   // the band under the cap
  EXPECT_EQ(c.hole_triangles_added, 10u);  // the next ring's 12-gon, flat
  EXPECT_GT(signed_volume(m), 0.0);
  EXPECT_EQ(self_intersections(ctx, m).pairs, 0u);
}

// The last resort of the regrowing: a closed needle along the axis crosses the plane of every
// ring the regrowing can reach (z from -0.05 to 0.95), so every fill crosses it. The first one
// (the band removed, the next 12-gon) is kept, so the output is closed, and counted; with
// close_crossing off the hole stays open, counted as before.
TEST(RpdRepair, AnUntraceableHoleEveryFillOfWhichCrossesIsClosedAnywayAndCounted) {
  auto broken = [] {
    TriangleMesh m = sphere_with_reversed_rim();
    const TriangleMesh needle = uv_sphere(4, 6);
    const int base = int(m.vertices.size());
    for (const Vec3& v : needle.vertices) m.vertices.push_back(Vec3(0.05 * v.x(), 0.05 * v.y(), 0.5 * v.z() + 0.45));
    for (const Triangle& f : needle.faces) m.faces.push_back({f[0] + base, f[1] + base, f[2] + base});
    return m;
  };
  Context ctx;
  TriangleMesh off = broken();
  RepairCounts c0;
  repair_dual(ctx, off.faces, off.vertices, {8, 16, 3, 1024, false}, c0);
  EXPECT_EQ(c0.holes_left, 1u);
  EXPECT_EQ(c0.holes_too_large, 1u);
  EXPECT_EQ(mesh_topology(off).boundary_edges, 12u);

  TriangleMesh m = broken();
  RepairCounts c;
  repair_dual(ctx, m.faces, m.vertices, {8, 16, 3}, c);
  const MeshTopology t = mesh_topology(m);
  EXPECT_TRUE(t.closed_manifold()) << t.boundary_edges << " " << t.inconsistent_edges;
  EXPECT_EQ(t.components, 2u);
  EXPECT_EQ(c.holes_left, 0u);
  EXPECT_EQ(c.holes_untraced, 1u);
  EXPECT_EQ(c.holes_closed_crossing, 1u);
  EXPECT_EQ(c.holes_regrown_crossing, 1u);
  EXPECT_EQ(c.hole_faces_removed, 24u);
  EXPECT_EQ(c.hole_triangles_added, 10u);
  EXPECT_EQ(c.crossing_fill.size(), 10u);
  EXPECT_GT(self_intersections(ctx, m).pairs, 0u);
  EXPECT_GT(signed_volume(m), 0.0);
}

// Sparse random seeds on a cube's 12 triangles: the restricted Delaunay triangulation near the
// sharp edges needs real repairs, and must still come out closed.
TEST(RpdRepair, SparseSeedsOnACubeGiveAClosedDual) {
  TriangleMesh cube;
  for (int i = 0; i < 8; ++i) cube.vertices.emplace_back(i & 1 ? 0.5 : -0.5, i & 2 ? 0.5 : -0.5, i & 4 ? 0.5 : -0.5);
  cube.faces = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    Rng r = make_rng(seed);
    std::vector<Vec3> seeds;
    for (int i = 0; i < 300; ++i) {
      Vec3 p(uniform01(r) - 0.5, uniform01(r) - 0.5, uniform01(r) - 0.5);
      const int axis = int(r() % 3);
      p[axis] = p[axis] < 0 ? -0.5 : 0.5;
      seeds.push_back(p + 0.01 * Vec3(standard_normal(r), standard_normal(r), standard_normal(r)));
    }
    Context ctx;
    const RpdResult res = restricted_voronoi_diagram(ctx, cube, seeds, {});
    const MeshTopology t = mesh_topology(res.dual);
    EXPECT_TRUE(t.closed_manifold()) << "seed " << seed << ": boundary " << t.boundary_edges << " nm "
                                     << t.non_manifold_edges << " nmv " << t.non_manifold_vertices;
    EXPECT_EQ(t.components, 1u);
  }
}

// A plate 0.7 seed spacings thick, sampled on all its faces: without the sheet test each
// sheet's cells spill onto the other and the raw dual is badly non-manifold; with it (default)
// the dual is a closed 2-manifold after small repairs at the rim.
TEST(RpdRepair, ThinPlate) {
  const double th = 0.04;
  TriangleMesh plate;
  for (int i = 0; i < 8; ++i) plate.vertices.emplace_back(i & 1 ? 0.5 : -0.5, i & 2 ? 0.5 : -0.5, i & 4 ? th / 2 : -th / 2);
  plate.faces = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                 {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
  Rng r = make_rng(1, 5);
  std::vector<Vec3> seeds;
  while (seeds.size() < 600) {  // area-uniform: big faces weigh 1, sides th
    const double u = uniform01(r) * (2 + 4 * th);
    Vec3 p(uniform01(r) - 0.5, uniform01(r) - 0.5, (uniform01(r) - 0.5) * th);
    if (u < 1) p.z() = th / 2;
    else if (u < 2) p.z() = -th / 2;
    else if (u < 2 + th) p.x() = 0.5;
    else if (u < 2 + 2 * th) p.x() = -0.5;
    else if (u < 2 + 3 * th) p.y() = 0.5;
    else p.y() = -0.5;
    seeds.push_back(p);
  }
  Context ctx;
  const RpdResult res = restricted_voronoi_diagram(ctx, plate, seeds, {});
  const MeshTopology t = mesh_topology(res.dual);
  EXPECT_TRUE(t.closed_manifold()) << "boundary " << t.boundary_edges << " nm " << t.non_manifold_edges
                                   << " nmv " << t.non_manifold_vertices << " inconsistent " << t.inconsistent_edges;
  EXPECT_EQ(res.diagnostics.isolated_seeds, 0u);
  EXPECT_EQ(res.diagnostics.dual_duplicates, 0u);
  EXPECT_EQ(res.diagnostics.nonmanifold_removed, 0u);

  // Keeping only each cell's piece that holds its seed detects the spill (the pieces on the other
  // sheet are not connected to the seed's) but cannot replace the sheet test: the dropped pieces'
  // area belongs to nobody and leaves holes too large to fill.
  RpdParams no_sheet;
  no_sheet.sheet_angle = 180.0;
  no_sheet.close_crossing_holes = false;
  const RpdResult comp = restricted_voronoi_diagram(ctx, plate, seeds, no_sheet);
  const MeshTopology ct = mesh_topology(comp.dual);
  EXPECT_GT(comp.diagnostics.split_cells, 50u);
  EXPECT_EQ(ct.non_manifold_edges, 0u);
  EXPECT_GT(ct.boundary_edges, 100u);
  // The last resort (default) closes those holes anyway, through the other sheet, and counts them.
  RpdParams forced = no_sheet;
  forced.close_crossing_holes = true;
  const RpdResult closed = restricted_voronoi_diagram(ctx, plate, seeds, forced);
  EXPECT_TRUE(mesh_topology(closed.dual).closed_manifold()) << mesh_topology(closed.dual).boundary_edges;
  EXPECT_GE(closed.diagnostics.holes_closed_crossing, 1u);
  EXPECT_EQ(closed.diagnostics.holes_left, 0u);

  RpdParams off = no_sheet;
  off.seed_component_only = false;
  const RpdResult raw = restricted_voronoi_diagram(ctx, plate, seeds, off);
  const MeshTopology rt = mesh_topology(raw.dual);
  EXPECT_GT(raw.diagnostics.dual_duplicates, 50u);   // the same three seeds meet on both sheets
  EXPECT_GT(raw.diagnostics.nonmanifold_removed, 100u);
  EXPECT_EQ(rt.non_manifold_edges, 0u);  // the repair still removes every non-manifold edge
  EXPECT_EQ(rt.non_manifold_vertices, 0u);
  EXPECT_GT(rt.boundary_edges, 0u);      // but cannot close what the cross-sheet cells tore
}

}  // namespace
