// Parts made of planes, spheres, cylinders and cones, sampled by area with exact normals and a
// patch label per point: ground truth for the segmentation tests and bench_segmentation.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/random.hpp"
#include "core/types.hpp"
#include "primitives/primitive.hpp"

#include <cmath>
#include <functional>
#include <numbers>
#include <string>
#include <vector>

namespace primrecon::testparts {

struct Surface {
  double area;  // of the sampled (trimmed) region, for the point budget
  Primitive primitive;
  // Draws a candidate from three uniforms; returns false to reject (trimming).
  std::function<bool(double, double, Vec3&, Vec3&)> draw;
};

struct LabeledCloud {
  std::string name;
  std::vector<Vec3> points, normals;  // exact outward normals
  std::vector<int> patch;             // surface index per point
  std::vector<Primitive> primitives;  // per surface
};

inline constexpr double kPi = std::numbers::pi;

inline Surface rect(const Vec3& o, const Vec3& a, const Vec3& b, const Vec3& n,
                    std::function<bool(const Vec3&)> keep = nullptr, double kept_fraction = 1.0) {
  Primitive p;
  p.type = PrimitiveType::plane;
  p.origin = o;
  p.axis = n.normalized();
  return {a.cross(b).norm() * kept_fraction, p, [=](double u, double v, Vec3& x, Vec3& nn) {
            x = o + u * a + v * b;
            nn = n.normalized();
            return !keep || keep(x);
          }};
}

// z-axis disk of radius r at height z, facing ±z.
inline Surface disk(double r, double z, double facing) {
  Primitive p;
  p.type = PrimitiveType::plane;
  p.origin = Vec3(0, 0, z);
  p.axis = Vec3(0, 0, facing);
  return {kPi * r * r, p, [=](double u, double v, Vec3& x, Vec3& n) {
            const double rr = r * std::sqrt(u), t = 2 * kPi * v;
            x = Vec3(rr * std::cos(t), rr * std::sin(t), z);
            n = Vec3(0, 0, facing);
            return true;
          }};
}

inline Surface cylinder_z(double r, double z0, double z1) {
  Primitive p;
  p.type = PrimitiveType::cylinder;
  p.origin = Vec3(0, 0, 0.5 * (z0 + z1));
  p.axis = Vec3::UnitZ();
  p.radius = r;
  return {2 * kPi * r * (z1 - z0), p, [=](double u, double v, Vec3& x, Vec3& n) {
            const double t = 2 * kPi * u;
            n = Vec3(std::cos(t), std::sin(t), 0);
            x = r * n + Vec3(0, 0, z0 + (z1 - z0) * v);
            return true;
          }};
}

// Frustum of the z-axis cone with radius r0 at z0 and r1 < r0 at z1 > z0 (apex above).
inline Surface frustum_z(double r0, double z0, double r1, double z1) {
  const double alpha = std::atan((r0 - r1) / (z1 - z0));
  const double zapex = z1 + r1 / std::tan(alpha);
  Primitive p;
  p.type = PrimitiveType::cone;
  p.origin = Vec3(0, 0, zapex);
  p.axis = -Vec3::UnitZ();
  p.angle = alpha;
  const double slant = std::hypot(r0 - r1, z1 - z0);
  return {kPi * (r0 + r1) * slant, p, [=](double u, double v, Vec3& x, Vec3& n) {
            // Area-uniform in the radius: density ∝ r.
            const double rr = std::sqrt(r1 * r1 + u * (r0 * r0 - r1 * r1)), t = 2 * kPi * v;
            const double z = z0 + (r0 - rr) / (r0 - r1) * (z1 - z0);
            const Vec3 radial(std::cos(t), std::sin(t), 0);
            x = rr * radial + Vec3(0, 0, z);
            n = (std::cos(alpha) * radial + std::sin(alpha) * Vec3::UnitZ()).normalized();
            return true;
          }};
}

// Part of the sphere (centre c, radius r) above the plane z = zcut.
inline Surface sphere_cap(const Vec3& c, double r, double zcut) {
  Primitive p;
  p.type = PrimitiveType::sphere;
  p.origin = c;
  p.radius = r;
  const double h = c.z() + r - zcut;  // cap height
  return {2 * kPi * r * h, p, [=](double u, double v, Vec3& x, Vec3& n) {
            const double z = 1 - u * h / r, t = 2 * kPi * v, s = std::sqrt(std::max(0.0, 1 - z * z));
            n = Vec3(s * std::cos(t), s * std::sin(t), z);
            x = c + r * n;
            return true;
          }};
}

inline LabeledCloud sample(const std::string& name, const std::vector<Surface>& surfaces, int count,
                           std::uint64_t seed) {
  LabeledCloud out;
  out.name = name;
  double total = 0;
  for (const Surface& s : surfaces) total += s.area;
  Rng rng = make_rng(seed, 1);
  for (std::size_t k = 0; k < surfaces.size(); ++k) {
    out.primitives.push_back(surfaces[k].primitive);
    const int want = int(std::lround(count * surfaces[k].area / total));
    for (int got = 0, tries = 0; got < want && tries < 100 * want; ++tries) {
      Vec3 x, n;
      if (!surfaces[k].draw(uniform01(rng), uniform01(rng), x, n)) continue;
      out.points.push_back(x);
      out.normals.push_back(n);
      out.patch.push_back(int(k));
      ++got;
    }
  }
  return out;
}

// The built-in parts, each with about `count` points.
inline LabeledCloud box_part(int count, std::uint64_t seed) {
  const Vec3 lo(-0.5, -0.35, -0.25), e(1.0, 0.7, 0.5);
  const Vec3 X(e.x(), 0, 0), Y(0, e.y(), 0), Z(0, 0, e.z());
  return sample("box", {rect(lo, Y, Z, -Vec3::UnitX()), rect(lo + X, Y, Z, Vec3::UnitX()),
                        rect(lo, X, Z, -Vec3::UnitY()), rect(lo + Y, X, Z, Vec3::UnitY()),
                        rect(lo, X, Y, -Vec3::UnitZ()), rect(lo + Z, X, Y, Vec3::UnitZ())},
                count, seed);
}

inline LabeledCloud capped_cylinder(int count, std::uint64_t seed) {
  return sample("capped_cylinder", {cylinder_z(0.3, -0.5, 0.5), disk(0.3, -0.5, -1), disk(0.3, 0.5, 1)}, count, seed);
}

inline LabeledCloud cone_on_cylinder(int count, std::uint64_t seed) {
  return sample("cone_on_cylinder",
                {cylinder_z(0.35, -0.5, 0.0), frustum_z(0.35, 0.0, 0.12, 0.45), disk(0.35, -0.5, -1), disk(0.12, 0.45, 1)},
                count, seed);
}

// A box whose top face carries a spherical dome (not tangent: a sharp circular edge).
inline LabeledCloud domed_box(int count, std::uint64_t seed) {
  const Vec3 lo(-0.5, -0.4, -0.3), e(1.0, 0.8, 0.4);
  const Vec3 X(e.x(), 0, 0), Y(0, e.y(), 0), Z(0, 0, e.z());
  const double top = lo.z() + e.z();
  const Vec3 c(0, 0, top - 0.15);
  const double r = 0.4, rc = std::sqrt(r * r - 0.15 * 0.15);
  const double kept = 1.0 - kPi * rc * rc / (e.x() * e.y());
  return sample("domed_box",
                {rect(lo, Y, Z, -Vec3::UnitX()), rect(lo + X, Y, Z, Vec3::UnitX()), rect(lo, X, Z, -Vec3::UnitY()),
                 rect(lo + Y, X, Z, Vec3::UnitY()), rect(lo, X, Y, -Vec3::UnitZ()),
                 rect(lo + Z, X, Y, Vec3::UnitZ(), [=](const Vec3& x) { return std::hypot(x.x(), x.y()) > rc; }, kept),
                 sphere_cap(c, r, top)},
                count, seed);
}

inline std::vector<LabeledCloud> all_parts(int count, std::uint64_t seed) {
  return {box_part(count, seed), capped_cylinder(count, seed), cone_on_cylinder(count, seed), domed_box(count, seed)};
}

// Isotropic Gaussian noise of σ = fraction × bbox diagonal.
inline void add_noise(LabeledCloud& c, double fraction, std::uint64_t seed) {
  const double sigma = fraction * bounding_box(c.points).diagonal();
  Rng rng = make_rng(seed, 2);
  for (Vec3& p : c.points) p += sigma * Vec3(standard_normal(rng), standard_normal(rng), standard_normal(rng));
}

}  // namespace primrecon::testparts
