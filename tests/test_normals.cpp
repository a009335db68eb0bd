// SPDX-License-Identifier: GPL-3.0-or-later
#include "../bench/analytic_shapes.hpp"

#include "connectivity/normals.hpp"
#include "connectivity/visibility.hpp"
#include "core/errors.hpp"
#include "spatial/kdtree.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace primrecon;

namespace {

double correct_share(const std::vector<Vec3>& n, const std::vector<Vec3>& truth) {
  std::size_t good = 0;
  for (std::size_t i = 0; i < n.size(); ++i) good += n[i].dot(truth[i]) > 0;
  return double(good) / double(n.size());
}

double mean_angle_deg(const std::vector<Vec3>& n, const std::vector<Vec3>& truth) {
  double s = 0;
  for (std::size_t i = 0; i < n.size(); ++i) s += std::acos(std::min(1.0, std::abs(n[i].dot(truth[i]))));
  return s / double(n.size()) * 180.0 / M_PI;
}

}  // namespace

TEST(Normals, PcaOfAPlaneIsItsNormal) {
  Context ctx;
  auto s = shapes::sample({shapes::rectangle(Vec3(0, 0, 0), Vec3(1, 0, 0.5), Vec3(0, 1, 0), Vec3(-0.5, 0, 1))}, 2000,
                          0, 1);
  NormalParams p;
  p.orientation = "none";
  const auto r = estimate_normals(ctx, s.points, p);
  const Vec3 truth = Vec3(-0.5, 0, 1).normalized();
  for (std::size_t i = 0; i < r.normals.size(); ++i) {
    ASSERT_NEAR(std::abs(r.normals[i].dot(truth)), 1.0, 1e-9) << i;
    ASSERT_NEAR(r.normals[i].norm(), 1.0, 1e-12);
    ASSERT_LT(r.planarity[i], 1e-12);
  }
}

TEST(Normals, OrientsClosedPartsOutward) {
  Context ctx;
  for (const auto& shape : shapes::builtin_shapes()) {
    if (shape.name == "thin_plate") continue;  // needs more points than this: its own test below
    const auto s = shapes::sample(shape.patches, 12000, 0, 11);
    for (const char* method : {"mst", "bfs", "hoppe"}) {
      NormalParams p;
      p.orientation = method;
      const auto r = estimate_normals(ctx, s.points, p);
      EXPECT_GT(correct_share(r.normals, s.normals), 0.995) << shape.name << " " << method;
      EXPECT_EQ(r.diagnostics.components, 1u) << shape.name;
    }
  }
}

// Two sheets closer than the PCA neighbourhood's reach along the graph: the paper's BFS and
// Hoppe's rule carry the top sheet's sign to the bottom one; the mirrored rule must not.
TEST(Normals, ThinPlateKeepsBothSheetsOutward) {
  Context ctx;
  const auto s = shapes::sample(shapes::box(Vec3(-0.5, -0.4, -0.01), Vec3(0.5, 0.4, 0.01)), 30000, 0, 12);
  NormalParams p;
  const auto mst = estimate_normals(ctx, s.points, p);
  EXPECT_GT(correct_share(mst.normals, s.normals), 0.995);
  p.orientation = "hoppe";
  p.sheet_elevation = 0;
  const auto hoppe = estimate_normals(ctx, s.points, p);
  EXPECT_LT(correct_share(hoppe.normals, s.normals), 0.9);  // the failure the mirrored rule fixes
  // Without the edges across the plate (sheet_elevation), Hoppe's rule has nothing to carry a sign across.
  p.sheet_elevation = NormalParams{}.sheet_elevation;
  const auto hoppe_sheets = estimate_normals(ctx, s.points, p);
  EXPECT_GT(correct_share(hoppe_sheets.normals, s.normals), 0.995);
}

TEST(Normals, NoisySphereIsOrientedAndAccurate) {
  Context ctx;
  const auto s = shapes::sample(shapes::sphere(0.5), 20000, 0.005 * std::sqrt(3.0), 13);
  const auto r = estimate_normals(ctx, s.points, NormalParams{});
  EXPECT_GT(correct_share(r.normals, s.normals), 0.995);
  EXPECT_LT(mean_angle_deg(r.normals, s.normals), 15.0);
}

// Under heavy noise the traversal leaves coin-toss signs where normals are poor; the consistency
// passes re-decide them by the whole PCA neighbourhood and must remove errors, not add them.
TEST(Normals, ConsistencyPassesRemoveNoiseSignErrors) {
  Context ctx;
  const auto shape = shapes::box(Vec3(-0.5, -0.4, -0.3), Vec3(0.5, 0.4, 0.3));
  const double diag = std::sqrt(1.0 + 0.64 + 0.36);
  // 1.6% of the diagonal at 20k points: the same noise per spacing as 1% at 50k.
  const auto s = shapes::sample(shape, 20000, 0.016 * diag, 14);
  NormalParams p;
  p.noise_ratio = 0;  // at k = 48: the noise-adaptive k alone leaves no sign errors here to remove
  p.consistency_passes = 0;
  const auto before = estimate_normals(ctx, s.points, p);
  p.consistency_passes = 3;
  const auto after = estimate_normals(ctx, s.points, p);
  EXPECT_GT(after.diagnostics.relaxed, 0u);
  const double share_before = correct_share(before.normals, s.normals);
  const double share_after = correct_share(after.normals, s.normals);
  EXPECT_GT(share_after, share_before) << share_before << " -> " << share_after;
  EXPECT_GT(share_after, 0.99);
}

// The occupancy grid's inside/outside test must never give a wrong sign: on a closed part with
// an acute rim (where sign rules comparing neighbouring normals can carry the wrong sign across)
// it decides most points, all rightly; on an open sheet nothing is enclosed and it abstains.
TEST(Normals, VisibilityVotesAreRightOrAbstain) {
  Context ctx;
  // A 62° rim wedge (outward normals 118° apart, as on the freeform part's caps); noise σ = one
  // spacing (0.75% of the diagonal at 15k points), as 0.5% is on freeform at 50k.
  const auto s = shapes::sample(shapes::bicone(0.5, 0.3), 15000, 0.0075 * std::sqrt(2.0 + 0.36), 15);
  NormalParams p;
  p.visibility = false;
  const auto r = estimate_normals(ctx, s.points, p);
  const auto v = visibility_votes(ctx, s.points, r.normals, average_spacing(ctx, s.points), r.diagnostics.noise);
  std::size_t decided = 0, wrong = 0;
  for (std::size_t i = 0; i < s.points.size(); ++i)
    if (v.vote[i] != 0) ++decided, wrong += double(v.vote[i]) * r.normals[i].dot(s.normals[i]) < 0;
  EXPECT_GT(v.interior_voxels, 0u);
  EXPECT_GT(decided, s.points.size() * 4 / 10);
  EXPECT_EQ(wrong, 0u);
  p.visibility = true;
  const auto with = estimate_normals(ctx, s.points, p);
  EXPECT_EQ(with.diagnostics.visibility_seeds, decided);
  EXPECT_GT(correct_share(with.normals, s.normals), 0.98) << correct_share(with.normals, s.normals);

  const auto sheet = shapes::sample({shapes::rectangle(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1))},
                                    5000, 0.002, 16);
  const auto rs = estimate_normals(ctx, sheet.points, NormalParams{});
  EXPECT_EQ(rs.diagnostics.visibility_seeds, 0u);
  EXPECT_GT(correct_share(rs.normals, sheet.normals), 0.999);
}

// A wall 6.5σ thick puts both sheets inside one PCA neighbourhood; the wide refit then tilts
// towards the mid-plane of the slab, the tight one keeps its own sheet.
TEST(Normals, ThinWallUnderNoiseKeepsItsSheet) {
  Context ctx;
  const auto s = shapes::sample(shapes::box(Vec3(-0.5, -0.4, -0.02), Vec3(0.5, 0.4, 0.02)), 12000, 0.04 / 6.5, 16);
  NormalParams p;
  p.noise_ratio = 0;  // the two sheets inflate the noise estimate; compare the refits at k = 48
  p.thin_tolerance = 0;
  const auto wide = estimate_normals(ctx, s.points, p);
  p.thin_tolerance = NormalParams{}.thin_tolerance;
  const auto tight = estimate_normals(ctx, s.points, p);
  EXPECT_LT(mean_angle_deg(tight.normals, s.normals), mean_angle_deg(wide.normals, s.normals) - 0.5)
      << mean_angle_deg(wide.normals, s.normals) << " -> " << mean_angle_deg(tight.normals, s.normals);
  EXPECT_GE(correct_share(tight.normals, s.normals), correct_share(wide.normals, s.normals))
      << correct_share(wide.normals, s.normals) << " -> " << correct_share(tight.normals, s.normals);
}

// A plate whose half-thickness is 1.7σ (σ ≈ 0.9δ, as the synth thin_plate at 0.5% noise): a
// point's k nearest rarely reach the other sheet, so the plain vote near the mid-plane is a coin
// toss; the neighbourhood across the wall decides by the point's side of the mid-plane, which is
// about as good as position allows (the points displaced across it are the floor).
// Measured: 719 wrong without the rule, 489 with it, 297 crossers.
TEST(Normals, ThinWallUnderNoiseIsOrientedBySideOfTheMidPlane) {
  Context ctx;
  const double t = 0.037, sigma = t / 1.7;
  const auto s = shapes::sample(shapes::box(Vec3(-0.5, -0.4, -t), Vec3(0.5, 0.4, t)), 8000, sigma, 18);
  std::size_t crossers = 0;
  for (std::size_t i = 0; i < s.points.size(); ++i)
    crossers += std::abs(s.normals[i].z()) > 0.9 && s.points[i].z() * s.normals[i].z() < 0;
  NormalParams p;
  p.wall_reach = 0;
  const auto off = estimate_normals(ctx, s.points, p);
  p.wall_reach = NormalParams{}.wall_reach;
  const auto on = estimate_normals(ctx, s.points, p);
  const double n = double(s.points.size());
  const double wrong_off = (1 - correct_share(off.normals, s.normals)) * n;
  const double wrong_on = (1 - correct_share(on.normals, s.normals)) * n;
  EXPECT_GT(on.diagnostics.wall_points, s.points.size() / 2);
  EXPECT_LT(wrong_on, 0.8 * wrong_off) << wrong_off << " -> " << wrong_on << ", crossers " << crossers;
  EXPECT_LT(wrong_on, 1.75 * double(crossers)) << wrong_off << " -> " << wrong_on << ", crossers " << crossers;
}

TEST(Normals, DisconnectedPartsGetOneSeedEach) {
  Context ctx;
  auto a = shapes::sample(shapes::sphere(0.3), 3000, 0, 14);
  const auto b = shapes::sample(shapes::box(Vec3(1, 1, 1), Vec3(1.5, 1.4, 1.3)), 3000, 0, 15);
  a.points.insert(a.points.end(), b.points.begin(), b.points.end());
  a.normals.insert(a.normals.end(), b.normals.begin(), b.normals.end());
  const auto r = estimate_normals(ctx, a.points, NormalParams{});
  EXPECT_EQ(r.diagnostics.components, 2u);
  EXPECT_GT(correct_share(r.normals, a.normals), 0.995);
}

TEST(Normals, SameResultWhateverTheThreadCount) {
  const auto s = shapes::sample(shapes::l_shape(1, 0.4, 0.5), 8000, 0.003, 16);
  Context one, two;
  one.set_threads(1);
  two.set_threads(2);
  const auto a = estimate_normals(one, s.points, NormalParams{});
  const auto b = estimate_normals(two, s.points, NormalParams{});
  ASSERT_EQ(a.normals.size(), b.normals.size());
  for (std::size_t i = 0; i < a.normals.size(); ++i) ASSERT_EQ(a.normals[i], b.normals[i]) << i;
}

TEST(Normals, RadiusNeighbourhoodWorks) {
  Context ctx;
  const auto s = shapes::sample(shapes::cylinder(0.3, 1.0), 10000, 0, 17);
  NormalParams p;
  p.radius = 2.5;
  const auto r = estimate_normals(ctx, s.points, p);
  EXPECT_GT(r.diagnostics.spacing, 0);
  EXPECT_GT(correct_share(r.normals, s.normals), 0.995);
}

TEST(Normals, RejectsBadInput) {
  Context ctx;
  EXPECT_THROW(estimate_normals(ctx, {Vec3(0, 0, 0), Vec3(1, 0, 0)}, NormalParams{}), InputError);
  EXPECT_THROW(estimate_normals(ctx, {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(NAN, 0, 0)}, NormalParams{}), InputError);
  NormalParams p;
  p.orientation = "sideways";
  EXPECT_THROW(estimate_normals(ctx, {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)}, p), UsageError);
  p = {};
  p.k = 2;
  EXPECT_THROW(estimate_normals(ctx, {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)}, p), UsageError);
}

// Two faces meeting at a 30° edge (the narrowest of freeform's cap wedges are 35°), under noise
// σ ≈ 0.5δ. A PCA ball near the edge straddles both faces, and its plane is often the other face's;
// the acute-edge rule (wedge_angle) fits the two faces and gives each point its likelier face's
// line, or, where both faces stay likely (wedge_hedge), their blend, which lies within 90° of both
// outward normals. Measured (12k points, within 2δ of the edge): 267 points, of which 102 / 57 / 4
// carry the other face's line with the rule off / on / on with the hedge, and 0 / 0 / 144 a blend.
TEST(Normals, PointsNearAnAcuteEdgeGetTheirOwnFacesLine) {
  Context ctx;
  const double phi = 30 * M_PI / 180;
  const Vec3 na(0, 0, -1), nb(-std::sin(phi), 0, std::cos(phi));  // outward: away from the other face
  const auto s = shapes::sample({shapes::rectangle(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), na),
                                 shapes::rectangle(Vec3(0, 0, 0), Vec3(std::cos(phi), 0, std::sin(phi)),
                                                   Vec3(0, 1, 0), nb)},
                                12000, 0.0032, 21);
  const double delta = std::sqrt(2.0 / 12000);  // spacing of 12k points on area 2
  NormalParams p;
  p.orientation = "none";  // lines only: the faces are open
  const auto plain = estimate_normals(ctx, s.points, p);
  p.wedge_angle = 80;
  const auto own = estimate_normals(ctx, s.points, p);
  p.wedge_hedge = 0.1;
  const auto hedged = estimate_normals(ctx, s.points, p);
  // Near the edge (the clean sample within 2δ of it), which line each normal carries.
  auto count = [&](const std::vector<Vec3>& n, std::size_t& other, std::size_t& blend) {
    other = blend = 0;
    std::size_t near = 0;
    for (std::size_t i = 0; i < n.size(); ++i) {
      const Vec3& q = s.points[i];
      if (q.y() < 0.1 || q.y() > 0.9 || std::hypot(q.x(), q.z()) > 2 * delta + 0.0) continue;
      ++near;
      const Vec3 mine = s.normals[i], theirs = s.normals[i].dot(na) > 0.99 ? nb : na;
      const double m = std::abs(n[i].dot(mine)), t = std::abs(n[i].dot(theirs));
      other += t > std::cos(15 * M_PI / 180) && m < t;
      // Within 90° of both outward normals once turned to agree with the point's own.
      const Vec3 v = n[i].dot(mine) < 0 ? Vec3(-n[i]) : n[i];
      blend += v.dot(theirs) > 0.1 && v.dot(mine) > 0.1;
    }
    return near;
  };
  std::size_t o_plain, b_plain, o_own, b_own, o_hedged, b_hedged;
  const std::size_t near = count(plain.normals, o_plain, b_plain);
  count(own.normals, o_own, b_own);
  count(hedged.normals, o_hedged, b_hedged);
  const std::string msg = "near " + std::to_string(near) + ": other face's line plain / own / hedged " +
                          std::to_string(o_plain) + " / " + std::to_string(o_own) + " / " + std::to_string(o_hedged) +
                          ", blends " + std::to_string(b_plain) + " / " + std::to_string(b_own) + " / " +
                          std::to_string(b_hedged) + ", wedge points " + std::to_string(own.diagnostics.wedge_points);
  ASSERT_GT(near, 200u) << msg;
  EXPECT_GT(own.diagnostics.wedge_points, near) << msg;
  EXPECT_EQ(plain.diagnostics.wedge_points, 0u) << msg;
  EXPECT_LT(double(o_own), 0.8 * double(o_plain)) << msg;
  EXPECT_GT(hedged.diagnostics.wedge_blended, 0u) << msg;
  EXPECT_LT(double(o_hedged), 0.2 * double(o_plain)) << msg;
  EXPECT_GT(b_hedged, b_own + near / 10) << msg;
}

// A closed bicone whose rim is a 62° wedge (outward normals 118° apart; the screw head's rim is
// 117°), noise σ = one spacing as at 0.5% on 50k parts. A PCA ball at the rim holds both cones and
// its line is roughly one cone's: the other cone's points near the rim carry a line 30–60° off.
// The acute-edge planes (edge_angle) give them their own cone's line (fewer lines > 25° off), and
// with edge_hedge the points of uncertain face the blend, which is within 90° of both outward
// normals (fewer sign errors). On a box, whose edges are right angles, the rule must stay out.
// Measured: lines > 25° off 1,241 plain / 772 own face / 1,518 hedged; wrong signs 282 / 384 / 127
// (the own face's line is a sign error wherever the face is misjudged: 118° apart); box: 5 of
// 15,000 points changed, 0 wrong signs either way.
TEST(Normals, AcuteEdgePlanesGiveRimPointsTheirOwnFacesLine) {
  Context ctx;
  const auto s = shapes::sample(shapes::bicone(0.5, 0.3), 15000, 0.0075 * std::sqrt(2.0 + 0.36), 15);
  auto off_line = [&](const std::vector<Vec3>& n) {
    std::size_t c = 0;
    for (std::size_t i = 0; i < n.size(); ++i) c += std::abs(n[i].dot(s.normals[i])) < std::cos(25 * M_PI / 180);
    return c;
  };
  auto wrong = [](const std::vector<Vec3>& n, const std::vector<Vec3>& truth) {
    std::size_t c = 0;
    for (std::size_t i = 0; i < n.size(); ++i) c += n[i].dot(truth[i]) < 0;
    return c;
  };
  NormalParams p;
  const auto plain = estimate_normals(ctx, s.points, p);
  p.edge_angle = 100;
  const auto own = estimate_normals(ctx, s.points, p);
  p.edge_hedge = 0.1;
  const auto hedged = estimate_normals(ctx, s.points, p);
  const std::string msg = "off-line plain / own / hedged " + std::to_string(off_line(plain.normals)) + " / " +
                          std::to_string(off_line(own.normals)) + " / " + std::to_string(off_line(hedged.normals)) +
                          ", wrong " + std::to_string(wrong(plain.normals, s.normals)) + " / " +
                          std::to_string(wrong(own.normals, s.normals)) + " / " +
                          std::to_string(wrong(hedged.normals, s.normals)) + ", edge points " +
                          std::to_string(own.diagnostics.edge_points) + " of " +
                          std::to_string(own.diagnostics.edge_flagged) + ", blended " +
                          std::to_string(hedged.diagnostics.edge_blended);
  EXPECT_EQ(plain.diagnostics.edge_points, 0u) << msg;
  EXPECT_GT(own.diagnostics.edge_points, 200u) << msg;
  EXPECT_EQ(own.diagnostics.edge_blended, 0u) << msg;
  EXPECT_GT(hedged.diagnostics.edge_blended, 50u) << msg;
  EXPECT_LT(double(off_line(own.normals)), 0.8 * double(off_line(plain.normals))) << msg;
  EXPECT_LT(double(wrong(hedged.normals, s.normals)), 0.7 * double(wrong(plain.normals, s.normals))) << msg;

  const auto box = shapes::sample(shapes::box(Vec3(-0.5, -0.4, -0.3), Vec3(0.5, 0.4, 0.3)), 15000, 0.005 * 1.414, 16);
  p = {};
  const auto box_plain = estimate_normals(ctx, box.points, p);
  p.edge_angle = 100;
  p.edge_hedge = 0.1;
  const auto box_edge = estimate_normals(ctx, box.points, p);
  const std::string bmsg = "box: wrong " + std::to_string(wrong(box_plain.normals, box.normals)) + " / " +
                           std::to_string(wrong(box_edge.normals, box.normals)) + ", edge points " +
                           std::to_string(box_edge.diagnostics.edge_points) + " of " +
                           std::to_string(box_edge.diagnostics.edge_flagged);
  EXPECT_GT(box_edge.diagnostics.edge_flagged, 100u) << bmsg;
  EXPECT_LT(box_edge.diagnostics.edge_points, box.points.size() / 500) << bmsg;
  EXPECT_LE(wrong(box_edge.normals, box.normals), wrong(box_plain.normals, box.normals) + 2) << bmsg;
}

TEST(Normals, RejectsBadWedgeAndSheetParameters) {
  Context ctx;
  const std::vector<Vec3> pts{Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
  NormalParams p;
  p.wedge_angle = 180;
  EXPECT_THROW(estimate_normals(ctx, pts, p), UsageError);
  p = {};
  p.wedge_hedge = 0.6;
  EXPECT_THROW(estimate_normals(ctx, pts, p), UsageError);
  p = {};
  p.noise_sheets = 0.5;
  EXPECT_THROW(estimate_normals(ctx, pts, p), UsageError);
  p = {};
  p.edge_angle = 60;  // not an acute edge: right-angled ones would go through the rule
  EXPECT_THROW(estimate_normals(ctx, pts, p), UsageError);
  p = {};
  p.edge_hedge = 0.6;
  EXPECT_THROW(estimate_normals(ctx, pts, p), UsageError);
}

// A clean slab 1.4 spacings thick: the 12 nearest of a sheet point reach through the wall and the
// traversal carries its sign across. Dropping the edges whose ends lie off each other's tangent
// plane (sheet_elevation) leaves it the rims. Measured: 36 -> 23 wrong of 4000.
TEST(Normals, SparseSlabKeepsItsSheetsApart) {
  Context ctx;
  const double t = 0.02;
  const auto s = shapes::sample(shapes::box(Vec3(-0.5, -0.4, -t), Vec3(0.5, 0.4, t)), 4000, 0, 19);
  NormalParams p;
  p.sheet_elevation = 0;
  const auto off = estimate_normals(ctx, s.points, p);
  p.sheet_elevation = NormalParams{}.sheet_elevation;
  const auto on = estimate_normals(ctx, s.points, p);
  const double n = double(s.points.size());
  const double wrong_off = (1 - correct_share(off.normals, s.normals)) * n;
  const double wrong_on = (1 - correct_share(on.normals, s.normals)) * n;
  EXPECT_EQ(off.diagnostics.sheet_edges, 0u);
  EXPECT_GT(on.diagnostics.sheet_edges, 1000u);
  EXPECT_LT(wrong_on, 0.8 * wrong_off) << wrong_off << " -> " << wrong_on;
}

// Coincident points lie on no wall: the sheet rule keeps their edges (it used to drop all of
// them when σ = 0, leaving one orientation component per point).
TEST(Normals, CoincidentPointsKeepTheirOrientationEdges) {
  Context ctx;
  const std::vector<Vec3> points(40, Vec3(0.5, 0.5, 0.5));
  const auto r = estimate_normals(ctx, points, NormalParams{});
  EXPECT_EQ(r.diagnostics.sheet_edges, 0u);
  EXPECT_EQ(r.diagnostics.components, 1u);
}
