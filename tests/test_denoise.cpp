// Stage 4: the gradient of equation (3.1), denoising quality on parts built in code, feature points
// kept in place, fitting-quality weights, outliers, normal re-estimation.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "denoise/denoise.hpp"

#include "core/context.hpp"
#include "core/errors.hpp"
#include "features/features.hpp"
#include "test_features_shapes.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

using namespace primrecon;
namespace ts = primrecon::testshapes;

namespace {

double precision(const ts::SurfaceDistance& dist, const std::vector<Vec3>& pts, double tau) {
  std::size_t ok = 0;
  for (const Vec3& p : pts) ok += dist(p) < tau;
  return double(ok) / double(pts.size());
}

}  // namespace

TEST(DenoiseObjective, GradientMatchesFiniteDifferences) {
  Context ctx;
  Rng g = make_rng(4, 0);
  detail::DenoiseObjective obj;
  const int m = 30;
  for (int i = 0; i < m; ++i) {
    obj.p.push_back(Vec3(uniform01(g), uniform01(g), 0.2 * uniform01(g)) * 3.0);
    obj.n.push_back(Vec3(0.2 * uniform01(g), 0.1, 1).normalized());
    obj.w.push_back(0.5 + uniform01(g));
    obj.xi.push_back(0.01 + uniform01(g));
    obj.lambda.push_back(i % 3 == 0 ? 0.0 : uniform01(g));  // some points without a pull
    obj.target.push_back(uniform01(g) - 0.5);
  }
  obj.offsets.push_back(0);
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < m; ++j)
      if (j != i && (obj.p[i] - obj.p[j]).norm() < 1.5) obj.nbr.push_back(j);
    obj.offsets.push_back(int(obj.nbr.size()));
  }
  ASSERT_GT(obj.nbr.size(), 100u);
  obj.prepare();
  std::vector<double> x(m), grad, tmp;
  for (double& v : x) v = uniform01(g) - 0.5;
  obj(ctx, x, grad);
  for (int i = 0; i < m; ++i) {
    const double h = 1e-6;
    std::vector<double> xp = x, xm = x;
    xp[i] += h;
    xm[i] -= h;
    const double fd = (obj(ctx, xp, tmp) - obj(ctx, xm, tmp)) / (2 * h);
    EXPECT_NEAR(grad[i], fd, 1e-6 * (1 + std::abs(fd))) << "variable " << i;
  }
}

struct DenoiseCase {
  ts::Sampled data;
  std::vector<Vec3> points, normals;
  std::vector<int> segment, is_feature;
  std::vector<double> rms;
  std::vector<Primitive> prims;
};

// Noisy samples + primitive normals + stage-3 feature points, as the pipeline hands them over.
DenoiseCase make_case(const ts::Shape& s, std::size_t n, double noise) {
  Context ctx;
  DenoiseCase c;
  c.data = ts::sample(s, n, noise, 21);
  c.prims = ts::refit_all(s, c.data, c.rms);
  const auto nrm = ts::primitive_normals(c.data, c.prims);
  const auto edges = ts::knn_graph(ctx, c.data.points);
  const FeatureResult f = detect_features(ctx, {c.data.points, nrm, c.data.segment, c.prims, c.rms, edges});
  c.points = c.data.points;
  c.normals = nrm;
  c.segment = c.data.segment;
  c.is_feature.assign(n, 0);
  for (std::size_t i = 0; i < f.size(); ++i) {
    c.points.push_back(f.positions[i]);
    c.normals.push_back(f.normal[i]);
    c.segment.push_back(f.segment_a[i]);
    c.is_feature.push_back(1);
  }
  return c;
}

TEST(Denoise, HalfPercentNoiseEndsWithinTauOfTheSurface) {
  for (const ts::Shape& s : {ts::box(), ts::cone_on_cylinder()}) {
    Context ctx;
    const DenoiseCase c = make_case(s, 20000, 0.005);
    const ts::SurfaceDistance dist(s);
    const double before = precision(dist, c.points, 0.005);
    const DenoiseResult r = denoise(ctx, {c.points, c.normals, c.segment, c.rms, {}, c.is_feature, c.prims});
    const double after = precision(dist, r.points, 0.005);
    EXPECT_LT(before, 0.6) << s.name;
    EXPECT_GT(after, 0.99) << s.name << " (noisy input: " << before << ")";
    EXPECT_GT(r.diagnostics.iterations, 0) << s.name;
    EXPECT_LT(r.diagnostics.objective_after, 0.5 * r.diagnostics.objective_before) << s.name;
    // Feature points keep their positions.
    for (std::size_t k = 0; k < r.index.size(); ++k)
      if (c.is_feature[r.index[k]]) {
        ASSERT_EQ(r.points[k], c.points[r.index[k]]);
      }
  }
}

TEST(Denoise, OnePercentNoiseIsPulledOntoTheFittedPrimitives) {
  // At 1% noise a 2δ neighbourhood alone cannot reach τ; the pull onto the primitives (fitted to
  // whole patches) can. Without it (weight 0, the paper's eq. 3.1) precision stays far lower.
  Context ctx;
  const ts::Shape s = ts::cone_on_cylinder();
  const DenoiseCase c = make_case(s, 12000, 0.010);
  const ts::SurfaceDistance dist(s);
  const DenoiseInput in{c.points, c.normals, c.segment, c.rms, {}, c.is_feature, c.prims};
  DenoiseParams paper;
  paper.primitive_weight = 0;
  const DenoiseResult with = denoise(ctx, in), without = denoise(ctx, in, paper);
  const double p_with = precision(dist, with.points, 0.005), p_without = precision(dist, without.points, 0.005);
  EXPECT_GT(p_with, 0.97);
  EXPECT_GT(p_with, p_without + 0.05) << p_without;
  EXPECT_GT(with.diagnostics.pulled, c.data.points.size() * 9 / 10);
  EXPECT_EQ(without.diagnostics.pulled, 0u);
  // A true primitive: its RMS is what the local noise explains (the local estimate reads ~30% low
  // at 1% noise: a 2δ ball around a point off the surface holds more neighbours on its side).
  EXPECT_GT(with.diagnostics.mean_fit_ratio, 0.9);
  EXPECT_LT(with.diagnostics.mean_fit_ratio, 1.7);
}

TEST(Denoise, NoPullTowardsAPrimitiveThatOnlyApproximatesTheSurface) {
  // A gently curved sheet (sag 0.03 over the width) labelled as one plane: the plane's RMS is many
  // times the 0.1% noise, so the points must stay on the sheet, not move onto the plane.
  Context ctx;
  Rng g = make_rng(9, 0);
  std::vector<Vec3> pts, nrm;
  std::vector<int> seg;
  for (int i = 0; i < 6000; ++i) {
    const double x = uniform01(g) - 0.5, y = uniform01(g) - 0.5;
    pts.push_back(Vec3(x, y, 0.12 * x * x + 0.001 * standard_normal(g)));
    nrm.push_back(Vec3::UnitZ());
    seg.push_back(0);
  }
  const std::vector<Primitive> plane{Primitive{PrimitiveType::plane, Vec3(0, 0, 0.01), Vec3::UnitZ(), 0, 0}};
  const std::vector<double> rms{0.011};
  const DenoiseResult r = denoise(ctx, {pts, nrm, seg, rms, {}, {}, plane});
  EXPECT_EQ(r.diagnostics.pulled, 0u);
  EXPECT_GT(r.diagnostics.mean_fit_ratio, 3.0);
  // So the result is the paper's objective alone, and the points stay on the sheet (mean |z error|
  // of the input: 0.8 × 0.001); the plane is 0.01 away on average.
  DenoiseParams paper;
  paper.primitive_weight = 0;
  const DenoiseResult q = denoise(ctx, {pts, nrm, seg, rms, {}, {}, plane}, paper);
  ASSERT_EQ(q.points.size(), r.points.size());
  double err = 0;
  for (std::size_t k = 0; k < r.points.size(); ++k) {
    ASSERT_EQ(r.points[k], q.points[k]);
    err += std::abs(r.points[k].z() - 0.12 * r.points[k].x() * r.points[k].x());
  }
  EXPECT_LT(err / double(r.points.size()), 0.0015);
}

TEST(Denoise, PointsLabelledAcrossASharpEdgeTakeTheRightPrimitive) {
  // The GA places a border between two faces only within the noise: here half the points within
  // 2δ of a box edge carry the other face's label (and its normal). Pulled onto that primitive
  // they would land on its extension past the edge, off the part; relabelled they end on their
  // own face.
  Context ctx;
  const ts::Shape s = ts::box();
  ts::Sampled d = ts::sample(s, 10000, 0.005, 5);
  std::vector<double> rms;
  const std::vector<Primitive> prims = ts::refit_all(s, d, rms);  // fitted with the true labels
  const double delta = average_spacing(ctx, d.points);
  const Vec3 e(0.5, 0.4, 0.3);
  Rng g = make_rng(5, 1);
  std::vector<char> wrong(d.points.size(), 0);
  for (std::size_t i = 0; i < d.points.size(); ++i) {
    const int f = d.segment[i], ax = f / 2;
    for (int f2 = 0; f2 < 6; ++f2) {
      const int ax2 = f2 / 2;
      const double sg2 = f2 % 2 ? 1.0 : -1.0;
      if (ax2 == ax || e[ax2] - sg2 * d.clean[i][ax2] > 2 * delta || uniform01(g) < 0.5) continue;
      d.segment[i] = f2;
      wrong[i] = 1;
      break;
    }
  }
  std::vector<Vec3> nrm;
  for (std::size_t i = 0; i < d.points.size(); ++i) {
    const Vec3 v = normal_at(prims[std::size_t(d.segment[i])], d.points[i]);
    nrm.push_back(v.dot(s.faces[std::size_t(d.segment[i])].prim.axis) < 0 ? Vec3(-v) : v);
  }
  const DenoiseInput in{d.points, nrm, d.segment, rms, {}, {}, prims};
  DenoiseParams relabel;  // off by default (the pipeline's projection relabels too)
  relabel.relabel_radius = 2;
  const DenoiseResult on = denoise(ctx, in, relabel), off = denoise(ctx, in);
  const ts::SurfaceDistance dist(s);
  const auto wrong_precision = [&](const DenoiseResult& r) {
    std::size_t ok = 0, n = 0;
    for (std::size_t k = 0; k < r.points.size(); ++k)
      if (wrong[std::size_t(r.index[k])]) ++n, ok += dist(r.points[k]) < 0.005;
    return double(ok) / double(n);
  };
  std::size_t n_wrong = 0;
  for (char w : wrong) n_wrong += w;
  ASSERT_GT(n_wrong, 300u);
  EXPECT_GT(on.diagnostics.relabelled, n_wrong / 2);
  EXPECT_EQ(off.diagnostics.relabelled, 0u);
  EXPECT_GT(wrong_precision(on), 0.97);
  EXPECT_GT(wrong_precision(on), wrong_precision(off) + 0.1) << wrong_precision(off);
  EXPECT_GT(precision(dist, on.points, 0.005), precision(dist, off.points, 0.005));
}

TEST(Denoise, BiasOfAPrimitiveThatApproximatesTheSurfaceIsCorrected) {
  // A sheet with a gentle wave (amplitude 0.004, as large as the noise) labelled as one plane: the
  // plane's fit error is only 1.2x the noise, so the patch is trusted, yet pulling the points onto
  // the plane itself would leave them up to 0.004 off the sheet. The local fit of the residuals
  // recovers the wave.
  Context ctx;
  Rng g = make_rng(11, 0);
  std::vector<Vec3> pts, nrm;
  std::vector<int> seg;
  const auto wave = [](double x) { return 0.004 * std::sin(2 * std::numbers::pi * x); };
  double sq = 0;
  for (int i = 0; i < 8000; ++i) {
    const double x = uniform01(g) - 0.5, y = uniform01(g) - 0.5;
    pts.push_back(Vec3(x, y, wave(x) + 0.004 * standard_normal(g)));
    nrm.push_back(Vec3::UnitZ());
    seg.push_back(0);
    sq += pts.back().z() * pts.back().z();
  }
  const std::vector<Primitive> plane{Primitive{PrimitiveType::plane, Vec3::Zero(), Vec3::UnitZ(), 0, 0}};
  const std::vector<double> rms{std::sqrt(sq / 8000)};
  DenoiseParams corrected;  // off by default
  corrected.bias_radius = 6;
  const DenoiseResult r = denoise(ctx, {pts, nrm, seg, rms, {}, {}, plane}, corrected);
  const DenoiseResult q = denoise(ctx, {pts, nrm, seg, rms, {}, {}, plane});
  EXPECT_GT(r.diagnostics.pulled, 7000u);
  EXPECT_GT(r.diagnostics.mean_abs_bias, 0.001);
  const auto mean_error = [&](const DenoiseResult& res) {
    double err = 0;
    for (const Vec3& p : res.points) err += std::abs(p.z() - wave(p.x()));
    return err / double(res.points.size());
  };
  EXPECT_LT(mean_error(q), 0.004);  // on the plane: 2/pi x 0.004 = 0.0025 off the sheet, plus noise
  EXPECT_GT(mean_error(q), 0.002);
  EXPECT_LT(mean_error(r), 0.6 * mean_error(q)) << mean_error(q);
}

TEST(Denoise, BiasOfAnExactPrimitiveIsSignificantAtTheStatedRate) {
  // A noisy plane labelled with the exact plane: the bias test at 2 standard errors should flag
  // about 4.6% of the points. Neighbours chosen by 3D distance leaned towards each point's own noise
  // (the intercept's variance was 2x the stated one) and flagged 15%.
  Context ctx;
  Rng g = make_rng(21, 3);
  std::vector<Vec3> pts, nrm;
  std::vector<int> seg;
  for (int i = 0; i < 20000; ++i) {
    pts.push_back(Vec3(uniform01(g) - 0.5, uniform01(g) - 0.5, 0.008 * standard_normal(g)));
    nrm.push_back(Vec3::UnitZ());
    seg.push_back(0);
  }
  const std::vector<Primitive> plane{Primitive{PrimitiveType::plane, Vec3::Zero(), Vec3::UnitZ(), 0, 0}};
  const std::vector<double> rms{0.008};
  for (int degree : {1, 2}) {
    DenoiseParams dp;
    dp.bias_radius = 6;
    dp.bias_degree = degree;
    const DenoiseResult r = denoise(ctx, {pts, nrm, seg, rms, {}, {}, plane}, dp);
    std::size_t flagged = 0, inner = 0;
    for (std::size_t k = 0; k < r.points.size(); ++k) {
      const Vec3& p = pts[std::size_t(r.index[k])];
      if (std::max(std::abs(p.x()), std::abs(p.y())) > 0.4) continue;  // away from the sheet's border
      ++inner;
      flagged += r.bias[k] != 0;
    }
    const double rate = double(flagged) / double(inner);
    EXPECT_GT(rate, 0.01) << degree;
    EXPECT_LT(rate, 0.08) << degree;
  }
}

TEST(Denoise, WellFittedPatchesMoveLeast) {
  // One noisy plane split into two patches; patch 0 reports a 10x smaller fitting error.
  Context ctx;
  Rng g = make_rng(8, 0);
  std::vector<Vec3> pts, nrm;
  std::vector<int> seg;
  for (int i = 0; i < 6000; ++i) {
    const double x = uniform01(g) - 0.5, y = uniform01(g) - 0.5;
    pts.push_back(Vec3(x, y, 0.004 * standard_normal(g)));
    nrm.push_back(Vec3::UnitZ());
    seg.push_back(x < 0 ? 0 : 1);
  }
  const std::vector<double> rms{0.0004, 0.004};
  DenoiseParams p;
  p.xi = 1.0;
  const DenoiseResult r = denoise(ctx, {pts, nrm, seg, rms, {}, {}, {}}, p);
  double move[2] = {0, 0}, cnt[2] = {0, 0};
  for (std::size_t k = 0; k < r.index.size(); ++k) {
    const int s = seg[r.index[k]];
    if (std::abs(pts[r.index[k]].x()) < 0.05) continue;  // away from the shared border
    move[s] += std::abs(r.displacement[k]);
    cnt[s] += 1;
  }
  EXPECT_LT(move[0] / cnt[0], 0.7 * move[1] / cnt[1]);
}

TEST(Denoise, OutliersAreRemoved) {
  Context ctx;
  const ts::Shape s = ts::capped_cylinder();
  ts::Sampled d = ts::sample(s, 10000, 0.002, 3);
  std::vector<Vec3> pts = d.points, nrm = d.normals;
  Rng g = make_rng(5, 0);
  for (int i = 0; i < 100; ++i) {  // 1% outliers in the bounding box, a shell off the surface
    Vec3 p(uniform01(g) - 0.5, uniform01(g) - 0.5, uniform01(g) - 0.5);
    p = p.normalized() * (0.8 + 0.2 * uniform01(g));
    pts.push_back(p);
    nrm.push_back(Vec3::UnitZ());
  }
  const DenoiseResult r = denoise(ctx, {pts, nrm, {}, {}, {}, {}, {}});
  std::size_t caught = 0;
  for (int i : r.removed) caught += i >= 10000;
  EXPECT_GE(caught, 95u);
  EXPECT_LE(r.removed.size() - caught, 20u);
  EXPECT_EQ(r.points.size() + r.removed.size(), pts.size());
}

TEST(Denoise, SecondStageImprovesPerturbedNormals) {
  Context ctx;
  const ts::Shape s = ts::sphere_zone();
  ts::Sampled d = ts::sample(s, 15000, 0.002, 6);
  Rng g = make_rng(6, 1);
  std::vector<Vec3> nrm;
  for (const Vec3& n : d.normals)
    nrm.push_back((n + 0.15 * Vec3(standard_normal(g), standard_normal(g), standard_normal(g))).normalized());
  auto mean_error = [&](const std::vector<Vec3>& ns, const std::vector<int>& idx) {
    double e = 0;
    for (std::size_t k = 0; k < idx.size(); ++k) e += std::acos(std::min(1.0, ns[k].dot(d.normals[idx[k]])));
    return e / double(idx.size());
  };
  std::vector<int> all(d.points.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = int(i);
  const DenoiseResult r = denoise(ctx, {d.points, nrm, d.segment, {}, {}, {}, {}});
  const double before = mean_error(nrm, all), after = mean_error(r.normals, r.index);
  EXPECT_LT(after, 0.5 * before) << before << " -> " << after;
  EXPECT_GT(r.diagnostics.normals_updated, d.points.size() / 2);
}

TEST(Denoise, SameOutputWhateverTheThreadCount) {
  const DenoiseCase c = make_case(ts::box(), 5000, 0.005);
  Context c1, c2;
  c1.set_threads(1);
  c2.set_threads(2);
  const DenoiseInput in{c.points, c.normals, c.segment, c.rms, {}, c.is_feature, c.prims};
  const DenoiseResult a = denoise(c1, in), b = denoise(c2, in);
  ASSERT_EQ(a.points.size(), b.points.size());
  for (std::size_t i = 0; i < a.points.size(); ++i) ASSERT_EQ(a.points[i], b.points[i]);
}

TEST(Denoise, BadInputIsAnInputError) {
  Context ctx;
  std::vector<Vec3> pts(5, Vec3::Zero()), nrm(4, Vec3::UnitZ());
  EXPECT_THROW(denoise(ctx, {pts, nrm, {}, {}, {}, {}, {}}), InputError);
  std::vector<Vec3> nrm5(5, Vec3::UnitZ());
  pts[2].x() = std::nan("");
  EXPECT_THROW(denoise(ctx, {pts, nrm5, {}, {}, {}, {}, {}}), InputError);
}

namespace {

// A noisy square sheet z = height(x, y) + noise, labelled with the plane z = 0 (segment 0).
struct Sheet {
  std::vector<Vec3> points, normals;
  std::vector<int> segment;
  std::vector<Primitive> plane{Primitive{PrimitiveType::plane, Vec3::Zero(), Vec3::UnitZ(), 0, 0}};
  std::vector<double> rms{0.008};
};

template <class Height>
Sheet noisy_sheet(std::size_t n, double sigma, Height height) {
  Rng g = make_rng(33, 1);
  Sheet s;
  for (std::size_t i = 0; i < n; ++i) {
    const double x = uniform01(g) - 0.5, y = uniform01(g) - 0.5;
    s.points.push_back(Vec3(x, y, height(x, y) + sigma * standard_normal(g)));
    s.normals.push_back(Vec3::UnitZ());
    s.segment.push_back(0);
  }
  return s;
}

}  // namespace

TEST(Denoise, FreeFormFallbackLeavesAnExactPlaneAlone) {
  // An exact noisy plane: its local fits lie more than 2 standard errors off at well over the
  // nominal rate (neighbouring fits share points), but never by half the noise. Without the
  // offset gate a low patch fraction moves those points onto their fits.
  Context ctx;
  const Sheet s = noisy_sheet(4000, 0.008, [](double, double) { return 0.0; });
  DenoiseParams on;
  on.freeform_radius = 10;
  on.freeform_min_fraction = 0.05;
  DenoiseParams ungated = on;
  ungated.freeform_min_offset = 0;
  const DenoiseInput in{s.points, s.normals, s.segment, s.rms, {}, {}, s.plane};
  const DenoiseResult gated = denoise(ctx, in, on), old = denoise(ctx, in, ungated);
  EXPECT_EQ(gated.diagnostics.freeform_points, 0u);
  EXPECT_EQ(gated.diagnostics.freeform_patches, 0u);
  EXPECT_EQ(old.diagnostics.freeform_patches, 1u);
  EXPECT_GT(old.diagnostics.freeform_points, 100u);
}

TEST(Denoise, FreeFormFallbackLeavesAPrimitiveFittedToCleanPointsAlone) {
  // Clean points, their plane fitted 0.01 delta off (a fit's error): the local fits' scatter is
  // next to nothing, so without the delta floor under 0.5 sigma every point reads as off its plane.
  Context ctx;
  Sheet s = noisy_sheet(4000, 0.0, [](double, double) { return 0.0; });
  const double delta = std::sqrt(1.0 / 4000.0);
  s.plane[0].origin = Vec3(0, 0, -0.01 * delta);
  DenoiseParams on;
  on.freeform_radius = 10;
  DenoiseParams no_floor = on;
  no_floor.freeform_min_offset_delta = 0;
  const DenoiseInput in{s.points, s.normals, s.segment, s.rms, {}, {}, s.plane};
  const DenoiseResult floored = denoise(ctx, in, on), bare = denoise(ctx, in, no_floor);
  EXPECT_EQ(on.freeform_min_offset_delta, 0.05);
  EXPECT_EQ(floored.diagnostics.freeform_patches, 0u);
  EXPECT_EQ(floored.diagnostics.freeform_points, 0u);
  EXPECT_EQ(bare.diagnostics.freeform_patches, 1u);
  no_floor.freeform_min_offset_delta = -1;
  EXPECT_THROW(denoise(ctx, in, no_floor), UsageError);
}

TEST(Denoise, FreeFormFallbackMovesNoPointNextToAFeature) {
  // A bump 3σ high under a plane (the plane approximates it), with a line of feature points across
  // its top on the border with another patch: points of the bump are put on their local fits,
  // except those within the margin of the feature points (zero bias there). When the feature
  // points belong to the approximating patch itself (a false feature between primitives over one
  // free-form face) the margin does not apply.
  Context ctx;
  Sheet s = noisy_sheet(4000, 0.008, [](double x, double y) { return 0.024 * std::exp(-(x * x + y * y) / 0.05); });
  std::vector<int> feature(s.points.size(), 0);
  for (int k = -10; k <= 10; ++k) {
    s.points.push_back(Vec3(0.01 * k, 0.0, 0.024 * std::exp(-1e-4 * k * k / 0.05)));
    s.normals.push_back(Vec3::UnitZ());
    s.segment.push_back(1);
    feature.push_back(1);
  }
  s.plane.push_back(Primitive{PrimitiveType::plane, Vec3::Zero(), Vec3::UnitY(), 0, 0});
  s.rms.push_back(0.008);
  DenoiseParams dp;
  dp.freeform_radius = 10;
  dp.freeform_min_fraction = 0.05;
  dp.freeform_move_margin = 3;  // as wide as the decision's margin (the default up to session 13)
  for (int own : {0, 1}) {
    std::vector<int> segment = s.segment;
    if (own == 0) std::replace(segment.begin(), segment.end(), 1, 0);
    const DenoiseResult r = denoise(ctx, {s.points, s.normals, segment, s.rms, {}, feature, s.plane}, dp);
    const double margin = dp.freeform_move_margin * r.diagnostics.delta;
    std::size_t near_moved = 0, near = 0, bump_moved = 0, bump = 0;
    double slope = 0, normal_error = 0;  // radians, over the moved bump points
    for (std::size_t k = 0; k < r.points.size(); ++k) {
      const Vec3& p = s.points[std::size_t(r.index[k])];
      if (feature[std::size_t(r.index[k])]) continue;
      const bool is_near = std::abs(p.y()) < 0.8 * margin && std::abs(p.x()) < 0.1;
      const bool in_bump = std::hypot(p.x(), p.y()) < 0.15 && std::abs(p.y()) > 1.5 * margin;
      if (is_near) ++near, near_moved += r.bias[k] != 0;
      else if (in_bump) ++bump, bump_moved += r.bias[k] != 0;
      if (!in_bump || r.bias[k] == 0) continue;
      // The moved point takes its fit's normal, closer to the bump's than the plane's is.
      const double h = 0.024 * std::exp(-(p.x() * p.x() + p.y() * p.y()) / 0.05);
      const Vec3 truth = Vec3(2 * p.x() / 0.05 * h, 2 * p.y() / 0.05 * h, 1.0).normalized();
      slope += std::acos(std::min(1.0, truth.z()));
      normal_error += std::acos(std::min(1.0, std::abs(truth.dot(r.normals[k]))));
    }
    if (bump_moved > 0) {
      EXPECT_LT(normal_error, 0.7 * slope) << normal_error / double(bump_moved);
    }
    ASSERT_GT(near, 20u);
    if (own == 1) EXPECT_EQ(near_moved, 0u);
    else EXPECT_GT(double(near_moved), 0.5 * double(near)) << near;
    EXPECT_GT(double(bump_moved), 0.5 * double(bump)) << bump;
  }
}

TEST(Denoise, FreeFormFallbackMovesThePointsOfAnApproximatingPatchUpToTheMoveMargin) {
  // The bump of the test above with the feature line on the border with another patch (segment 1,
  // on its primitive). Which patch approximates is decided outside freeform_feature_margin (3δ)
  // either way; the default move margin (0) then puts the bump's points between the curve and 3δ
  // on their fits too, where the plane is farthest off the bump (fandisk's and freeform's faces
  // beside their curves at 0.5% noise, docs/method.md): they end closer to the true surface.
  Context ctx;
  const auto height = [](double x, double y) { return 0.024 * std::exp(-(x * x + y * y) / 0.05); };
  Sheet s = noisy_sheet(4000, 0.008, height);
  std::vector<int> feature(s.points.size(), 0);
  for (int k = -10; k <= 10; ++k) {
    s.points.push_back(Vec3(0.01 * k, 0.0, height(0.01 * k, 0.0)));
    s.normals.push_back(Vec3::UnitZ());
    s.segment.push_back(1);
    feature.push_back(1);
  }
  s.plane.push_back(Primitive{PrimitiveType::plane, Vec3::Zero(), Vec3::UnitY(), 0, 0});
  s.rms.push_back(0.008);
  DenoiseParams narrow;
  narrow.freeform_radius = 10;
  narrow.freeform_min_fraction = 0.05;
  ASSERT_EQ(narrow.freeform_move_margin, 0.0);
  DenoiseParams wide = narrow;
  wide.freeform_move_margin = 3;
  const DenoiseInput in{s.points, s.normals, s.segment, s.rms, {}, feature, s.plane};
  DenoiseParams band = narrow;  // every patch a band: the wide margin stays
  band.freeform_move_min_interior = 1.0;
  const DenoiseResult a = denoise(ctx, in, narrow), b = denoise(ctx, in, wide), c = denoise(ctx, in, band);
  EXPECT_EQ(c.bias, b.bias);
  EXPECT_EQ(a.diagnostics.freeform_patches, 1u);
  EXPECT_EQ(a.diagnostics.freeform_patches, b.diagnostics.freeform_patches);
  EXPECT_GT(a.diagnostics.freeform_points, b.diagnostics.freeform_points);
  ASSERT_EQ(a.index, b.index);
  const double margin = 3 * a.diagnostics.delta;
  std::size_t near = 0, moved = 0;
  double err_a = 0, err_b = 0;  // squared distance to the bump, over the points within 0.8 × 3δ of the curve
  for (std::size_t k = 0; k < a.points.size(); ++k) {
    const auto i = std::size_t(a.index[k]);
    const Vec3& p = s.points[i];
    if (feature[i] || std::abs(p.y()) > 0.8 * margin || std::abs(p.x()) > 0.1) continue;
    ++near, moved += a.bias[k] != 0;
    EXPECT_EQ(b.bias[k], 0.0);
    err_a += std::pow(a.points[k].z() - height(a.points[k].x(), a.points[k].y()), 2);
    err_b += std::pow(b.points[k].z() - height(b.points[k].x(), b.points[k].y()), 2);
  }
  ASSERT_GT(near, 20u);
  EXPECT_GT(double(moved), 0.5 * double(near)) << near;
  EXPECT_LT(err_a, 0.5 * err_b) << std::sqrt(err_a / double(near)) << " vs " << std::sqrt(err_b / double(near));
}

TEST(Denoise, FreeFormFallbackKeepsTheTwoSheetsOfAThinWallApart) {
  // Two sheets 1.5σ apart whose normals all point the same way (stage 1 cannot orient them at
  // this noise: thin_plate at 1%), split by the sign of z into two patches as the GA splits them;
  // each plane lies at the mean of its points. A local fit over the neighbours with agreeing
  // normals spans both sheets: its scatter (√(σ² + (gap/2)²)) is far above either patch's RMS, and
  // without the scatter test it finds every plane off and moves its points onto the mid-plane.
  Context ctx;
  const double sigma = 0.008, half_gap = 0.75 * sigma;
  Rng g = make_rng(41, 0);
  std::vector<Vec3> pts, nrm;
  std::vector<int> seg;
  double sum[2] = {0, 0}, sum2[2] = {0, 0}, count[2] = {0, 0};
  for (int i = 0; i < 8000; ++i) {
    const double x = uniform01(g) - 0.5, y = uniform01(g) - 0.5;
    const double z = (i % 2 ? half_gap : -half_gap) + sigma * standard_normal(g);
    const int s = z > 0 ? 0 : 1;
    pts.push_back(Vec3(x, y, z));
    nrm.push_back(Vec3::UnitZ());
    seg.push_back(s);
    sum[s] += z, sum2[s] += z * z, count[s] += 1;
  }
  std::vector<Primitive> planes;
  std::vector<double> rms;
  for (int s : {0, 1}) {
    const double mean = sum[s] / count[s];
    planes.push_back(Primitive{PrimitiveType::plane, Vec3(0, 0, mean), Vec3::UnitZ(), 0, 0});
    rms.push_back(std::sqrt(sum2[s] / count[s] - mean * mean));
  }
  DenoiseParams on;
  on.freeform_radius = 10;
  EXPECT_EQ(on.freeform_max_scatter, 1.6);  // on by default
  DenoiseParams ungated = on;
  ungated.freeform_max_scatter = 0;
  const DenoiseInput in{pts, nrm, seg, rms, {}, {}, planes};
  const DenoiseResult gated = denoise(ctx, in, on), old = denoise(ctx, in, ungated);
  EXPECT_EQ(gated.diagnostics.freeform_points, 0u);
  EXPECT_EQ(gated.diagnostics.freeform_patches, 0u);
  EXPECT_GT(gated.diagnostics.freeform_fits_rejected, 1000u);
  EXPECT_EQ(old.diagnostics.freeform_patches, 2u);
  ASSERT_GT(old.diagnostics.freeform_points, 4000u);
  // Where the old fallback put them: within a third of the planes' offset of the mid-plane.
  double moved = 0, mid = 0;
  for (std::size_t k = 0; k < old.points.size(); ++k)
    if (old.bias[k] != 0) moved += 1, mid += std::abs(old.points[k].z());
  EXPECT_LT(mid / moved, std::abs(planes[0].origin.z()) / 3) << mid / moved;
  on.freeform_max_scatter = -1;
  EXPECT_THROW(denoise(ctx, in, on), UsageError);
}

TEST(Denoise, FreeFormFallbackKeepsTheFitsOfACurvedFaceWhosePatchRmsReadsLow) {
  // A bump 3σ high under a plane, its noise growing across the sheet from 0.8σ to 1.2σ (the local
  // fits' scatter spreads as on a real part), the plane's RMS given as 0.65σ: what the GA's patch
  // RMS reads at 1% noise (its patches keep the points near their primitive), while good local fits
  // read ~σ, 1.5 × that. Against the RMS alone the test dropped every fit beyond 1.04σ, a quarter of
  // them; against the larger of it and the patch's median fit it drops none, and the bump's points go
  // onto their fits. With the RMS at 0.35σ (a median fit 2.9 × it; thin_plate's two sheets cut in
  // one-sided patches read 2.0-2.6) the patch has no usable fit.
  Context ctx;
  const double sigma = 0.008;
  auto height = [](double x, double y) { return 0.024 * std::exp(-(x * x + y * y) / 0.05); };
  Rng g = make_rng(43, 0);
  Sheet s;
  for (int i = 0; i < 4000; ++i) {
    const double x = uniform01(g) - 0.5, y = uniform01(g) - 0.5;
    s.points.push_back(Vec3(x, y, height(x, y) + sigma * (1.0 + 0.4 * x) * standard_normal(g)));
    s.normals.push_back(Vec3::UnitZ());
    s.segment.push_back(0);
  }
  DenoiseParams dp;
  dp.freeform_radius = 10;
  dp.freeform_min_fraction = 0.05;
  s.rms = {0.65 * sigma};
  const DenoiseResult low = denoise(ctx, {s.points, s.normals, s.segment, s.rms, {}, {}, s.plane}, dp);
  EXPECT_EQ(low.diagnostics.freeform_patches, 1u);
  EXPECT_LT(low.diagnostics.freeform_fits_rejected, 10u);
  std::size_t bump = 0, moved = 0;
  double err_moved = 0, err_plane = 0;
  for (std::size_t k = 0; k < low.points.size(); ++k) {
    const Vec3& p = s.points[std::size_t(low.index[k])];
    const double h = height(p.x(), p.y());
    if (h < 0.012) continue;
    ++bump;
    if (low.bias[k] == 0) continue;
    ++moved, err_moved += std::abs(low.points[k].z() - h), err_plane += h;
  }
  EXPECT_GT(double(moved), 0.7 * double(bump)) << moved << " of " << bump;
  EXPECT_LT(err_moved, 0.25 * err_plane);  // on their fits, not on the plane
  s.rms = {0.35 * sigma};
  const DenoiseResult wide = denoise(ctx, {s.points, s.normals, s.segment, s.rms, {}, {}, s.plane}, dp);
  EXPECT_EQ(wide.diagnostics.freeform_points, 0u);
  EXPECT_GT(double(wide.diagnostics.freeform_fits_rejected), 0.9 * double(s.points.size() / 4));
}
