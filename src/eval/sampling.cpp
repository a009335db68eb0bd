// SPDX-License-Identifier: GPL-3.0-or-later
#include "eval/sampling.hpp"

#include "core/errors.hpp"
#include "core/parallel.hpp"
#include "core/random.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <unordered_map>

namespace primrecon {

namespace {

// Samples are drawn in fixed blocks, one generator per block, so the thread count cannot
// change which numbers a sample gets.
constexpr std::size_t kBlock = 1024;

// Index i with cdf[i] > u * total, by binary search; cdf is the inclusive prefix sum.
std::size_t pick(const std::vector<double>& cdf, double u) {
  const double target = u * cdf.back();
  const auto it = std::upper_bound(cdf.begin(), cdf.end(), target);
  return std::min(std::size_t(it - cdf.begin()), cdf.size() - 1);
}

}  // namespace

SurfaceSamples sample_surface(Context& ctx, const TriangleMesh& mesh, std::size_t count, std::uint64_t stream) {
  std::vector<double> cdf(mesh.faces.size());
  std::vector<Vec3> face_normal(mesh.faces.size(), Vec3::Zero());
  double total = 0.0;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Triangle& t = mesh.faces[f];
    const Vec3 c = (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]);
    const double a = 0.5 * c.norm();
    if (a > 0.0 && std::isfinite(a)) {
      total += a;
      face_normal[f] = c.normalized();
    }
    cdf[f] = total;
  }
  if (!(total > 0.0)) throw InputError("sampling: the mesh has zero surface area (no faces, or only degenerate ones)");

  SurfaceSamples s;
  s.positions.resize(count);
  s.normals.resize(count);
  s.faces.resize(count);
  const std::size_t blocks = (count + kBlock - 1) / kBlock;
  parallel_for(ctx, blocks, [&](std::size_t b) {
    Rng rng = make_rng(ctx.seed, mix64(stream) ^ b);
    const std::size_t end = std::min(count, (b + 1) * kBlock);
    for (std::size_t i = b * kBlock; i < end; ++i) {
      const std::size_t f = pick(cdf, uniform01(rng));
      const Triangle& t = mesh.faces[f];
      // sqrt trick: uniform on the triangle.
      const double r1 = std::sqrt(uniform01(rng)), r2 = uniform01(rng);
      s.positions[i] = (1.0 - r1) * mesh.vertices[t[0]] + r1 * (1.0 - r2) * mesh.vertices[t[1]] +
                       r1 * r2 * mesh.vertices[t[2]];
      s.normals[i] = face_normal[f];
      s.faces[i] = int(f);
    }
  }, 1);
  return s;
}

CurveNetwork sharp_edges(const TriangleMesh& mesh, double angle_degrees) {
  struct EdgeFaces {
    int first = -1, second = -1, count = 0;
  };
  std::unordered_map<std::uint64_t, EdgeFaces> edges;
  edges.reserve(mesh.faces.size() * 2);
  std::vector<Vec3> normal(mesh.faces.size(), Vec3::Zero());
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Triangle& t = mesh.faces[f];
    const Vec3 c = (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]);
    if (!(c.norm() > 0.0)) continue;  // degenerate faces have no normal
    normal[f] = c.normalized();
    for (int k = 0; k < 3; ++k) {
      const auto a = std::uint32_t(t[k]), b = std::uint32_t(t[(k + 1) % 3]);
      if (a == b) continue;
      const std::uint64_t key = (std::uint64_t(std::min(a, b)) << 32) | std::max(a, b);
      EdgeFaces& e = edges[key];
      (e.count == 0 ? e.first : e.second) = int(f);
      ++e.count;
    }
  }
  const double cos_limit = std::cos(angle_degrees * std::numbers::pi / 180.0);
  std::vector<std::uint64_t> keys;
  for (const auto& [key, e] : edges)
    if (e.count == 2) {
      // Orientation-free: a flipped face must not turn a flat edge into a sharp one.
      const double c = std::abs(normal[std::size_t(e.first)].dot(normal[std::size_t(e.second)]));
      if (c < cos_limit) keys.push_back(key);
    }
  std::sort(keys.begin(), keys.end());  // hash order is not deterministic across libraries
  CurveNetwork out;
  std::unordered_map<int, int> remap;
  auto vertex = [&](int v) {
    auto [it, inserted] = remap.emplace(v, int(out.vertices.size()));
    if (inserted) out.vertices.push_back(mesh.vertices[std::size_t(v)]);
    return it->second;
  };
  for (std::uint64_t key : keys) out.edges.push_back({vertex(int(key >> 32)), vertex(int(key & 0xffffffffu))});
  return out;
}

std::vector<Vec3> sample_curves(Context& ctx, const CurveNetwork& curves, std::size_t count, std::uint64_t stream) {
  std::vector<double> cdf(curves.edges.size());
  double total = 0.0;
  for (std::size_t e = 0; e < curves.edges.size(); ++e) {
    total += (curves.vertices[curves.edges[e][1]] - curves.vertices[curves.edges[e][0]]).norm();
    cdf[e] = total;
  }
  if (!(total > 0.0)) return {};
  std::vector<Vec3> out(count);
  const std::size_t blocks = (count + kBlock - 1) / kBlock;
  parallel_for(ctx, blocks, [&](std::size_t b) {
    Rng rng = make_rng(ctx.seed, mix64(stream) ^ b);
    const std::size_t end = std::min(count, (b + 1) * kBlock);
    for (std::size_t i = b * kBlock; i < end; ++i) {
      const Edge& e = curves.edges[pick(cdf, uniform01(rng))];
      const double t = uniform01(rng);
      out[i] = (1.0 - t) * curves.vertices[e[0]] + t * curves.vertices[e[1]];
    }
  }, 1);
  return out;
}

}  // namespace primrecon
