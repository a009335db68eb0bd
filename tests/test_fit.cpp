// SPDX-License-Identifier: GPL-3.0-or-later
// Primitive fitting on sampled analytic patches with 0.5% Gaussian noise (σ relative to the
// patch's bbox diagonal) and slightly perturbed normals.
#include "core/random.hpp"
#include "primitives/fit.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>

using namespace primrecon;

namespace {

constexpr double pi = std::numbers::pi;

struct Sample {
  std::vector<Vec3> p, n;
};

// `surface(u, v)` gives a point and its exact normal for u, v in [0, 1); noise is added after.
Sample sample(const std::function<void(double, double, Vec3&, Vec3&)>& surface, int count, double noise_fraction,
              std::uint64_t seed, double normal_noise = 0.02) {
  Sample s;
  Rng rng = make_rng(seed, 7);
  for (int i = 0; i < count; ++i) {
    Vec3 p, n;
    surface(uniform01(rng), uniform01(rng), p, n);
    s.p.push_back(p);
    s.n.push_back(n);
  }
  const double sigma = noise_fraction * bounding_box(s.p).diagonal();
  for (std::size_t i = 0; i < s.p.size(); ++i) {
    s.p[i] += sigma * Vec3(standard_normal(rng), standard_normal(rng), standard_normal(rng));
    const Vec3 dn = normal_noise * Vec3(standard_normal(rng), standard_normal(rng), standard_normal(rng));
    s.n[i] = (s.n[i] + dn).normalized();
    if (i % 2) s.n[i] = -s.n[i];  // unoriented normals: fitting must not depend on their sign
  }
  return s;
}

// A frame with a tilted axis, so that no test relies on axis-aligned data.
const Vec3 kAxis = Vec3(0.3, -0.5, 0.8).normalized();
const Vec3 kE1 = kAxis.unitOrthogonal();
const Vec3 kE2 = kAxis.cross(kE1);
const Vec3 kOrigin(0.2, -0.1, 0.4);

Sample cylinder(double radius, double height, double arc, int count, std::uint64_t seed, double noise = 0.005) {
  return sample([&](double u, double v, Vec3& p, Vec3& n) {
    const double t = arc * u;
    n = std::cos(t) * kE1 + std::sin(t) * kE2;
    p = kOrigin + (v - 0.5) * height * kAxis + radius * n;
  }, count, noise, seed);
}

Sample cone(double half_angle, double h0, double h1, double arc, int count, std::uint64_t seed) {
  return sample([&](double u, double v, Vec3& p, Vec3& n) {
    const double t = arc * u, h = h0 + (h1 - h0) * v;
    const Vec3 radial = std::cos(t) * kE1 + std::sin(t) * kE2;
    p = kOrigin + h * kAxis + h * std::tan(half_angle) * radial;
    n = std::cos(half_angle) * radial - std::sin(half_angle) * kAxis;
  }, count, 0.005, seed);
}

Sample sphere(double radius, double max_polar, int count, std::uint64_t seed) {
  return sample([&](double u, double v, Vec3& p, Vec3& n) {
    const double z = 1 - v * (1 - std::cos(max_polar)), t = 2 * pi * u, s = std::sqrt(1 - z * z);
    n = z * kAxis + s * (std::cos(t) * kE1 + std::sin(t) * kE2);
    p = kOrigin + radius * n;
  }, count, 0.005, seed);
}

Sample plane(double w, double h, int count, std::uint64_t seed) {
  return sample([&](double u, double v, Vec3& p, Vec3& n) {
    p = kOrigin + w * (u - 0.5) * kE1 + h * (v - 0.5) * kE2;
    n = kAxis;
  }, count, 0.005, seed);
}

double axis_error_deg(const Vec3& a, const Vec3& b) {
  return std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized())))) * 180 / pi;
}

Fit fit(PrimitiveType t, const Sample& s) { return fit_type(t, FitData{s.p, s.n}); }

}  // namespace

TEST(FitPlane, TiltedSquare) {
  const Sample s = plane(2.0, 1.0, 2000, 1);
  const Fit f = fit(PrimitiveType::plane, s);
  ASSERT_TRUE(f.valid);
  EXPECT_LT(axis_error_deg(f.primitive.axis, kAxis), 0.5);
  EXPECT_NEAR(signed_distance(f.primitive, kOrigin), 0.0, 1e-3);
  EXPECT_NEAR(f.rms, 0.005 * bounding_box(s.p).diagonal() * std::sqrt(1.0), 0.003);
}

TEST(FitCylinder, FullAndQuarterArc) {
  for (double arc : {2 * pi, pi / 2}) {
    const Sample s = cylinder(0.5, 1.5, arc, 3000, 2);
    const Fit f = fit(PrimitiveType::cylinder, s);
    ASSERT_TRUE(f.valid) << arc;
    EXPECT_LT(axis_error_deg(f.primitive.axis, kAxis), 0.5) << arc;
    EXPECT_LT(std::abs(f.primitive.radius - 0.5) / 0.5, 0.01) << arc;
    // The fitted axis passes through the true one.
    const Vec3 d = f.primitive.origin - kOrigin;
    EXPECT_LT((d - d.dot(kAxis) * kAxis).norm(), 0.01) << arc;
  }
}

TEST(FitSphere, HemisphereAndCap) {
  for (double polar : {pi / 2, pi / 4}) {
    const Sample s = sphere(0.7, polar, 3000, 3);
    const Fit f = fit(PrimitiveType::sphere, s);
    ASSERT_TRUE(f.valid) << polar;
    EXPECT_LT(std::abs(f.primitive.radius - 0.7) / 0.7, 0.01) << polar;
    EXPECT_LT((f.primitive.origin - kOrigin).norm(), 0.01) << polar;
  }
}

TEST(FitCone, FullAndPartial) {
  for (double arc : {2 * pi, 2 * pi / 3}) {
    const double alpha = 25 * pi / 180;
    const Sample s = cone(alpha, 0.4, 1.2, arc, 3000, 4);
    const Fit f = fit(PrimitiveType::cone, s);
    ASSERT_TRUE(f.valid) << arc;
    EXPECT_LT(axis_error_deg(f.primitive.axis, kAxis), 0.5) << arc;
    EXPECT_GT(f.primitive.axis.dot(kAxis), 0) << "axis must point into the opening";
    EXPECT_LT(std::abs(f.primitive.angle - alpha) * 180 / pi, 0.5) << arc;
    // Radius at mid-height, relative error.
    const double r_true = 0.8 * std::tan(alpha);
    const double h = (kOrigin + 0.8 * kAxis - f.primitive.origin).dot(f.primitive.axis);
    EXPECT_LT(std::abs(h * std::tan(f.primitive.angle) - r_true) / r_true, 0.01) << arc;
  }
}

TEST(FitBest, SelectsEachType) {
  EXPECT_EQ(fit_best(FitData{plane(2, 1, 2000, 5).p, plane(2, 1, 2000, 5).n}).primitive.type, PrimitiveType::plane);
  const Sample sp = sphere(0.7, pi / 3, 2000, 6);
  EXPECT_EQ(fit_best(FitData{sp.p, sp.n}).primitive.type, PrimitiveType::sphere);
  const Sample cy = cylinder(0.5, 1.5, pi / 2, 2000, 7);
  EXPECT_EQ(fit_best(FitData{cy.p, cy.n}).primitive.type, PrimitiveType::cylinder);
  const Sample co = cone(30 * pi / 180, 0.4, 1.2, pi, 2000, 8);
  EXPECT_EQ(fit_best(FitData{co.p, co.n}).primitive.type, PrimitiveType::cone);
}

TEST(FitBest, DegenerateCasesPickTheSimplerModel) {
  // A slightly curved sheet (radius 200 patch widths) is a plane at this noise.
  const Sample flat = cylinder(200.0, 1.0, 1.0 / 200.0, 2000, 9);
  EXPECT_EQ(fit_best(FitData{flat.p, flat.n}).primitive.type, PrimitiveType::plane);
  // A cone of half-angle 0.5° over this height is a cylinder.
  const double a = 0.5 * pi / 180;
  const Sample narrow = sample([&](double u, double v, Vec3& p, Vec3& n) {
    const double t = 2 * pi * u, h = 20 + v;
    const Vec3 radial = std::cos(t) * kE1 + std::sin(t) * kE2;
    p = h * kAxis + h * std::tan(a) * radial;
    n = std::cos(a) * radial - std::sin(a) * kAxis;
  }, 2000, 0.005, 10);
  EXPECT_EQ(fit_best(FitData{narrow.p, narrow.n}).primitive.type, PrimitiveType::cylinder);
}

// A short cylinder rim and a narrow chamfer cone, each a full ring, with the normals tilted across
// the band the way a sphere's are (stage-1 PCA normals blend a narrow band into its neighbours like
// that). The sphere tangent along the middle circle fits them within noise and wins on complexity
// unless the ring-band rule retypes it; a spherical cap stays a sphere.
TEST(FitBest, NarrowRingBandsAreConesAndCylindersNotSpheres) {
  const double R = 0.5, h = 0.04;
  const Sample rim = sample([&](double u, double v, Vec3& p, Vec3& n) {
    const double t = 2 * pi * u, z = (v - 0.5) * h;
    const Vec3 radial = std::cos(t) * kE1 + std::sin(t) * kE2;
    p = kOrigin + z * kAxis + R * radial;
    n = (radial + (z / R) * kAxis).normalized();
  }, 2000, 0.003, 21);
  // The chamfer: half-angle 60°, a band 0.04 wide along the generatrix.
  const double a = 60 * pi / 180;
  const Sample chamfer = sample([&](double u, double v, Vec3& p, Vec3& n) {
    const double t = 2 * pi * u, s = 0.5 + (v - 0.5) * 0.04;
    const Vec3 radial = std::cos(t) * kE1 + std::sin(t) * kE2;
    p = kOrigin + s * std::cos(a) * kAxis + s * std::sin(a) * radial;
    const Vec3 exact = std::cos(a) * radial - std::sin(a) * kAxis;
    const Vec3 along = std::sin(a) * radial + std::cos(a) * kAxis;
    n = (exact - ((s - 0.5) / 0.3) * along).normalized();
  }, 2000, 0.003, 22);
  FitParams params;
  params.noise = 0.003 * bounding_box(rim.p).diagonal();
  params.normal_noise = 0.02;
  FitParams off = params;
  off.ring_band_deg = 0;
  EXPECT_EQ(fit_best(FitData{rim.p, rim.n}, off).primitive.type, PrimitiveType::sphere);  // the test can fail
  const Fit r = fit_best(FitData{rim.p, rim.n}, params);
  ASSERT_EQ(r.primitive.type, PrimitiveType::cylinder);
  EXPECT_LT(std::acos(std::abs(r.primitive.axis.dot(kAxis))) * 180 / pi, 0.5);
  EXPECT_NEAR(r.primitive.radius, R, 0.01 * R);
  const Fit c = fit_best(FitData{chamfer.p, chamfer.n}, params);
  ASSERT_EQ(c.primitive.type, PrimitiveType::cone);
  EXPECT_NEAR(c.primitive.angle * 180 / pi, 60.0, 1.0);
  // A band 0.04 wide determines its axis less well than a full cylinder does.
  EXPECT_LT(std::acos(std::abs(c.primitive.axis.dot(kAxis))) * 180 / pi, 2.0);
  const Sample cap = sphere(0.7, pi / 3, 2000, 23);
  EXPECT_EQ(fit_best(FitData{cap.p, cap.n}, params).primitive.type, PrimitiveType::sphere);
}

TEST(FitBest, SubsetIndicesAndTooFewPoints) {
  Sample s = cylinder(0.5, 1.5, 2 * pi, 1000, 11);
  const Sample pl = plane(2, 1, 1000, 12);
  s.p.insert(s.p.end(), pl.p.begin(), pl.p.end());
  s.n.insert(s.n.end(), pl.n.begin(), pl.n.end());
  std::vector<int> second;
  for (int i = 1000; i < 2000; ++i) second.push_back(i);
  EXPECT_EQ(fit_best(FitData{s.p, s.n, &second}).primitive.type, PrimitiveType::plane);
  const std::vector<int> two{0, 1};
  EXPECT_FALSE(fit_best(FitData{s.p, s.n, &two}).valid);
}

TEST(FitRefine, ConvergesFromAPerturbedStart) {
  const Sample s = cylinder(0.5, 1.5, pi, 2000, 13, 0.0);
  Primitive init;
  init.type = PrimitiveType::cylinder;
  init.axis = (kAxis + 0.1 * kE1).normalized();
  init.origin = kOrigin + 0.05 * kE2;
  init.radius = 0.45;
  const Fit f = refine_fit(FitData{s.p, s.n}, init);
  ASSERT_TRUE(f.valid);
  EXPECT_LT(axis_error_deg(f.primitive.axis, kAxis), 0.01);
  EXPECT_NEAR(f.primitive.radius, 0.5, 1e-3);
}

// FitParams::tolerance: a looser stop (1e-5, the GA's fit_tolerance option) ends the narrow-valley
// crawl of a noisy partial cone sooner, at the same fit within a small fraction of the noise.
TEST(FitRefine, ALooserToleranceStopsSoonerAtTheSameFit) {
  const Sample s = cone(35 * pi / 180, 0.3, 1.0, pi, 400, 17);
  Primitive init;
  init.type = PrimitiveType::cone;
  init.origin = kOrigin + 0.03 * kE1;
  init.axis = (kAxis + 0.05 * kE2).normalized();
  init.angle = 32 * pi / 180;
  FitParams tight, loose;
  tight.max_iterations = loose.max_iterations = 40;
  loose.tolerance = 1e-5;
  const Fit ft = refine_fit(FitData{s.p, s.n}, init, tight);
  const Fit fl = refine_fit(FitData{s.p, s.n}, init, loose);
  ASSERT_TRUE(ft.valid);
  ASSERT_TRUE(fl.valid);
  EXPECT_LT(fl.iterations, ft.iterations);
  EXPECT_LT(fl.rms, ft.rms * 1.001);
  EXPECT_NEAR(fl.primitive.angle, ft.primitive.angle, 0.5 * pi / 180);
  EXPECT_LT(axis_error_deg(fl.primitive.axis, kAxis), 1.0);
}
