// SPDX-License-Identifier: GPL-3.0-or-later
#include "core/errors.hpp"
#include "eval/mesh_validity.hpp"
#include "eval_test_meshes.hpp"
#include "pipeline/retriangulate.hpp"
#include "pipeline/untangle.hpp"
#include "core/mesh_topology.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

using namespace primrecon;

namespace {

// An icosphere with vertex 0 pushed through the sphere and out the other side: its fan of faces
// pierces the opposite cap.
TriangleMesh pierced_sphere() {
  TriangleMesh m = test::icosphere(2);
  m.vertices[0] = -1.4 * m.vertices[0];
  return m;
}

std::size_t pairs_with_active_face(const SelfIntersections& all, const std::vector<char>& active) {
  std::size_t n = 0;
  for (const auto& [a, b] : all.examples) n += active[std::size_t(a)] || active[std::size_t(b)];
  return n;
}

}  // namespace

TEST(SelfIntersections, ActiveFacesCountOnlyTheirOwnPairs) {
  Context ctx;
  const TriangleMesh m = pierced_sphere();
  const SelfIntersections all = self_intersections(ctx, m, std::numeric_limits<std::size_t>::max());
  ASSERT_GT(all.pairs, 4u);
  std::vector<char> fan(m.faces.size(), 0), none(m.faces.size(), 0);
  for (std::size_t f = 0; f < m.faces.size(); ++f)
    for (int v : m.faces[f]) fan[f] |= v == 0;
  const SelfIntersections part = self_intersections(ctx, m, std::numeric_limits<std::size_t>::max(), fan);
  EXPECT_EQ(part.pairs, pairs_with_active_face(all, fan));
  EXPECT_EQ(part.pairs, all.pairs);  // every crossing involves the pushed vertex's fan
  EXPECT_EQ(self_intersections(ctx, m, 0, none).pairs, 0u);
  EXPECT_THROW(self_intersections(ctx, m, 0, std::vector<char>(3, 1)), InternalError);
}

TEST(Untangle, SmoothsAPiercingVertexBackAndKeepsTheConnectivity) {
  Context ctx;
  const TriangleMesh ref = test::icosphere(2);
  for (const bool fix_it : {false, true}) {
    TriangleMesh m = pierced_sphere();
    std::vector<char> fixed(m.vertices.size(), 0);
    fixed[0] = fix_it;  // a feature point: moves only once the others cannot untangle alone
    const UntangleResult r = untangle_self_intersections(ctx, m, fixed, {});
    EXPECT_GT(r.pairs_before, 4u) << fix_it;
    EXPECT_EQ(r.pairs_after, 0u) << fix_it;
    EXPECT_EQ(self_intersections(ctx, m).pairs, 0u) << fix_it;
    EXPECT_EQ(m.faces, ref.faces);
    // Back inside the sphere: it stops where nothing crosses any more (a dent, not the sphere).
    EXPECT_LT(m.vertices[0].norm(), 0.5) << fix_it;
    EXPECT_LT((m.vertices[0] - ref.vertices[0]).norm(), 0.6 * (pierced_sphere().vertices[0] - ref.vertices[0]).norm());
    EXPECT_LT(r.vertices_moved, 40u) << fix_it;  // local: the sphere has 162 vertices
  }
}

TEST(Untangle, LeavesACleanMeshAndADisabledStepAlone) {
  Context ctx;
  TriangleMesh m = test::icosphere(2);
  const UntangleResult r = untangle_self_intersections(ctx, m, {}, {});
  EXPECT_EQ(r.pairs_before, 0u);
  EXPECT_EQ(m.vertices, test::icosphere(2).vertices);
  TriangleMesh p = pierced_sphere();
  UntangleParams off;
  off.max_rounds = 0;
  off.retriangulate_rings = 0;
  const UntangleResult q = untangle_self_intersections(ctx, p, {}, off);
  EXPECT_GT(q.pairs_after, 0u);
  EXPECT_EQ(p.vertices, pierced_sphere().vertices);
  UntangleParams bad;
  bad.step = 1.5;
  EXPECT_THROW(untangle_self_intersections(ctx, p, {}, bad), UsageError);
}

// Faces marked to be left alone (a hole fill that spans two sheets) keep their crossings, counted;
// the other crossings are still smoothed away. Two vertices are pushed through the sphere, 90
// degrees apart; only the first one's fan is marked.
TEST(Untangle, LeavesMarkedFacesAloneAndCountsTheirPairs) {
  Context ctx;
  TriangleMesh m = pierced_sphere();
  const TriangleMesh ref = test::icosphere(2);
  std::size_t w = 1;
  for (std::size_t v = 1; v < ref.vertices.size(); ++v)
    if (std::abs(ref.vertices[v].dot(ref.vertices[0])) < std::abs(ref.vertices[w].dot(ref.vertices[0]))) w = v;
  ASSERT_LT(std::abs(ref.vertices[w].dot(ref.vertices[0])), 0.1);
  m.vertices[w] = -1.4 * m.vertices[w];
  std::vector<char> fan(m.faces.size(), 0), other(m.faces.size(), 0);
  for (std::size_t f = 0; f < m.faces.size(); ++f)
    for (int v : m.faces[f]) fan[f] |= v == 0;
  const SelfIntersections all = self_intersections(ctx, m, std::numeric_limits<std::size_t>::max());
  const std::size_t marked = pairs_with_active_face(all, fan);
  ASSERT_GT(marked, 4u);
  ASSERT_GT(all.pairs, marked);  // the second vertex's crossings
  const UntangleResult r = untangle_self_intersections(ctx, m, {}, {}, fan);
  EXPECT_EQ(r.pairs_before, all.pairs);
  EXPECT_EQ(r.pairs_after, r.pairs_left_alone);
  EXPECT_GE(r.pairs_left_alone, 1u);
  EXPECT_LE(r.pairs_left_alone, marked);
  EXPECT_EQ(self_intersections(ctx, m).pairs, r.pairs_after);
  EXPECT_LT(m.vertices[w].norm(), 0.5);  // the unmarked vertex went back inside
  EXPECT_EQ(m.vertices[0], pierced_sphere().vertices[0]);  // the marked fan's own vertex stayed
  EXPECT_THROW(untangle_self_intersections(ctx, m, {}, {}, std::vector<char>(3, 1)), InternalError);
}

namespace {

double signed_volume(const TriangleMesh& m) {
  double v = 0;
  for (const Triangle& t : m.faces)
    v += m.vertices[std::size_t(t[0])].dot(m.vertices[std::size_t(t[1])].cross(m.vertices[std::size_t(t[2])])) / 6;
  return v;
}

}  // namespace

// A vertex slid along the sphere past its neighbour folds its fan over the neighbour's faces.
// With smoothing off, the fallback must cut the fold out and triangulate it again: no crossing
// left, still a closed outward 2-manifold, only a few faces and the folded vertex changed.
TEST(Untangle, RetriangulatesAFoldSmoothingIsNotAllowedToTouch) {
  Context ctx;
  TriangleMesh m = test::icosphere(3);
  const int v = 0;
  int u = -1;
  for (const Triangle& t : m.faces)
    if (t[0] == v) u = t[1];
  ASSERT_GE(u, 0);
  m.vertices[std::size_t(v)] += 1.6 * (m.vertices[std::size_t(u)] - m.vertices[std::size_t(v)]);
  const std::size_t faces_before = m.faces.size();
  UntangleParams only_cut;
  only_cut.max_rounds = 0;
  const UntangleResult r = untangle_self_intersections(ctx, m, {}, only_cut);
  EXPECT_GT(r.pairs_before, 0u);
  EXPECT_EQ(r.pairs_after_smoothing, r.pairs_before);
  EXPECT_EQ(r.pairs_after, 0u);
  EXPECT_EQ(self_intersections(ctx, m).pairs, 0u);
  EXPECT_GE(r.retriangulated.regions, 1u);
  EXPECT_EQ(r.retriangulated.pairs_failed, 0u);
  EXPECT_GE(r.retriangulated.vertices_dropped, 1u);
  EXPECT_LE(r.retriangulated.faces_removed, 40u);  // local: the sphere has 1280 faces
  EXPECT_EQ(r.retriangulated.faces_removed - r.retriangulated.faces_added, 2 * r.retriangulated.vertices_dropped);
  const std::size_t dropped = drop_unused_vertices(m);
  EXPECT_EQ(dropped, r.retriangulated.vertices_dropped);
  const MeshTopology t = mesh_topology(m);
  EXPECT_TRUE(t.closed_manifold());
  EXPECT_EQ(t.isolated_vertices, 0u);
  EXPECT_EQ(m.faces.size(), faces_before - 2 * dropped);
  EXPECT_EQ(count_zero_area_faces(m), 0u);
  EXPECT_GT(signed_volume(m), 0.9 * signed_volume(test::icosphere(3)));
}

// A closed sphere plus a two-face pillow on three spare vertices: the pillow goes, the sphere
// stays, and the result is a closed 2-manifold. A duplicated face of the sphere itself (its edges
// used by other faces too) is not a pillow and stays.
TEST(Untangle, RemovesAnIsolatedPillowAndNothingElse) {
  Context ctx;
  TriangleMesh m = test::icosphere(2);
  const std::size_t faces = m.faces.size();
  const int n = int(m.vertices.size());
  m.vertices.push_back({3, 0, 0});
  m.vertices.push_back({3, 1, 0});
  m.vertices.push_back({3, 0, 1});
  m.faces.push_back({n, n + 1, n + 2});
  m.faces.push_back({n, n + 2, n + 1});
  EXPECT_FALSE(mesh_validity(ctx, m).closed_manifold);
  EXPECT_EQ(remove_pillows(m), 1u);
  EXPECT_EQ(m.faces.size(), faces);
  EXPECT_EQ(drop_unused_vertices(m), 3u);
  EXPECT_TRUE(mesh_validity(ctx, m).closed_manifold);

  TriangleMesh dup = test::icosphere(2);
  const Triangle t = dup.faces[0];
  dup.faces.push_back({t[0], t[2], t[1]});
  EXPECT_EQ(remove_pillows(dup), 0u);
  EXPECT_EQ(dup.faces.size(), faces + 1);
}

// Where smoothing is off (or fails), the vertices of the faces still crossing go to their base-
// surface positions: the pierced vertex lands back on the sphere, exactly, and nothing else moves.
// A fixed (feature) vertex moves only after a round without progress.
TEST(Untangle, SnapsTheVerticesOfCrossingFacesOntoTheBaseSurface) {
  Context ctx;
  const TriangleMesh ref = test::icosphere(2);
  UntangleParams snap_only;
  snap_only.max_rounds = 0;
  snap_only.retriangulate_rings = 0;
  snap_only.snap_rounds = 4;
  for (const bool fix_it : {false, true}) {
    TriangleMesh m = pierced_sphere();
    std::vector<char> fixed(m.vertices.size(), 0);
    fixed[0] = fix_it;
    const UntangleResult r = untangle_self_intersections(ctx, m, fixed, snap_only, {}, ref.vertices);
    EXPECT_GT(r.pairs_before, 4u) << fix_it;
    EXPECT_EQ(r.pairs_after_smoothing, r.pairs_before) << fix_it;
    EXPECT_EQ(r.pairs_after_snapping, 0u) << fix_it;
    EXPECT_EQ(r.pairs_after, 0u) << fix_it;
    EXPECT_EQ(self_intersections(ctx, m).pairs, 0u) << fix_it;
    EXPECT_EQ(r.vertices_snapped, 1u) << fix_it;
    EXPECT_EQ(m.vertices, ref.vertices) << fix_it;
    EXPECT_EQ(m.faces, ref.faces);
  }
  TriangleMesh m = pierced_sphere();
  UntangleParams none = snap_only;
  none.snap_rounds = 0;
  EXPECT_GT(untangle_self_intersections(ctx, m, {}, none, {}, ref.vertices).pairs_after, 4u);
  EXPECT_EQ(m.vertices, pierced_sphere().vertices);
  EXPECT_THROW(untangle_self_intersections(ctx, m, {}, snap_only, {}, std::vector<Vec3>(3)), InternalError);
  none.snap_rounds = -1;
  EXPECT_THROW(untangle_self_intersections(ctx, m, {}, none), UsageError);
}

namespace {

// `part` plus `piece` as a second component (reversed when `inward`), with the piece's vertex 0
// pushed through the piece when `pierce` (so that it crosses itself, as a reversed bore's wall does).
TriangleMesh with_piece(TriangleMesh part, TriangleMesh piece, bool inward, bool pierce) {
  const Vec3 centre = [&] {
    Vec3 c = Vec3::Zero();
    for (const Vec3& v : piece.vertices) c += v;
    return Vec3(c / double(piece.vertices.size()));
  }();
  if (pierce) piece.vertices[0] = centre - 1.4 * (piece.vertices[0] - centre);
  const int n = int(part.vertices.size());
  part.vertices.insert(part.vertices.end(), piece.vertices.begin(), piece.vertices.end());
  for (Triangle t : piece.faces) {
    if (inward) std::swap(t[1], t[2]);
    part.faces.push_back({t[0] + n, t[1] + n, t[2] + n});
  }
  return part;
}

}  // namespace

// The winding number inside a closed piece that crosses faces decides: 2 (an outward piece inside
// the part, what a region with reversed normals gives) and -1 (an inward piece outside it) go; 0 (a
// cavity) and 1 (a separate solid) stay, and nothing goes without a crossing pair.
TEST(Shells, PiecesEnclosingAWindingNumberOfTwoOrMinusOneAreRemoved) {
  Context ctx;
  const TriangleMesh part = test::icosphere(3);  // radius 0.5, outward
  const TriangleMesh inner = test::icosphere(2, 0.15, Vec3(0.1, 0, 0));
  const TriangleMesh outer = test::icosphere(2, 0.15, Vec3(2, 0, 0));
  struct Case {
    const TriangleMesh& piece;
    bool inward;
    bool removed;
  };
  for (const Case& c : {Case{inner, false, true}, Case{inner, true, false}, Case{outer, true, true}, Case{outer, false, false}}) {
    TriangleMesh m = with_piece(part, c.piece, c.inward, true);
    const auto pairs = self_intersections(ctx, m, std::numeric_limits<std::size_t>::max()).examples;
    ASSERT_GT(pairs.size(), 4u);
    InvertedShells found;
    const std::vector<char> in_shell = inverted_shell_faces(m, pairs, found);
    for (std::size_t f = 0; f < m.faces.size(); ++f) EXPECT_EQ(in_shell[f] != 0, c.removed && f >= part.faces.size()) << f;
    const InvertedShells r = remove_inverted_shells(m, pairs);
    EXPECT_EQ(found.shells, r.shells);
    EXPECT_EQ(r.shells, c.removed ? 1u : 0u) << c.inward;
    EXPECT_EQ(r.faces_removed, c.removed ? c.piece.faces.size() : 0u);
    EXPECT_EQ(m.faces.size(), part.faces.size() + (c.removed ? 0 : c.piece.faces.size()));
    if (c.removed) {
      EXPECT_EQ(m.faces, part.faces);
      EXPECT_EQ(drop_unused_vertices(m), c.piece.vertices.size());
      EXPECT_TRUE(mesh_validity(ctx, m).valid);
    }
  }
  TriangleMesh clean = with_piece(part, inner, false, false);  // winding number 2 but no crossing: left to others
  EXPECT_EQ(remove_inverted_shells(clean, {}).shells, 0u);
  EXPECT_EQ(clean.faces.size(), part.faces.size() + inner.faces.size());
}

// A flat closed piece that crosses faces goes with flat_thickness, whatever its winding number: an
// inward one inside the part reads as a cavity (winding number 0), and stays without it. A round
// cavity that crosses faces stays either way.
TEST(Shells, FlatPiecesThatCrossFacesAreRemoved) {
  Context ctx;
  const TriangleMesh part = test::icosphere(3);
  TriangleMesh flat = test::icosphere(2, 0.15, Vec3(0.1, 0, 0));
  for (Vec3& v : flat.vertices) v.z() = 0.003 * v.z();  // 3|V|/A = 0.0009 = 0.0024 sqrt(A)
  const TriangleMesh round = test::icosphere(2, 0.15, Vec3(0.1, 0, 0));
  for (const bool is_flat : {true, false}) {
    TriangleMesh m = with_piece(part, is_flat ? flat : round, true, true);
    const auto pairs = self_intersections(ctx, m, std::numeric_limits<std::size_t>::max()).examples;
    ASSERT_GT(pairs.size(), 4u) << is_flat;
    TriangleMesh kept = m;
    EXPECT_EQ(remove_inverted_shells(kept, pairs).shells, 0u) << is_flat;
    const InvertedShells r = remove_inverted_shells(m, pairs, 0.02);
    EXPECT_EQ(r.shells, is_flat ? 1u : 0u);
    EXPECT_EQ(r.flat, r.shells);
    EXPECT_EQ(m.faces.size(), part.faces.size() + (is_flat ? 0 : round.faces.size()));
  }
}

// In the untangling, the shell goes last, only when pairs are left, and only when asked to.
TEST(Untangle, RemovesAnOutwardShellInsideThePartWhenPairsAreLeft) {
  Context ctx;
  const TriangleMesh part = test::icosphere(3);
  const TriangleMesh inner = test::icosphere(2, 0.15, Vec3(0.1, 0, 0));
  UntangleParams no_local;
  no_local.max_rounds = 0;
  no_local.retriangulate_rings = 0;
  TriangleMesh m = with_piece(part, inner, false, true);
  const UntangleResult r = untangle_self_intersections(ctx, m, {}, no_local);
  EXPECT_GT(r.pairs_before, 4u);
  EXPECT_EQ(r.inverted_shells.shells, 1u);
  EXPECT_EQ(r.inverted_shells.faces_removed, inner.faces.size());
  EXPECT_EQ(r.pairs_after, 0u);
  EXPECT_EQ(m.faces, part.faces);
  no_local.remove_inverted_shells = false;
  TriangleMesh kept = with_piece(part, inner, false, true);
  const UntangleResult q = untangle_self_intersections(ctx, kept, {}, no_local);
  EXPECT_EQ(q.inverted_shells.shells, 0u);
  EXPECT_EQ(q.pairs_after, q.pairs_before);
}

// A reversal reaches over the rest of its patch and no further: a bore (normals turned outwards,
// as stage 1 gives anchor_dense's at 1%) of which a shell turned round only the bottom quarter
// ends all inward; a neighbouring cap the shell took 1 point of stays as it was; a patch of two
// close sheets, both turned, of which part of the top sheet was reached, gets its whole top sheet
// turned and not the bottom sheet (its normals face the other way).
TEST(Shells, AReversalGoesOnOverTheRestOfItsPatchOnly) {
  std::vector<Vec3> pos, nrm, truth;
  std::vector<int> seg;
  std::vector<char> reversed;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-0.15, 0.15);  // normal noise, ~8.6 degrees
  auto add = [&](const Vec3& p, const Vec3& true_normal, bool wrong, int s, bool seed) {
    Vec3 n = (true_normal + Vec3(jitter(rng), jitter(rng), jitter(rng))).normalized();
    if (wrong != seed) n = -n;  // a seed was wrong and has been turned round
    pos.push_back(p), nrm.push_back(n), truth.push_back(true_normal), seg.push_back(s), reversed.push_back(seed);
  };
  constexpr double r = 0.1, kPi = 3.141592653589793;
  constexpr int around = 40, along = 64;  // spacing ~0.0157 both ways
  for (int k = 0; k < along; ++k)
    for (int a = 0; a < around; ++a) {
      const double t = 2 * kPi * a / around, z = (k + 0.5) / along;
      add(Vec3(r * std::cos(t), r * std::sin(t), z), Vec3(-std::cos(t), -std::sin(t), 0), true, 0, z < 0.25);
    }
  const std::size_t bore = pos.size();
  int cap_seeds = 0;
  for (int i = -12; i <= 12; ++i)
    for (int j = -12; j <= 12; ++j) {
      const Vec3 p(0.0157 * i, 0.0157 * j, 1.0);
      if (p.head<2>().norm() < r + 0.005) continue;
      const bool seed = cap_seeds == 0 && p.x() > 0 && std::abs(p.y()) < 0.01 && p.x() < r + 0.02;
      cap_seeds += seed;
      add(p, Vec3::UnitZ(), false, 1, seed);
    }
  ASSERT_EQ(cap_seeds, 1);
  const std::size_t cap_end = pos.size();
  for (int sheet = 0; sheet < 2; ++sheet)
    for (int i = 0; i < 20; ++i)
      for (int j = 0; j < 20; ++j) {
        const Vec3 p(0.5 + 0.0157 * i, 0.0157 * j, sheet == 0 ? 0.002 : -0.002);
        add(p, Vec3(0, 0, sheet == 0 ? 1.0 : -1.0), true, 2, sheet == 0 && i < 6);
      }
  const std::vector<Vec3> given = nrm;
  std::vector<char> none = reversed;
  std::vector<Vec3> untouched = nrm;
  EXPECT_EQ(reverse_rest_of_patches(pos, seg, 0.0, none, untouched), 0u) << "radius 0 is off";

  const std::size_t turned = reverse_rest_of_patches(pos, seg, 2 * 0.0157, reversed, nrm);
  std::size_t bore_right = 0, top_right = 0, cap_same = 0, bottom_same = 0, cap_n = 0, sheet_n = 0;
  for (std::size_t i = 0; i < pos.size(); ++i) {
    if (i < bore) bore_right += nrm[i].dot(truth[i]) > 0;
    else if (i < cap_end) ++cap_n, cap_same += nrm[i] == given[i];
    else if (pos[i].z() > 0) ++sheet_n, top_right += nrm[i].dot(truth[i]) > 0;
    else bottom_same += nrm[i] == given[i];
  }
  EXPECT_EQ(bore_right, bore) << "the whole bore faces inwards";
  EXPECT_EQ(cap_same, cap_n) << "1 point of the cap does not carry it";
  EXPECT_EQ(top_right, sheet_n) << "the whole top sheet is turned";
  EXPECT_EQ(bottom_same, sheet_n) << "the bottom sheet faces away from the top's old normals";
  EXPECT_EQ(turned, bore * 3 / 4 + sheet_n * 14 / 20);
}
