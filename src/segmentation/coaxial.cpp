// SPDX-License-Identifier: GPL-3.0-or-later
// snap_coaxial (departure, docs/method.md "Coaxial snap"): curved patches refitted about the axis of
// a larger coaxial cylinder or cone.
#include "segmentation/chromosome.hpp"

#include <cmath>

namespace primrecon::seg {

namespace {

bool is_axial(const Patch& p) {
  const PrimitiveType t = p.prim.primitive().type;
  return t == PrimitiveType::cylinder || t == PrimitiveType::cone;
}

// Distance from x to the line through o along the unit vector a.
double line_distance(const Vec3& x, const Vec3& o, const Vec3& a) {
  const Vec3 d = x - o;
  return (d - d.dot(a) * a).norm();
}

int fixed_patch(const Chromosome& ch) {
  for (std::size_t k = 0; k < ch.patches.size(); ++k)
    if (ch.patches[k].fixed) return int(k);
  return -1;
}

// Holds patch k at its fit about (origin, axis) and lets the boundaries settle on it; returns the
// patch's index after the refreshes, -1 when a fit fails or the patch dissolves.
int settle_about(const Problem& pb, Chromosome& ch, int k, const Vec3& origin, const Vec3& axis) {
  for (int round = 0; round < 3; ++round) {
    Patch& p = ch.patches[std::size_t(k)];
    const Fit f = fit_coaxial(pb, p.members, origin, axis);
    if (!f.valid) return -1;
    p.prim = PreparedPrimitive(f.primitive);
    p.fixed = true;
    p.dirty = true;  // refresh() recomputes the cost with the primitive held
    refresh(pb, ch);
    fine_tune_boundaries(pb, ch, 1);
    k = fixed_patch(ch);
    if (k < 0) return -1;  // dissolved
  }
  ch.patches[std::size_t(k)].fixed = false;
  return k;
}

}  // namespace

int snap_coaxial(const Problem& pb, Chromosome& ch, double max_angle, double max_offset) {
  int snapped = 0;
  const double cos_max = std::cos(max_angle);
  // Patches change index when a trial is kept (refresh drops empty ones): go by the primitives.
  std::vector<Primitive> done;
  int trials = 0;
  const int max_trials = 2 * int(ch.patches.size());
  for (bool changed = true; changed && trials < max_trials;) {
    changed = false;
    const std::vector<int> order = largest_first(ch);
    for (int k : order) {
      if (trials >= max_trials) break;
      const Patch& p = ch.patches[std::size_t(k)];
      if (!is_axial(p) || p.members.size() < 8) continue;
      const Primitive& pp = p.prim.primitive();
      bool seen = false;
      for (const Primitive& d : done) seen |= d.origin == pp.origin && d.axis == pp.axis;
      if (seen) continue;
      done.push_back(pp);
      // Where the patch's axis passes its members, and how far they are from it.
      Vec3 centroid = Vec3::Zero();
      for (int i : p.members) centroid += pb.points[std::size_t(i)];
      centroid /= double(p.members.size());
      const Vec3 on_axis = pp.origin + (centroid - pp.origin).dot(pp.axis) * pp.axis;
      double reach = 0;
      for (int i : p.members) reach += line_distance(pb.points[std::size_t(i)], pp.origin, pp.axis);
      reach /= double(p.members.size());
      int ref = -1;
      for (int r : order) {
        const Patch& q = ch.patches[std::size_t(r)];
        if (r == k || !is_axial(q) || q.members.size() <= p.members.size()) continue;
        const Primitive& qp = q.prim.primitive();
        if (std::abs(qp.axis.dot(pp.axis)) < cos_max) continue;
        if (line_distance(on_axis, qp.origin, qp.axis) > max_offset * reach) continue;
        ref = r;
        break;  // the largest
      }
      if (ref < 0) continue;
      const Primitive axis_of = ch.patches[std::size_t(ref)].prim.primitive();
      Chromosome trial = ch;
      ++trials;
      const int at = settle_about(pb, trial, k, axis_of.origin, axis_of.axis);
      if (at < 0 || !(trial.energy < ch.energy)) continue;
      done.push_back(trial.patches[std::size_t(at)].prim.primitive());
      ch = std::move(trial);
      ++snapped;
      changed = true;
      break;  // indices changed: start over (done keeps the patches already tried)
    }
  }
  return snapped;
}

}  // namespace primrecon::seg
