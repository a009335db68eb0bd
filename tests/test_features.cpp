// Stage 3: intersection curves of primitive pairs, corners, and whole feature networks on parts
// built in code with known sharp edges.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "features/features.hpp"
#include "features/intersection.hpp"

#include "core/context.hpp"
#include "core/errors.hpp"
#include "spatial/kdtree.hpp"
#include "test_features_shapes.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <numbers>

using namespace primrecon;
namespace ts = primrecon::testshapes;

namespace {

void expect_on_both(const Primitive& a, const Primitive& b, const Vec3& y) {
  EXPECT_NEAR(signed_distance(a, y), 0, 1e-10);
  EXPECT_NEAR(signed_distance(b, y), 0, 1e-10);
}

// Fraction of `a` within tau of `b`.
double within(const std::vector<Vec3>& a, const std::vector<Vec3>& b, double tau) {
  if (a.empty() || b.empty()) return 0;
  const KdTree tree(b);
  std::size_t ok = 0;
  for (const Vec3& p : a) {
    double d2;
    tree.nearest(p, &d2);
    ok += std::sqrt(d2) <= tau;
  }
  return double(ok) / double(a.size());
}

struct FeatureRun {
  ts::Sampled data;
  std::vector<Primitive> prims;
  std::vector<double> rms;
  std::vector<Vec3> normals;
  std::vector<Edge> edges;
  FeatureResult res;
};

FeatureRun run(const ts::Shape& s, std::size_t n, double noise, FeatureParams params = {}) {
  Context ctx;
  FeatureRun r;
  r.data = ts::sample(s, n, noise, 5);
  r.prims = ts::refit_all(s, r.data, r.rms);
  r.normals = ts::primitive_normals(r.data, r.prims);
  r.edges = ts::knn_graph(ctx, r.data.points);
  FeatureInput in{r.data.points, r.normals, r.data.segment, r.prims, r.rms, r.edges};
  r.res = detect_features(ctx, in, params);
  return r;
}

}  // namespace

TEST(Intersection, PlanePlaneIsTheClosestPointOnTheLine) {
  const Primitive a = ts::make_plane(Vec3(0, 0, 0.3), Vec3::UnitZ());
  const Primitive b = ts::make_plane(Vec3(0.5, 0, 0), Vec3::UnitX());
  const auto y = project_to_intersection(a, b, Vec3(0.45, 0.1, 0.27));
  ASSERT_TRUE(y);
  EXPECT_NEAR((*y - Vec3(0.5, 0.1, 0.3)).norm(), 0, 1e-12);
}

TEST(Intersection, PlaneSphereCircle) {
  const Primitive s{PrimitiveType::sphere, Vec3(0.1, 0, 0), Vec3::UnitZ(), 0.5, 0};
  const Primitive p = ts::make_plane(Vec3(0, 0, 0.3), Vec3(0, 0, 1));
  const auto y = project_to_intersection(p, s, Vec3(0.6, 0.05, 0.2));
  ASSERT_TRUE(y);
  expect_on_both(p, s, *y);
  EXPECT_NEAR(std::atan2(y->y(), y->x() - 0.1), std::atan2(0.05, 0.5), 1e-12);  // closest point of the circle
}

TEST(Intersection, ObliquePlaneCylinderNewtonReachesBothSurfaces) {
  const Primitive c{PrimitiveType::cylinder, Vec3::Zero(), Vec3::UnitZ(), 0.3, 0};
  const Primitive p = ts::make_plane(Vec3(0, 0, 0.1), Vec3(0.3, 0, 1));  // an ellipse
  const Vec3 x(0.32, 0.05, 0.0);
  const auto y = project_to_intersection(c, p, x);
  ASSERT_TRUE(y);
  expect_on_both(c, p, *y);
  EXPECT_LT((*y - x).norm(), 0.15);
}

TEST(Intersection, CylinderConeMeetOnTheCircleBetweenThem) {
  const ts::Shape s = ts::cone_on_cylinder();
  const Primitive& cyl = s.faces[0].prim;
  const Primitive& cone = s.faces[1].prim;
  const auto y = project_to_intersection(cyl, cone, Vec3(0.48, 0.02, 0.03));
  ASSERT_TRUE(y);
  expect_on_both(cyl, cone, *y);
  EXPECT_NEAR(y->z(), 0.0, 1e-10);
  EXPECT_NEAR(std::hypot(y->x(), y->y()), 0.5, 1e-10);
  // The tangent is horizontal (the circle), the normals differ by the cone's half-angle.
  EXPECT_NEAR(intersection_tangent(cyl, cone, *y).z(), 0, 1e-10);
}

TEST(Intersection, ParallelPlanesGiveNothing) {
  const Primitive a = ts::make_plane(Vec3(0, 0, 0), Vec3::UnitZ());
  const Primitive b = ts::make_plane(Vec3(0, 0, 1), Vec3::UnitZ());
  EXPECT_FALSE(project_to_intersection(a, b, Vec3(0, 0, 0.5)));
}

TEST(Intersection, CornerOfThreePlanes) {
  const ts::Shape b = ts::box();
  // faces: -x, +x, -y, +y, -z, +z
  const auto y = project_to_corner(b.faces[1].prim, b.faces[3].prim, b.faces[5].prim, Vec3(0.45, 0.35, 0.31));
  ASSERT_TRUE(y);
  EXPECT_NEAR((*y - Vec3(0.5, 0.4, 0.3)).norm(), 0, 1e-12);
}

TEST(Features, BoxGivesTwelveEdgesAndEightCornersOnTheTrueEdges) {
  const ts::Shape s = ts::box();
  const FeatureRun r = run(s, 20000, 0.005);
  EXPECT_EQ(r.res.diagnostics.corner_count, 8u);
  EXPECT_EQ(r.res.diagnostics.curve_count, 12u);
  EXPECT_EQ(r.res.diagnostics.pairs_rejected, 0u);
  const auto gt = ts::sample_edges(s, 10000);
  EXPECT_GT(within(r.res.positions, gt, 0.005), 0.99);  // precision
  EXPECT_GT(within(gt, r.res.positions, 0.005), 0.99);  // recall: continuous up to the corners
  // Corners are on the box's corners.
  for (int c : r.res.corners) EXPECT_NEAR(r.res.positions[c].cwiseAbs().x(), 0.5, 0.01);
  // Two normals per point, each on its own primitive, differing by ~90°.
  for (std::size_t i = 0; i < r.res.size(); ++i)
    if (r.res.segment_c[i] < 0) {
      EXPECT_NEAR(r.res.normal_a[i].dot(r.res.normal_b[i]), 0.0, 0.05);
    }
  // The curve network's edges are short (resampled at 0.5 δ).
  const double delta = r.res.diagnostics.delta;
  for (const Edge& e : r.res.curves.edges)
    EXPECT_LT((r.res.curves.vertices[e[0]] - r.res.curves.vertices[e[1]]).norm(), 1.01 * delta);
}

TEST(Features, RoundPartsGiveClosedCircles) {
  for (const ts::Shape& s : {ts::capped_cylinder(), ts::cone_on_cylinder(), ts::sphere_zone()}) {
    const FeatureRun r = run(s, 20000, 0.005);
    EXPECT_EQ(r.res.diagnostics.curve_count, s.edges.size()) << s.name;
    EXPECT_EQ(r.res.diagnostics.corner_count, 0u) << s.name;
    EXPECT_EQ(r.res.curves.edges.size(), r.res.size()) << s.name << ": closed loops have as many edges as points";
    const auto gt = ts::sample_edges(s, 10000);
    EXPECT_GT(within(r.res.positions, gt, 0.005), 0.99) << s.name;
    EXPECT_GT(within(gt, r.res.positions, 0.005), 0.99) << s.name;
  }
}

TEST(Features, SparseInputStillGetsContinuousEdges) {
  // 1,500 points: δ is ~0.05, so the edge points come from marching, not from neighbours.
  const ts::Shape s = ts::box();
  const FeatureRun r = run(s, 1500, 0.002);
  EXPECT_EQ(r.res.diagnostics.curve_count, 12u);
  const auto gt = ts::sample_edges(s, 10000);
  EXPECT_GT(within(gt, r.res.positions, 0.5 * r.res.diagnostics.delta), 0.98);
}

TEST(Features, SmoothSurfaceSplitIntoPlanesIsNotAFeature) {
  // A half cylinder cut into two patches, each approximated by a plane (§3.8, Fig. 16): the
  // planes' normals differ by 60°, but the data is smooth across the boundary.
  Context ctx;
  ts::Sampled d;
  Rng g = make_rng(2, 0);
  const double R = 0.5;
  for (int i = 0; i < 8000; ++i) {
    const double t = ts::kPi * (uniform01(g) - 0.5) * 2.0 / 3.0;  // ±60°
    const double z = uniform01(g) - 0.5;
    const Vec3 p(R * std::sin(t), z, R * std::cos(t));
    d.points.push_back(p);
    d.segment.push_back(t < 0 ? 0 : 1);
  }
  std::vector<Primitive> prims{ts::make_plane(Vec3(0, 0, R), Vec3(-std::sin(ts::kPi / 6), 0, std::cos(ts::kPi / 6))),
                               ts::make_plane(Vec3(0, 0, R), Vec3(std::sin(ts::kPi / 6), 0, std::cos(ts::kPi / 6)))};
  std::vector<Vec3> normals;
  for (std::size_t i = 0; i < d.points.size(); ++i) normals.push_back(prims[d.segment[i]].axis);
  const std::vector<double> rms{0.02, 0.02};
  const auto edges = ts::knn_graph(ctx, d.points);
  FeatureInput in{d.points, normals, d.segment, prims, rms, edges};
  const FeatureResult res = detect_features(ctx, in);
  EXPECT_GT(res.diagnostics.candidate_edges, 0u);
  EXPECT_EQ(res.diagnostics.pairs_rejected, 1u);
  EXPECT_EQ(res.size(), 0u);
}

namespace {

// Stage 3 on `pts` labelled `segment` with the exact primitives `prims` (their normals as the
// points' normals, their RMS as the patches'): the feature points found with `params`, and how many
// lie within c/2 of the y axis (the corner of the planes x = 0 and z = 0).
std::pair<std::size_t, std::size_t> features_near_corner(Context& ctx, const std::vector<Vec3>& pts, const std::vector<int>& segment,
                                                         const std::vector<Primitive>& prims, const FeatureParams& params, double c) {
  std::vector<double> rms(prims.size(), 0.0), count(prims.size(), 0.0);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const double d = signed_distance(prims[std::size_t(segment[i])], pts[i]);
    rms[std::size_t(segment[i])] += d * d, count[std::size_t(segment[i])] += 1;
  }
  for (std::size_t s = 0; s < prims.size(); ++s) rms[s] = std::sqrt(rms[s] / count[s]);
  std::vector<Vec3> normals;
  for (int s : segment) normals.push_back(prims[std::size_t(s)].axis);
  const auto edges = ts::knn_graph(ctx, pts);
  FeatureInput in{pts, normals, segment, prims, rms, edges};
  const FeatureResult res = detect_features(ctx, in, params);
  std::size_t at_corner = 0;
  for (const Vec3& y : res.positions) at_corner += std::hypot(y.x(), y.z()) < 0.5 * c + 1e-9;
  return {res.size(), at_corner};
}

// A convex 90° edge along y (material at x <= 0, z <= 0) whose corner is cut by a 45° chamfer of
// leg c, at noise sigma: the top face z = 0 and the side face x = 0 are patches 0 and 1, and the
// chamfer's points go to the nearer of the two, as the GA does with a band 2–5δ wide. Returns the
// feature points found with `params`, and how many lie within c/2 of the corner of the two planes.
std::pair<std::size_t, std::size_t> chamfer_features(double c, const FeatureParams& params) {
  Context ctx;
  Rng g = make_rng(4, 0);
  std::vector<Vec3> pts;
  std::vector<int> segment;
  const double sigma = 0.005;
  auto add = [&](const Vec3& p, int s) {
    pts.push_back(p + sigma * Vec3(standard_normal(g), standard_normal(g), standard_normal(g)));
    segment.push_back(s);
  };
  const double band = c * std::sqrt(2.0);
  const double total = 2 * (0.5 - c) + band;
  for (int i = 0; i < 12000; ++i) {
    const double u = uniform01(g) * total, y = uniform01(g) - 0.5;
    if (u < 0.5 - c) add(Vec3(-c - u, y, 0), 0);  // top face
    else if (u < 0.5 - c + band) {
      const double t = (u - (0.5 - c)) / band;  // 0 at the top face, 1 at the side face
      add(Vec3(-c + t * c, y, -t * c), t < 0.5 ? 0 : 1);
    } else add(Vec3(0, y, -c - (u - (0.5 - c + band))), 1);  // side face
  }
  const std::vector<Primitive> prims{ts::make_plane(Vec3::Zero(), Vec3::UnitZ()),
                                     ts::make_plane(Vec3::Zero(), Vec3::UnitX())};
  return features_near_corner(ctx, pts, segment, prims, params, c);
}

}  // namespace

TEST(Features, CornerOfPlanesAcrossAnAbsorbedChamferIsDropped) {
  // δ ≈ 0.009 here, so a chamfer of leg 0.03 is a band about 5δ wide: the two planes still meet
  // at a sharp angle in the data, but their corner lies 0.021 (4σ) off the part.
  FeatureParams off;
  off.support_rms = 0;
  off.fillet_min_samples = 0;  // the fillet test (the pair's median score) drops this curve as well
  const auto [found_off, corner_off] = chamfer_features(0.03, off);
  EXPECT_GT(corner_off, 100u);  // without the test: a feature curve at the corner of the planes
  const auto [found, corner] = chamfer_features(0.03, FeatureParams{});
  EXPECT_LT(corner, corner_off / 10);
  // A real edge (no chamfer) keeps its curve.
  const auto [edge_off, edge_corner_off] = chamfer_features(0.0, off);
  const auto [edge, edge_corner] = chamfer_features(0.0, FeatureParams{});
  EXPECT_GT(edge_off, 100u);
  EXPECT_GE(double(edge), 0.95 * double(edge_off));
  (void)found_off, (void)found, (void)edge_corner_off, (void)edge_corner;
}

namespace {

// The convex 90° edge of chamfer_features with a chamfer of leg c that the GA did fit as a patch of its own
// (patch 2, the plane x + z = -c) but whose outer strips (t < edge_share, t > 1 - edge_share across the band)
// went to the top and side faces: where the middle strip is narrower than the graph's reach, the two faces
// touch across it and their corner (the virtual edge at x = z = 0, c / sqrt(2) off the chamfer) becomes a
// curve. Returns the feature points found, and how many lie within c/2 of that corner.
std::pair<std::size_t, std::size_t> chamfer_patch_features(double c, double edge_share, const FeatureParams& params) {
  Context ctx;
  Rng g = make_rng(6, 0);
  std::vector<Vec3> pts;
  std::vector<int> segment;
  const double sigma = 0.002;
  auto add = [&](const Vec3& p, int s) {
    pts.push_back(p + sigma * Vec3(standard_normal(g), standard_normal(g), standard_normal(g)));
    segment.push_back(s);
  };
  const double band = c * std::sqrt(2.0);
  const double total = 2 * (0.5 - c) + band;
  for (int i = 0; i < 12000; ++i) {
    const double u = uniform01(g) * total, y = uniform01(g) - 0.5;
    if (u < 0.5 - c) add(Vec3(-c - u, y, 0), 0);
    else if (u < 0.5 - c + band) {
      const double t = (u - (0.5 - c)) / band;
      add(Vec3(-c + t * c, y, -t * c), t < edge_share ? 0 : (t > 1 - edge_share ? 1 : 2));
    } else add(Vec3(0, y, -c - (u - (0.5 - c + band))), 1);
  }
  const std::vector<Primitive> prims{ts::make_plane(Vec3::Zero(), Vec3::UnitZ()),
                                     ts::make_plane(Vec3::Zero(), Vec3::UnitX()),
                                     ts::make_plane(Vec3(-c, 0, 0), Vec3(1, 0, 1).normalized())};
  return features_near_corner(ctx, pts, segment, prims, params, c);
}

}  // namespace

TEST(Features, CornerOfTwoFacesBeyondAThirdPatchIsCut) {
  FeatureParams on;     // the default: the cut at 0.25 δ
  on.support_rms = 0;   // the data support test alone, when the strips are wide enough, already drops it
  FeatureParams off = on;
  off.cut_margin = 0;
  EXPECT_EQ(FeatureParams{}.cut_margin, 0.25);
  const auto [found_off, corner_off] = chamfer_patch_features(0.02, 0.25, off);
  const auto [found_on, corner_on] = chamfer_patch_features(0.02, 0.25, on);
  EXPECT_GT(corner_off, 50u);  // without the cut: a curve at the corner of the two faces, 0.014 off the part
  EXPECT_LT(corner_on, corner_off / 10);
  // The chamfer's own edges (patch 2 against each face) stay.
  EXPECT_GT(found_off - corner_off, 300u);
  EXPECT_GE(double(found_on - corner_on), 0.95 * double(found_off - corner_off));
}

namespace {

// The convex 90° edge of chamfer_features rounded by a fillet of radius r (a quarter cylinder about the line
// x = z = -r) at noise sigma (default 0.005; δ ≈ 0.009): the fillet's points go to the nearer of the two planes, as the GA
// splits a torus fillet between the plane and the cylinder it blends (Pump_Nut). The corner of the planes lies
// r (√2 - 1) off the fillet. Returns the feature points found, and how many lie within r/2 of that corner.
std::pair<std::size_t, std::size_t> fillet_features(double r, const FeatureParams& params, double sigma = 0.005) {
  Context ctx;
  Rng g = make_rng(8, 0);
  std::vector<Vec3> pts;
  std::vector<int> segment;
  auto add = [&](const Vec3& p, int s) {
    pts.push_back(p + sigma * Vec3(standard_normal(g), standard_normal(g), standard_normal(g)));
    segment.push_back(s);
  };
  const double arc = r * std::numbers::pi / 2;
  const double total = 2 * (0.5 - r) + arc;
  for (int i = 0; i < 12000; ++i) {
    const double u = uniform01(g) * total, y = uniform01(g) - 0.5;
    if (u < 0.5 - r) add(Vec3(-r - u, y, 0), 0);  // top face
    else if (u < 0.5 - r + arc) {
      const double t = (u - (0.5 - r)) / arc;  // 0 at the top face, 1 at the side face
      const double phi = t * std::numbers::pi / 2;
      add(Vec3(-r + r * std::sin(phi), y, -r + r * std::cos(phi)), t < 0.5 ? 0 : 1);
    } else add(Vec3(0, y, -r - (u - (0.5 - r + arc))), 1);  // side face
  }
  const std::vector<Primitive> prims{ts::make_plane(Vec3::Zero(), Vec3::UnitZ()),
                                     ts::make_plane(Vec3::Zero(), Vec3::UnitX())};
  return features_near_corner(ctx, pts, segment, prims, params, r);
}

}  // namespace

TEST(Features, EdgeOfPlanesAcrossASplitFilletIsDropped) {
  // A fillet of radius 0.018 (2δ, 3.6σ, Pump_Nut's torus at 0.5%): its sagitta is below the noise, so the data
  // support test keeps the planes' corner curve, 0.0075 (1.5σ) off the part.
  FeatureParams on;  // the default
  EXPECT_EQ(on.fillet_min_samples, 128);
  FeatureParams off = on;
  off.fillet_min_samples = 0;
  const auto [found_off, corner_off] = fillet_features(0.018, off);
  EXPECT_GT(corner_off, 100u);
  const auto [found_on, corner_on] = fillet_features(0.018, on);
  EXPECT_LT(corner_on, corner_off / 10);
  // A real edge (no fillet) keeps its curve, and a short curve is not judged.
  const auto [edge_off, edge_corner_off] = fillet_features(0.0, off);
  const auto [edge_on, edge_corner_on] = fillet_features(0.0, on);
  EXPECT_GT(edge_off, 100u);
  EXPECT_EQ(edge_on, edge_off);
  on.fillet_min_samples = 1000;  // the curve (length 1) has about 220 samples
  EXPECT_EQ(fillet_features(0.018, on).first, found_off);
  // On clean input a real edge scores about 0 too: not judged there.
  on.fillet_min_samples = 128;
  EXPECT_EQ(fillet_features(0.0, on, 0.0).first, fillet_features(0.0, off, 0.0).first);
  (void)edge_corner_off, (void)edge_corner_on, (void)found_on;
}

TEST(Features, SameOutputWhateverTheThreadCount) {
  const ts::Shape s = ts::cone_on_cylinder();
  Context c1, c2;
  c1.set_threads(1);
  c2.set_threads(2);
  const ts::Sampled d = ts::sample(s, 8000, 0.005, 9);
  std::vector<double> rms;
  const auto prims = ts::refit_all(s, d, rms);
  const auto normals = ts::primitive_normals(d, prims);
  const auto edges = ts::knn_graph(c1, d.points);
  FeatureInput in{d.points, normals, d.segment, prims, rms, edges};
  const FeatureResult a = detect_features(c1, in), b = detect_features(c2, in);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a.positions[i], b.positions[i]);
}

TEST(Features, AugmentedCloudFlagsTheNewPoints) {
  const FeatureRun r = run(ts::capped_cylinder(), 5000, 0.002);
  PointCloud cloud;
  cloud.positions = r.data.points;
  cloud.normals = r.normals;
  cloud.labels["segment"] = r.data.segment;
  const PointCloud out = augment_with_features(cloud, r.res);
  ASSERT_EQ(out.size(), cloud.size() + r.res.size());
  EXPECT_EQ(out.labels.at("is_feature")[0], 0);
  EXPECT_EQ(out.labels.at("is_feature").back(), 1);
  EXPECT_EQ(out.labels.at("segment").back(), r.res.segment_a.back());
  out.check_consistent();
}

TEST(Features, BadInputIsAnInputError) {
  Context ctx;
  std::vector<Vec3> pts(3, Vec3::Zero()), normals(2, Vec3::UnitZ());
  std::vector<int> seg(3, 0);
  std::vector<Primitive> prims(1);
  FeatureInput in{pts, normals, seg, prims, {}, {}};
  EXPECT_THROW(detect_features(ctx, in), InputError);
  std::vector<Vec3> normals3(3, Vec3::UnitZ());
  std::vector<int> seg_bad{0, 1, 0};
  FeatureInput in2{pts, normals3, seg_bad, prims, {}, {}};
  EXPECT_THROW(detect_features(ctx, in2), InputError);
}

TEST(Features, PrimitivesCrossingAtASmallAngleAtATangentJunctionGiveNoFeature) {
  // A plane z = 0 running tangentially into a fillet (cylinder of radius r along y), with the GA's
  // border 35° round the arc: the point normals across the border differ by 35°, so the border's
  // edges are candidates. The fillet's fitted cylinder (same axis) is 14% too large, so it crosses
  // the plane near the border, at 29°: below the sharp-edge angle, not a sharp edge.
  Context ctx;
  Rng g = make_rng(6, 0);
  const double r = 0.2, border = 35.0 * ts::kPi / 180.0;
  std::vector<Vec3> pts, normals;
  std::vector<int> segment;
  for (int i = 0; i < 12000; ++i) {
    const double y = uniform01(g) - 0.5, u = uniform01(g) * (0.5 + 0.5 * ts::kPi * r);
    if (u < 0.5) {
      pts.push_back(Vec3(u - 0.5, y, 0.0)), normals.push_back(Vec3::UnitZ()), segment.push_back(0);
      continue;
    }
    const double t = (u - 0.5) / r;  // 0 at the tangent line, π/2 at the bottom of the arc
    pts.push_back(Vec3(r * std::sin(t), y, -r + r * std::cos(t)));
    normals.push_back(t < border ? Vec3::UnitZ() : Vec3(std::sin(t), 0.0, std::cos(t)));
    segment.push_back(t < border ? 0 : 1);
  }
  Primitive fillet{PrimitiveType::cylinder, Vec3(0, 0, -r), Vec3::UnitY(), 1.14 * r, 0};
  const std::vector<Primitive> prims{ts::make_plane(Vec3::Zero(), Vec3::UnitZ()), fillet};
  const std::vector<double> rms{0.01, 0.01};
  const auto edges = ts::knn_graph(ctx, pts);
  FeatureInput in{pts, normals, segment, prims, rms, edges};
  // Clean, the arc bends by only ~10° within the dihedral test's 5δ, which rejects the pair; noise
  // lets such pairs through on real parts (l_bracket's fillets at 0.5%), so the test is relaxed here.
  FeatureParams params;
  params.min_data_angle_deg = 5;
  params.support_rms = 0;  // the data support test would drop this curve too; this tests the angle alone
  EXPECT_EQ(FeatureParams{}.min_crossing_angle_deg, 30.0);  // the default since session 12
  params.fillet_min_samples = 0;  // so would the fillet test on the real edge below: clean points, rms given as 0.01
  params.min_crossing_angle_deg = 30;
  const FeatureResult res = detect_features(ctx, in, params);
  EXPECT_GT(res.diagnostics.candidate_edges, 100u);
  EXPECT_EQ(res.diagnostics.pairs_rejected, 0u);  // the data test lets the pair through ...
  EXPECT_EQ(res.size(), 0u);                       // ... the primitives' angle where they cross does not
  // The same junction as a real edge: the plane meets a 45° plane through the border line.
  const Vec3 at(r * std::sin(border), 0, -r + r * std::cos(border));
  std::vector<Vec3> pts2;
  std::vector<Vec3> normals2;
  const Vec3 n45 = Vec3(1, 0, 1).normalized();
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (segment[i] == 0 && pts[i].x() < at.x()) {
      pts2.push_back(Vec3(std::min(pts[i].x(), at.x()), pts[i].y(), 0.0)), normals2.push_back(Vec3::UnitZ());
      continue;
    }
    const double s = (pts[i].x() - at.x()) + 0.001;  // along the 45° plane, from its edge at x = at.x()
    pts2.push_back(Vec3(at.x() + s / std::sqrt(2.0), pts[i].y(), -s / std::sqrt(2.0)));
    normals2.push_back(n45);
  }
  std::vector<int> segment2(pts2.size());
  for (std::size_t i = 0; i < pts2.size(); ++i) segment2[i] = normals2[i].x() > 0 ? 1 : 0;
  const std::vector<Primitive> prims2{ts::make_plane(Vec3::Zero(), Vec3::UnitZ()), ts::make_plane(Vec3(at.x(), 0, 0), n45)};
  const auto edges2 = ts::knn_graph(ctx, pts2);
  FeatureInput in2{pts2, normals2, segment2, prims2, rms, edges2};
  EXPECT_GT(detect_features(ctx, in2, params).size(), 100u);
}

namespace {

// The convex 90° edge along y of chamfer_features (top face z = 0 = patch 0, side face x = 0 = patch 1, σ = 0.005)
// without a chamfer, with a strip of the top face (|x + 0.25| < 0.02) given to a third patch whose primitive is
// the plane x = -0.25, as the GA leaves stray points of a face's plane across a neighbouring face (l_bracket's
// plane x = -0.35 across its outer fillet). Returns the feature points found with `params`, how many lie within
// 0.01 of the true edge (x = z = 0), and how many within 0.01 of the stray strip's line (x = -0.25, z = 0).
std::array<std::size_t, 3> stray_strip_features(const FeatureParams& params) {
  Context ctx;
  Rng g = make_rng(8, 0);
  std::vector<Vec3> pts;
  std::vector<int> segment;
  const double sigma = 0.005;
  for (int i = 0; i < 12000; ++i) {
    const double u = uniform01(g), y = uniform01(g) - 0.5;
    const Vec3 p = u < 0.5 ? Vec3(-u, y, 0) : Vec3(0, y, -(u - 0.5));
    pts.push_back(p + sigma * Vec3(standard_normal(g), standard_normal(g), standard_normal(g)));
    segment.push_back(u >= 0.5 ? 1 : (std::abs(p.x() + 0.25) < 0.02 ? 2 : 0));
  }
  const std::vector<Primitive> prims{ts::make_plane(Vec3::Zero(), Vec3::UnitZ()),
                                     ts::make_plane(Vec3::Zero(), Vec3::UnitX()),
                                     ts::make_plane(Vec3(-0.25, 0, 0), Vec3::UnitX())};
  std::vector<double> rms(prims.size(), 0.0), count(prims.size(), 0.0);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const double d = signed_distance(prims[std::size_t(segment[i])], pts[i]);
    rms[std::size_t(segment[i])] += d * d, count[std::size_t(segment[i])] += 1;
  }
  for (std::size_t s = 0; s < prims.size(); ++s) rms[s] = std::sqrt(rms[s] / count[s]);
  std::vector<Vec3> normals;
  for (int s : segment) normals.push_back(prims[std::size_t(s)].axis);
  const auto edges = ts::knn_graph(ctx, pts);
  FeatureInput in{pts, normals, segment, prims, rms, edges};
  const FeatureResult res = detect_features(ctx, in, params);
  std::size_t at_edge = 0, at_strip = 0;
  for (const Vec3& y : res.positions) {
    at_edge += std::hypot(y.x(), y.z()) < 0.01;
    at_strip += std::hypot(y.x() + 0.25, y.z()) < 0.01;
  }
  return {res.size(), at_edge, at_strip};
}

}  // namespace

TEST(Features, CurveThroughTheMiddleOfAFaceIsDroppedByTheFaceSideTest) {
  // The strip is flat, so the data dihedral test alone would reject its pair; stray points on a curved
  // strip pass it (l_bracket at 0.5%), so it is relaxed here to test the face-side test alone.
  FeatureParams on;  // the default: the test at 0.25 with 96 points
  on.min_data_angle_deg = 0;
  FeatureParams off = on;
  off.side_fraction = 0;
  EXPECT_EQ(FeatureParams{}.side_fraction, 0.25);
  EXPECT_EQ(FeatureParams{}.side_k, 96);
  const auto [found_off, edge_off, strip_off] = stray_strip_features(off);
  const auto [found_on, edge_on, strip_on] = stray_strip_features(on);
  EXPECT_GT(strip_off, 100u);  // without the test: curves of the strip's plane with the top face, across it
  EXPECT_LT(strip_on, strip_off / 10 + 1);
  EXPECT_GT(edge_off, 150u);  // the true edge keeps its curve
  EXPECT_GE(double(edge_on), 0.95 * double(edge_off));
  (void)found_off, (void)found_on;
}

namespace {

// A convex 90° edge along y (top face z = 0 = patch 0, side face x = 0 = patch 1, σ = 0.005, 12000 points). With
// `unlabelled_half`, the side face's points within 0.1 of the edge at y > 0 have no patch (as the GA labels only
// part of a narrow face); with `face_ends`, the side face stops at y = 0 and the top face runs on to x = 0.5 there
// (the edge ends). Returns the feature points within 0.01 of the edge line with y > 0.05.
std::size_t edge_features_beyond_half(bool unlabelled_half, bool face_ends, const FeatureParams& params) {
  Context ctx;
  Rng g = make_rng(9, 0);
  std::vector<Vec3> pts;
  std::vector<int> segment;
  const double sigma = 0.005;
  for (int i = 0; i < 12000; ++i) {
    const double u = uniform01(g), y = uniform01(g) - 0.5;
    Vec3 p = u < 0.5 ? Vec3(-u, y, 0) : Vec3(0, y, -(u - 0.5));
    if (face_ends && y > 0 && u >= 0.5) p = Vec3(u - 0.5, y, 0);  // the top face beyond x = 0 instead
    pts.push_back(p + sigma * Vec3(standard_normal(g), standard_normal(g), standard_normal(g)));
    segment.push_back(std::abs(p.z()) < 1e-12 ? 0 : (unlabelled_half && y > 0 && p.z() > -0.1 ? -1 : 1));
  }
  const std::vector<Primitive> prims{ts::make_plane(Vec3::Zero(), Vec3::UnitZ()),
                                     ts::make_plane(Vec3::Zero(), Vec3::UnitX())};
  const std::vector<double> rms{sigma, sigma};
  std::vector<Vec3> normals;
  for (int s : segment) normals.push_back(s >= 0 ? prims[std::size_t(s)].axis : Vec3::UnitX());
  const auto edges = ts::knn_graph(ctx, pts);
  FeatureInput in{pts, normals, segment, prims, rms, edges};
  const FeatureResult res = detect_features(ctx, in, params);
  std::size_t beyond = 0;
  for (const Vec3& y : res.positions) beyond += y.y() > 0.05 && std::hypot(y.x(), y.z()) < 0.01;
  return beyond;
}

}  // namespace

TEST(Features, DataExtensionMarchesAlongAnEdgeWhoseFaceIsPartlyUnlabelled) {
  FeatureParams off;
  FeatureParams on;
  on.extend_min_side = 5;
  EXPECT_EQ(FeatureParams{}.extend_min_side, 0);
  const std::size_t full = edge_features_beyond_half(false, false, off);
  EXPECT_GT(full, 80u);  // the edge labelled all along: ~0.45 / (0.5 δ) samples beyond y = 0.05
  EXPECT_LT(edge_features_beyond_half(true, false, off), full / 10);  // without the extension the curve stops at y = 0
  EXPECT_GE(double(edge_features_beyond_half(true, false, on)), 0.9 * double(full));
  // Where the side face really ends, the data shows no edge: the extension stops.
  EXPECT_LT(edge_features_beyond_half(false, true, on), full / 10);
}

// keep_features removes points with their curve edges and corners, and renumbers the rest.
TEST(Features, KeepFeaturesRenumbersCurvesAndCorners) {
  FeatureResult f;
  for (int i = 0; i < 4; ++i) {
    f.positions.push_back(Vec3(i, 0, 0));
    f.normal.push_back(Vec3(0, 0, 1));
    f.normal_a.push_back(Vec3(0, 0, 1));
    f.normal_b.push_back(Vec3(0, 1, 0));
    f.segment_a.push_back(0);
    f.segment_b.push_back(1);
    f.segment_c.push_back(-1);
    f.curve.push_back(i == 3 ? -1 : 7);
  }
  f.corners = {3};
  f.curves.vertices = f.positions;
  f.curves.edges = {{0, 1}, {1, 2}, {2, 3}};
  f.curves.edge_labels["curve"] = {7, 7, 7};
  EXPECT_EQ(keep_features(f, {1, 0, 1, 1}), 1u);
  ASSERT_EQ(f.size(), 3u);
  EXPECT_EQ(f.positions[1], Vec3(2, 0, 0));
  ASSERT_EQ(f.curves.edges.size(), 1u);
  EXPECT_EQ(f.curves.edges[0][0], 1);
  EXPECT_EQ(f.curves.edges[0][1], 2);
  EXPECT_EQ(f.curves.edge_labels.at("curve"), std::vector<int>{7});
  EXPECT_EQ(f.corners, std::vector<int>{2});
  EXPECT_EQ(f.diagnostics.corner_count, 1u);
  EXPECT_EQ(f.curves.vertices.size(), 3u);
  EXPECT_THROW(keep_features(f, {1}), InternalError);
}
