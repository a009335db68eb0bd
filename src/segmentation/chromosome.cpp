// SPDX-License-Identifier: GPL-3.0-or-later
#include "segmentation/chromosome.hpp"

namespace primrecon::seg {

namespace {

double patch_cost_of(const Problem& pb, const std::vector<int>& members, const Primitive& prim) {
  double c = 0;
  const PreparedPrimitive pp(prim);
  for (int i : members) c += pb.rho(i, pp);
  return c;
}

}  // namespace

Fit fit_patch(const Problem& pb, const std::vector<int>& members, const Primitive* previous) {
  const FitData data{pb.points, pb.normals, &members};
  Fit f = previous ? refine_fit(data, *previous, pb.fit) : fit_best(data, pb.fit);
  if (!f.valid && previous) f = fit_best(data, pb.fit);
  if (!f.valid) return f;
  // Least squares is not robust: a patch that strays over an edge drags its primitive. Refit on
  // the points the first fit explains.
  // The decision uses an even sample of the members: big patches must not cost O(n) per fit.
  std::vector<int> sample;
  const std::size_t cap = std::size_t(4 * std::max(pb.fit.max_points, 16));
  if (members.size() > cap) {
    const double stride = double(members.size()) / double(cap);
    for (std::size_t k = 0; k < cap; ++k) sample.push_back(members[std::size_t(double(k) * stride)]);
  }
  const std::vector<int>& test = members.size() > cap ? sample : members;
  std::vector<int> inliers;
  inliers.reserve(test.size());
  const PreparedPrimitive first(f.primitive);
  for (int i : test)
    if (pb.rho(i, first) < pb.truncation) inliers.push_back(i);
  if (inliers.size() < test.size() && inliers.size() >= 8 && inliers.size() * 2 >= test.size()) {
    // The type is chosen again only when over a tenth of the points were outliers (they may
    // have decided it); otherwise the inliers refine the chosen type.
    const FitData in{pb.points, pb.normals, &inliers};
    const bool reselect = !previous && inliers.size() * 10 < test.size() * 9;
    Fit g = reselect ? fit_best(in, pb.fit) : refine_fit(in, f.primitive, pb.fit);
    if (g.valid && patch_cost_of(pb, test, g.primitive) < patch_cost_of(pb, test, f.primitive)) f = g;
  }
  return f;
}

double energy(const Problem& pb, const Chromosome& ch) {
  double error = double(ch.noise) * pb.truncation, prior = 0;
  for (const Patch& p : ch.patches) {
    error += p.cost;
    prior += pb.patch_cost + pb.size_term(p.members.size());
  }
  prior += pb.edge_cost * double(ch.cut_edges);
  return (pb.w_error * error / pb.truncation + pb.w_prior * prior) / double(std::max<std::size_t>(1, pb.size()));
}

void refresh(const Problem& pb, Chromosome& ch) {
  const std::size_t n = pb.size();
  for (int pass = 0; pass < 2; ++pass) {
    for (Patch& p : ch.patches) p.members.clear();
    for (std::size_t i = 0; i < n; ++i)
      if (ch.label[i] >= 0) ch.patches[std::size_t(ch.label[i])].members.push_back(int(i));
    bool dissolved = false;
    for (Patch& p : ch.patches) {
      if (!p.dirty || p.members.empty()) continue;
      if (p.fixed && p.members.size() >= 3) {  // snap_coaxial's trial: the primitive stays, the cost follows the members
        p.cost = patch_cost_of(pb, p.members, p.prim.primitive());
        p.dirty = false;
        p.cost_valid = true;
        continue;
      }
      Fit f;
      if (p.members.size() >= 3) {
        // Small changes keep the type and warm-start from the current primitive; large ones
        // (merges, crossovers) choose the type again.
        const bool small_change = p.fitted_size > 0 &&
                                  double(p.members.size()) < 1.15 * double(p.fitted_size) &&
                                  double(p.members.size()) > 0.87 * double(p.fitted_size);
        f = fit_patch(pb, p.members, small_change ? &p.prim.primitive() : nullptr);
        if (f.valid && !small_change) p.fitted_size = p.members.size();
      }
      if (!f.valid) {
        for (int i : p.members) ch.label[std::size_t(i)] = -1;
        p.members.clear();
        dissolved = true;
        continue;
      }
      p.prim = PreparedPrimitive(f.primitive);
      p.cost = patch_cost_of(pb, p.members, f.primitive);
      p.dirty = false;
      p.cost_valid = true;
    }
    if (!dissolved) break;
  }
  // Drop empty patches, relabel densely in order.
  std::vector<int> remap(ch.patches.size(), -1);
  std::vector<Patch> kept;
  kept.reserve(ch.patches.size());
  for (std::size_t k = 0; k < ch.patches.size(); ++k)
    if (!ch.patches[k].members.empty()) {
      remap[k] = int(kept.size());
      kept.push_back(std::move(ch.patches[k]));
    }
  ch.patches = std::move(kept);
  ch.noise = 0;
  for (int& l : ch.label) {
    if (l >= 0) l = remap[std::size_t(l)];
    if (l < 0) ++ch.noise;
  }
  ch.cut_edges = 0;
  for (std::size_t i = 0; i < n; ++i)
    for (int j : pb.graph.neighbors(i))
      if (std::size_t(j) > i && ch.label[i] != ch.label[std::size_t(j)]) ++ch.cut_edges;
  ch.energy = energy(pb, ch);
}

}  // namespace primrecon::seg
