// SPDX-License-Identifier: GPL-3.0-or-later
// merge_rings (departure, docs/method.md "Stage 2"): the pieces of one ring that a wider face cut
// apart, merged as a group on their positions.
#include "segmentation/chromosome.hpp"

#include <numeric>

namespace primrecon::seg {

std::vector<std::vector<int>> patch_neighbours(const Problem& pb, const Chromosome& ch) {
  std::vector<std::vector<int>> adj(ch.patches.size());
  for (std::size_t i = 0; i < pb.size(); ++i) {
    const int a = ch.label[i];
    if (a < 0) continue;
    for (int j : pb.graph.neighbors(i)) {
      const int b = ch.label[std::size_t(j)];
      if (b >= 0 && b != a) adj[std::size_t(a)].push_back(b);
    }
  }
  for (auto& v : adj) {
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
  }
  return adj;
}

namespace {

// Σ min((d/σ)², T): ρ without its normal term.
double position_cost(const Problem& pb, const std::vector<int>& members, const PreparedPrimitive& prim) {
  double c = 0;
  for (int i : members) {
    const double d = prim.distance(pb.points[std::size_t(i)]) / pb.sigma;
    c += std::min(d * d, pb.truncation);
  }
  return c;
}

int find_root(std::vector<int>& parent, int x) {
  while (parent[std::size_t(x)] != x) x = parent[std::size_t(x)] = parent[std::size_t(parent[std::size_t(x)])];
  return x;
}

}  // namespace

bool merge_rings(const Problem& pb, Chromosome& ch) {
  const double T = pb.truncation;
  const std::size_t K = ch.patches.size();
  if (K < 3) return false;
  const auto adj = patch_neighbours(pb, ch);
  // A plane piece (a short piece of a wide cone is fitted as well by its tangent plane) joins when
  // the union's quick fit is curved; two planes never.
  const std::vector<std::pair<int, int>> cand =
      separated_pairs(adj, [&](int a, int c) { return !is_plane(ch, a) || !is_plane(ch, c); });
  std::vector<int> parent(K);
  std::iota(parent.begin(), parent.end(), 0);
  for (const auto& [a, c] : cand) {
    if (find_root(parent, a) == find_root(parent, c)) continue;
    if (!one_band(pb, ch, a, c, true)) continue;  // merge_separated's screen, curved fits only
    parent[std::size_t(find_root(parent, c))] = find_root(parent, a);
  }
  std::vector<std::vector<int>> groups(K);
  for (std::size_t k = 0; k < K; ++k) groups[std::size_t(find_root(parent, int(k)))].push_back(int(k));
  bool any = false;
  for (const std::vector<int>& g : groups) {
    if (g.size() < 2) continue;
    std::vector<int> uni;
    double own = 0, own_pos = 0, size_terms = 0;
    for (int k : g) {
      const Patch& p = ch.patches[std::size_t(k)];
      uni.insert(uni.end(), p.members.begin(), p.members.end());
      own += p.cost;
      own_pos += position_cost(pb, p.members, p.prim);
      size_terms += pb.size_term(p.members.size());
    }
    const Fit f = fit_patch(pb, uni);
    if (!f.valid) continue;
    const PreparedPrimitive pu(f.primitive);
    double joint = 0;
    for (int i : uni) joint += pb.rho(i, pu);
    // Judged on positions (E_fit with ρ's distance term alone), with the mean ρ allowed to rise by
    // the equivalence slack at most. The linked pairs do not touch; edges between other members of
    // a group that do are not credited (the test errs towards keeping the pieces).
    const double prior = -pb.patch_cost * double(g.size() - 1) + pb.size_term(uni.size()) - size_terms;
    const double delta = pb.w_error * (position_cost(pb, uni, pu) - own_pos) / T + pb.w_prior * prior;
    const bool equivalent = joint <= own + pb.equivalence_slack * double(uni.size());
    if (!(delta < 0) || !equivalent) continue;
    for (int i : uni) ch.label[std::size_t(i)] = g[0];
    for (int k : g) {
      ch.patches[std::size_t(k)].members.clear();
      ch.patches[std::size_t(k)].dirty = false;
      ch.patches[std::size_t(k)].cost_valid = false;
    }
    Patch& p = ch.patches[std::size_t(g[0])];
    p.prim = pu;
    p.cost = joint;
    p.members = std::move(uni);
    p.cost_valid = true;
    p.fitted_size = p.members.size();
    any = true;
  }
  if (any) refresh(pb, ch);
  return any;
}

}  // namespace primrecon::seg
