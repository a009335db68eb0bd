// SPDX-License-Identifier: GPL-3.0-or-later
#include "core/normalize.hpp"

#include "core/errors.hpp"

namespace primrecon {

Normalization normalization_for(const Box3& box) {
  if (box.empty()) throw InputError("cannot normalise: no points");
  const double side = box.longest_side();
  if (!(side > 0.0) || !std::isfinite(side))
    throw InputError("cannot normalise: all points coincide (bounding box has zero size)");
  return Normalization{box.center(), 1.0 / side};
}

namespace {
template <class F>
void for_positions(std::vector<Vec3>& ps, F f) {
  for (Vec3& p : ps) p = f(p);
}
}  // namespace

void apply(const Normalization& n, PointCloud& c) { for_positions(c.positions, [&](const Vec3& p) { return n.apply(p); }); }
void apply(const Normalization& n, TriangleMesh& m) { for_positions(m.vertices, [&](const Vec3& p) { return n.apply(p); }); }
void apply(const Normalization& n, CurveNetwork& c) { for_positions(c.vertices, [&](const Vec3& p) { return n.apply(p); }); }
void invert(const Normalization& n, PointCloud& c) { for_positions(c.positions, [&](const Vec3& p) { return n.invert(p); }); }
void invert(const Normalization& n, TriangleMesh& m) { for_positions(m.vertices, [&](const Vec3& p) { return n.invert(p); }); }
void invert(const Normalization& n, CurveNetwork& c) { for_positions(c.vertices, [&](const Vec3& p) { return n.invert(p); }); }

}  // namespace primrecon
