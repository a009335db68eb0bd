// SPDX-License-Identifier: GPL-3.0-or-later
#include "connectivity/visibility.hpp"

#include "core/errors.hpp"
#include "core/parallel.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace primrecon {

namespace {

enum : std::uint8_t { kEmpty = 0, kShell = 1, kOutside = 2, kInside = 3 };

struct Grid {
  Vec3 origin = Vec3::Zero();
  double h = 1;
  std::array<long, 3> dim{0, 0, 0};
  std::vector<std::uint8_t> state;

  std::size_t at(long x, long y, long z) const { return std::size_t((z * dim[1] + y) * dim[0] + x); }
  // Cell of a point, or false when it falls outside the grid.
  bool cell(const Vec3& p, std::array<long, 3>& c) const {
    for (int a = 0; a < 3; ++a) {
      c[a] = long(std::floor((p[a] - origin[a]) / h));
      if (c[a] < 0 || c[a] >= dim[a]) return false;
    }
    return true;
  }
};

// Box dilation by r voxels, one axis at a time (separable: (2r+1)³ cube in 3 linear passes).
void dilate(Grid& g, int r) {
  std::vector<std::uint8_t> out(g.state.size());
  for (int axis = 0; axis < 3; ++axis) {
    const long stride = axis == 0 ? 1 : axis == 1 ? g.dim[0] : g.dim[0] * g.dim[1];
    const long len = g.dim[std::size_t(axis)];
    std::fill(out.begin(), out.end(), kEmpty);
    for (std::size_t i = 0; i < g.state.size(); ++i) {
      if (g.state[i] != kShell) continue;
      const long pos = long(i / std::size_t(stride)) % len;
      for (long d = -r; d <= r; ++d)
        if (pos + d >= 0 && pos + d < len) out[std::size_t(long(i) + d * stride)] = kShell;
    }
    g.state.swap(out);
  }
}

// Marks every empty voxel reachable from the grid's border (6-connected) as outside; the empty
// voxels left are enclosed by the shell.
std::size_t flood_outside(Grid& g) {
  std::vector<std::size_t> stack;
  auto push = [&](long x, long y, long z) {
    const std::size_t i = g.at(x, y, z);
    if (g.state[i] == kEmpty) g.state[i] = kOutside, stack.push_back(i);
  };
  const long nx = g.dim[0], ny = g.dim[1], nz = g.dim[2];
  for (long z = 0; z < nz; ++z)
    for (long y = 0; y < ny; ++y)
      for (long x = 0; x < nx; ++x)
        if (x == 0 || y == 0 || z == 0 || x == nx - 1 || y == ny - 1 || z == nz - 1) push(x, y, z);
  while (!stack.empty()) {
    const std::size_t i = stack.back();
    stack.pop_back();
    const long x = long(i % std::size_t(nx)), y = long(i / std::size_t(nx)) % ny, z = long(i / std::size_t(nx * ny));
    if (x > 0) push(x - 1, y, z);
    if (x < nx - 1) push(x + 1, y, z);
    if (y > 0) push(x, y - 1, z);
    if (y < ny - 1) push(x, y + 1, z);
    if (z > 0) push(x, y, z - 1);
    if (z < nz - 1) push(x, y, z + 1);
  }
  std::size_t inside = 0;
  for (auto& s : g.state)
    if (s == kEmpty) s = kInside, ++inside;
  return inside;
}

// State of the first voxel off the shell along the ray p + t·dir, t in (0, length]; kShell when
// the ray stays in the shell (or leaves the grid, which the padding makes impossible).
std::uint8_t probe(const Grid& g, const Vec3& p, const Vec3& dir, double length) {
  const double step = 0.5 * g.h;
  std::array<long, 3> c;
  for (double t = step; t <= length; t += step) {
    if (!g.cell(p + t * dir, c)) return kShell;
    const std::uint8_t s = g.state[g.at(c[0], c[1], c[2])];
    if (s != kShell) return s;
  }
  return kShell;
}

}  // namespace

VisibilityVotes visibility_votes(Context& ctx, const std::vector<Vec3>& points, const std::vector<Vec3>& normals,
                                 double spacing, double sigma, const VisibilityParams& params) {
  if (normals.size() != points.size())
    throw InternalError("visibility_votes: one normal per point expected");
  VisibilityVotes out;
  out.vote.assign(points.size(), 0);
  if (points.empty() || !(spacing > 0) || params.voxel <= 0) return out;
  Vec3 lo = points[0], hi = points[0];
  for (const Vec3& p : points) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  Grid g;
  g.h = params.voxel * spacing;
  double length = 0, pad = 0;
  for (;;) {
    length = params.probe_sigma * std::max(sigma, 0.0) + 4 * g.h;
    pad = length + (params.dilation + 2) * g.h;
    double cells = 1;
    for (int a = 0; a < 3; ++a) cells *= std::ceil((hi[a] - lo[a] + 2 * pad) / g.h) + 1;
    if (cells <= double(params.max_voxels)) break;
    g.h *= std::cbrt(cells / double(params.max_voxels)) * 1.01;
  }
  g.origin = lo - Vec3::Constant(pad);
  for (int a = 0; a < 3; ++a) g.dim[std::size_t(a)] = long(std::ceil((hi[a] - lo[a] + 2 * pad) / g.h)) + 1;
  g.state.assign(std::size_t(g.dim[0] * g.dim[1] * g.dim[2]), kEmpty);
  std::array<long, 3> c;
  for (const Vec3& p : points)
    if (g.cell(p, c)) g.state[g.at(c[0], c[1], c[2])] = kShell;
  dilate(g, params.dilation);
  out.voxel = g.h;
  out.interior_voxels = flood_outside(g);
  if (out.interior_voxels == 0) return out;
  parallel_for(ctx, points.size(), [&](std::size_t i) {
    const std::uint8_t plus = probe(g, points[i], normals[i], length);
    const std::uint8_t minus = probe(g, points[i], -normals[i], length);
    if (plus == kOutside && minus == kInside) out.vote[i] = 1;
    if (plus == kInside && minus == kOutside) out.vote[i] = -1;
  }, 1024);
  return out;
}

}  // namespace primrecon
