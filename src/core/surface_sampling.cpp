// SPDX-License-Identifier: GPL-3.0-or-later
#include "core/surface_sampling.hpp"

#include "core/random.hpp"

#include <algorithm>

namespace primrecon {

std::vector<Vec3> sample_surface(const TriangleMesh& m, std::size_t n, std::uint64_t seed) {
  std::vector<double> cum;
  double total = 0;
  for (const Triangle& f : m.faces) {
    const Vec3& a = m.vertices[std::size_t(f[0])];
    total += 0.5 * (m.vertices[std::size_t(f[1])] - a).cross(m.vertices[std::size_t(f[2])] - a).norm();
    cum.push_back(total);
  }
  std::vector<Vec3> s;
  if (cum.empty()) return s;
  Rng rng = make_rng(seed);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t f = std::size_t(std::lower_bound(cum.begin(), cum.end(), uniform01(rng) * total) - cum.begin());
    const Triangle& t = m.faces[std::min(f, m.faces.size() - 1)];
    double u = uniform01(rng), v = uniform01(rng);
    if (u + v > 1) {
      u = 1 - u;
      v = 1 - v;
    }
    const Vec3& a = m.vertices[std::size_t(t[0])];
    s.push_back(a + u * (m.vertices[std::size_t(t[1])] - a) + v * (m.vertices[std::size_t(t[2])] - a));
  }
  return s;
}

}  // namespace primrecon
