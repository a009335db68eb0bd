// SPDX-License-Identifier: GPL-3.0-or-later
// Refinements of the GA's best segmentation before the output (departures, docs/method.md
// "Stage 2"): the type of each patch chosen again on its final points, and narrow bands (chamfers)
// that two neighbouring faces shared between them given a patch of their own.
#include "segmentation/chromosome.hpp"

#include <map>

namespace primrecon::seg {

namespace {

// A new primitive of a type selected on all of `p`'s members, with its exact cost.
void adopt(Patch& p, const PreparedPrimitive& prim, double cost) {
  p.prim = prim;
  p.cost = cost;
  p.cost_valid = true;
  p.dirty = false;
  p.fitted_size = p.members.size();
}

}  // namespace

bool retype(const Problem& pb, Chromosome& ch) {
  bool any = false;
  std::vector<int> core, next;
  std::vector<char> in;
  for (std::size_t k = 0; k < ch.patches.size(); ++k) {
    Patch& p = ch.patches[k];
    const int l = int(k);
    if (p.members.size() < std::size_t(4 * std::max(pb.min_size, 6))) continue;
    // The core: members two graph rings away from any other label. Points of a neighbouring face
    // that the patch took over an edge (a sliver along its boundary) can decide which type fits
    // all members best; they cannot decide which type fits the core.
    core.clear();
    for (int i : p.members) {
      bool inner = true;
      for (int j : pb.graph.neighbors(std::size_t(i))) inner &= ch.label[std::size_t(j)] == l;
      if (inner) core.push_back(i);
    }
    in.assign(pb.size(), 0);
    for (int i : core) in[std::size_t(i)] = 1;
    next.clear();
    for (int i : core) {
      bool inner = true;
      for (int j : pb.graph.neighbors(std::size_t(i))) inner &= bool(in[std::size_t(j)]);
      if (inner) next.push_back(i);
    }
    if (next.size() < p.members.size() / 4) continue;
    const PrimitiveType own = p.prim.primitive().type;
    const Fit c = fit_patch(pb, next);
    if (!c.valid || c.primitive.type == own) continue;
    const Fit f = fit_patch(pb, p.members, &c.primitive);
    if (!f.valid || f.primitive.type != c.primitive.type) continue;
    const PreparedPrimitive prim(f.primitive);
    double cost = 0, own_cost = 0;
    for (int i : p.members) cost += pb.rho(i, prim), own_cost += pb.rho(i, p.prim);
    if (!(cost <= 1.02 * own_cost)) continue;
    adopt(p, prim, cost);
    any = true;
  }
  if (any) ch.energy = energy(pb, ch);
  return any;
}

bool refit_on_all_points(const Problem& pb, Chromosome& ch, int max_points) {
  // The GA fits patches on an even sample of pb.fit.max_points members, so the output primitive of
  // a big patch depends on which members the stride hits: on screw at 1 % a 4-point change of the
  // 22,500-point shaft moved its cylinder's radius by 0.24 σ (docs/method.md, "Final refit").
  std::size_t largest = 0;
  for (const Patch& p : ch.patches) largest = std::max(largest, p.members.size());
  if (largest <= std::size_t(pb.fit.max_points)) return false;
  Problem all = pb;
  all.fit.max_points = max_points > 0 ? max_points : int(largest);
  all.fit.max_iterations = std::max(pb.fit.max_iterations, 40);
  bool any = false;
  for (Patch& p : ch.patches) {
    if (p.members.size() <= std::size_t(pb.fit.max_points)) continue;
    const Primitive own = p.prim.primitive();
    const Fit f = fit_patch(all, p.members, &own);
    if (!f.valid || f.primitive.type != own.type) continue;
    const PreparedPrimitive prim(f.primitive);
    double cost = 0;
    for (int i : p.members) cost += pb.rho(i, prim);
    if (!(cost < p.cost)) continue;
    p.prim = prim;
    p.cost = cost;
    p.cost_valid = true;
    p.dirty = false;
    any = true;
  }
  if (any) ch.energy = energy(pb, ch);
  return any;
}

bool retype_spheres(const Problem& pb, Chromosome& ch) {
  // fit_best needs a cylinder or cone to beat a sphere by its complexity margin, but E_fit charges
  // no type: where the cylinder fitted to the same members explains them with a lower Σρ (positions
  // and normals), the sphere is the wrong type (flange's hub at --seed 2, docs/method.md).
  bool any = false;
  for (Patch& p : ch.patches) {
    if (p.members.size() < std::size_t(4 * std::max(pb.min_size, 6))) continue;
    if (p.prim.primitive().type != PrimitiveType::sphere) continue;
    const FitData data{pb.points, pb.normals, &p.members};
    for (PrimitiveType t : {PrimitiveType::cylinder, PrimitiveType::cone}) {
      const Fit start = fit_type(t, data, pb.fit);
      if (!start.valid) continue;
      const Fit f = fit_patch(pb, p.members, &start.primitive);
      if (!f.valid || f.primitive.type != t) continue;
      const PreparedPrimitive prim(f.primitive);
      double cost = 0;
      for (int i : p.members) cost += pb.rho(i, prim);
      if (!(cost < p.cost)) continue;
      adopt(p, prim, cost);
      any = true;
    }
  }
  if (any) ch.energy = energy(pb, ch);
  return any;
}

namespace {

// Signed distance to the own primitive in σ units, averaged over the point and its graph
// neighbours in the same patch (as split_misfit: noise averages out, a surface offset stays).
double smoothed_offset(const Problem& pb, const Chromosome& ch, int i) {
  const int l = ch.label[std::size_t(i)];
  const PreparedPrimitive& prim = ch.patches[std::size_t(l)].prim;
  double s = prim.distance(pb.points[std::size_t(i)]);
  int c = 1;
  for (int j : pb.graph.neighbors(std::size_t(i)))
    if (ch.label[std::size_t(j)] == l) s += prim.distance(pb.points[std::size_t(j)]), ++c;
  return s / (double(c) * pb.sigma);
}

}  // namespace

std::vector<int> boundary_zone(const Problem& pb, const Chromosome& ch, int a, int b, int rings, std::vector<int>& depth,
                               std::size_t* boundary) {
  std::vector<int> zone;
  for (int i : ch.patches[std::size_t(a)].members) {
    if (ch.label[std::size_t(i)] != a) continue;
    for (int j : pb.graph.neighbors(std::size_t(i)))
      if (ch.label[std::size_t(j)] == b) {
        if (depth[std::size_t(i)] < 0) depth[std::size_t(i)] = 0, zone.push_back(i);
        if (depth[std::size_t(j)] < 0) depth[std::size_t(j)] = 0, zone.push_back(j);
      }
  }
  if (boundary) *boundary = zone.size();
  for (std::size_t h = 0; h < zone.size(); ++h) {
    const int i = zone[h];
    if (depth[std::size_t(i)] >= rings) continue;
    for (int j : pb.graph.neighbors(std::size_t(i))) {
      const int l = ch.label[std::size_t(j)];
      if ((l == a || l == b) && depth[std::size_t(j)] < 0) depth[std::size_t(j)] = depth[std::size_t(i)] + 1, zone.push_back(j);
    }
  }
  return zone;
}

bool insert_bands(const Problem& pb, Chromosome& ch, int rings) {
  if (!(pb.split_offset > 0)) return false;
  const std::size_t m = std::size_t(std::max(pb.min_size, 8));
  const auto pairs = adjacent_pairs(pb, ch);
  bool any = false;
  std::vector<int> depth(pb.size(), -1);
  std::vector<char> off(pb.size(), 0);
  for (const auto& [ab, count] : pairs) {
    const auto [a, b] = ab;
    if (count < 4 || a >= int(ch.patches.size()) || b >= int(ch.patches.size())) continue;
    const std::vector<int> zone = boundary_zone(pb, ch, a, b, rings, depth);
    // The band: zone points off their own primitive, connected across the boundary.
    for (int i : zone) off[std::size_t(i)] = std::abs(smoothed_offset(pb, ch, i)) > pb.split_offset;
    std::vector<int> best, piece;
    for (int i0 : zone) {
      if (!off[std::size_t(i0)]) continue;
      piece.assign(1, i0);
      off[std::size_t(i0)] = 0;
      for (std::size_t h = 0; h < piece.size(); ++h)
        for (int j : pb.graph.neighbors(std::size_t(piece[h])))
          if (off[std::size_t(j)] && depth[std::size_t(j)] >= 0) off[std::size_t(j)] = 0, piece.push_back(j);
      if (piece.size() > best.size()) best.swap(piece);
    }
    for (int i : zone) depth[std::size_t(i)] = -1, off[std::size_t(i)] = 0;
    if (best.size() < m) continue;
    Chromosome trial = ch;
    const int c = int(trial.patches.size());
    trial.patches.emplace_back();
    for (int i : best) trial.set(i, c);
    refresh(pb, trial);
    fine_tune_boundaries(pb, trial, 2);
    absorb_noise(pb, trial);
    if (trial.energy < ch.energy) {
      ch = std::move(trial);
      any = true;
    }
  }
  return any;
}

}  // namespace primrecon::seg
