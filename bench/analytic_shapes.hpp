// Analytic test parts sampled uniformly by area with exact outward normals: ground truth for
// the normal-orientation benchmark and tests, independent of any reconstruction code.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/random.hpp"
#include "core/types.hpp"

#include <cmath>
#include <functional>
#include <numbers>
#include <string>
#include <vector>

namespace primrecon::shapes {

struct Sample {
  std::vector<Vec3> points;
  std::vector<Vec3> normals;  // exact outward normals of the noise-free surface points
};

// A surface patch: area and a map from (u, v) in [0,1)^2 to a point and its outward normal.
// Maps must be area-uniform (or use rejection through the returned bool).
struct Patch {
  double area;
  std::function<bool(double u, double v, double w, Vec3& p, Vec3& n)> sample;
};

inline Patch rectangle(Vec3 origin, Vec3 a, Vec3 b, Vec3 outward) {
  const Vec3 n = outward.normalized();
  return {a.cross(b).norm(), [=](double u, double v, double, Vec3& p, Vec3& nn) {
            p = origin + u * a + v * b;
            nn = n;
            return true;
          }};
}

// Axis-aligned box [lo, hi] as six rectangles.
inline std::vector<Patch> box(Vec3 lo, Vec3 hi) {
  const Vec3 e = hi - lo;
  const Vec3 X(e.x(), 0, 0), Y(0, e.y(), 0), Z(0, 0, e.z());
  return {rectangle(lo, Y, Z, -Vec3::UnitX()), rectangle(lo + X, Y, Z, Vec3::UnitX()),
          rectangle(lo, X, Z, -Vec3::UnitY()), rectangle(lo + Y, X, Z, Vec3::UnitY()),
          rectangle(lo, X, Y, -Vec3::UnitZ()), rectangle(lo + Z, X, Y, Vec3::UnitZ())};
}

inline std::vector<Patch> sphere(double r) {
  return {{4 * std::numbers::pi * r * r, [=](double u, double v, double, Vec3& p, Vec3& n) {
             const double z = 2 * u - 1, phi = 2 * std::numbers::pi * v, s = std::sqrt(1 - z * z);
             n = Vec3(s * std::cos(phi), s * std::sin(phi), z);
             p = r * n;
             return true;
           }}};
}

// Closed cylinder along z, centred at the origin.
inline std::vector<Patch> cylinder(double r, double h) {
  auto disk = [=](double z, double sign) {
    return Patch{std::numbers::pi * r * r, [=](double u, double v, double, Vec3& p, Vec3& n) {
                   const double rr = r * std::sqrt(u), phi = 2 * std::numbers::pi * v;
                   p = Vec3(rr * std::cos(phi), rr * std::sin(phi), z);
                   n = Vec3(0, 0, sign);
                   return true;
                 }};
  };
  return {{2 * std::numbers::pi * r * h,
           [=](double u, double v, double, Vec3& p, Vec3& n) {
             const double phi = 2 * std::numbers::pi * u;
             n = Vec3(std::cos(phi), std::sin(phi), 0);
             p = r * n + Vec3(0, 0, (v - 0.5) * h);
             return true;
           }},
          disk(0.5 * h, 1), disk(-0.5 * h, -1)};
}

// Torus around z: tube radius r, centre-line radius R; area-uniform by rejection on w.
inline std::vector<Patch> torus(double R, double r) {
  return {{4 * std::numbers::pi * std::numbers::pi * R * r, [=](double u, double v, double w, Vec3& p, Vec3& n) {
             const double th = 2 * std::numbers::pi * u, ph = 2 * std::numbers::pi * v;
             if (w * (R + r) > R + r * std::cos(ph)) return false;
             n = Vec3(std::cos(ph) * std::cos(th), std::cos(ph) * std::sin(th), std::sin(ph));
             p = Vec3(R * std::cos(th), R * std::sin(th), 0) + r * n;
             return true;
           }}};
}

// L-shaped prism: the L of outer size a x a with arm width t, extruded by depth d along z.
inline std::vector<Patch> l_shape(double a, double t, double d) {
  const Vec3 Z(0, 0, d);
  std::vector<Patch> p;
  for (double z : {0.0, d}) {
    const Vec3 o(0, 0, z), out(0, 0, z == 0 ? -1.0 : 1.0);
    p.push_back(rectangle(o, Vec3(a, 0, 0), Vec3(0, t, 0), out));
    p.push_back(rectangle(o + Vec3(0, t, 0), Vec3(t, 0, 0), Vec3(0, a - t, 0), out));
  }
  // Boundary of the L, counter-clockwise, with outward normals of each side.
  const std::vector<Vec3> c = {{0, 0, 0}, {a, 0, 0}, {a, t, 0}, {t, t, 0}, {t, a, 0}, {0, a, 0}};
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Vec3 e = c[(i + 1) % c.size()] - c[i];
    p.push_back(rectangle(c[i], e, Z, Vec3(e.y(), -e.x(), 0)));
  }
  return p;
}

// Two cones of radius r and height h joined at their bases (z = 0): with h < r the rim is an
// acute edge (h = 0.3 r: a 33° wedge, outward normals 147° apart), the case where every sign rule
// that compares neighbouring normals carries the wrong sign across.
inline std::vector<Patch> bicone(double r, double h) {
  auto cone = [=](double sign) {
    return Patch{std::numbers::pi * r * std::hypot(r, h), [=](double u, double v, double, Vec3& p, Vec3& n) {
                   const double rho = r * std::sqrt(u), phi = 2 * std::numbers::pi * v;
                   p = Vec3(rho * std::cos(phi), rho * std::sin(phi), sign * h * (1 - rho / r));
                   n = Vec3(h / r * std::cos(phi), h / r * std::sin(phi), sign).normalized();
                   return true;
                 }};
  };
  return {cone(1), cone(-1)};
}

// n samples uniform by area, then isotropic Gaussian noise of standard deviation sigma.
inline Sample sample(const std::vector<Patch>& patches, std::size_t n, double sigma, std::uint64_t seed) {
  double total = 0;
  for (const Patch& p : patches) total += p.area;
  Rng rng = make_rng(seed, 7);
  Sample s;
  s.points.reserve(n);
  s.normals.reserve(n);
  while (s.points.size() < n) {
    double pick = uniform01(rng) * total;
    std::size_t k = 0;
    while (k + 1 < patches.size() && pick > patches[k].area) pick -= patches[k++].area;
    Vec3 p, nn;
    const double u = uniform01(rng), v = uniform01(rng), w = uniform01(rng);
    if (!patches[k].sample(u, v, w, p, nn)) continue;
    if (sigma > 0) p += sigma * Vec3(standard_normal(rng), standard_normal(rng), standard_normal(rng));
    s.points.push_back(p);
    s.normals.push_back(nn);
  }
  return s;
}

struct NamedShape {
  std::string name;
  std::vector<Patch> patches;
};

// The benchmark's parts, each about unit size. The thin plate is 2% of its longest side thick.
inline std::vector<NamedShape> builtin_shapes() {
  return {{"box", box(Vec3(-0.5, -0.4, -0.3), Vec3(0.5, 0.4, 0.3))},
          {"cylinder", cylinder(0.3, 1.0)},
          {"sphere", sphere(0.5)},
          {"thin_plate", box(Vec3(-0.5, -0.4, -0.01), Vec3(0.5, 0.4, 0.01))},
          {"l_shape", l_shape(1.0, 0.4, 0.5)},
          {"torus", torus(0.35, 0.15)}};
}

inline double bbox_diagonal(const std::vector<Vec3>& pts) { return bounding_box(pts).diagonal(); }

}  // namespace primrecon::shapes
