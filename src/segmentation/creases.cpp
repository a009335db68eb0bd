// SPDX-License-Identifier: GPL-3.0-or-later
// split_creases (departure, docs/method.md "Stage 2", "Narrow faces"): a curved patch that holds two
// faces meeting at a crease (stepped_shaft's shoulder plane and its 45° chamfer fitted as one wide
// cone) is split in two when the two primitives explain its points better than one by more than a
// patch's prior. The new boundary's edges are not charged: E_edge is there against rough and
// arbitrary boundaries, and a boundary along which two primitives meet at an angle well above the
// normal noise is neither; charging it makes every face narrower than ~6σ cheaper to merge.
#include "segmentation/chromosome.hpp"

#include <cmath>

namespace primrecon::seg {

namespace {

struct Split {
  double delta = 0;              // E_fit change without the new boundary's edges (noise points)
  std::vector<int> band;         // members that leave for the new patch
  Fit band_fit, rest_fit;
  double band_cost = 0, rest_cost = 0;
};

double cost_of(const Problem& pb, const std::vector<int>& members, const PreparedPrimitive& prim) {
  double c = 0;
  for (int i : members) c += pb.rho(i, prim);
  return c;
}

// Mean angle (radians) between the two primitives' normals at the points of either part that
// have a graph neighbour in the other: the crease the split claims.
double crease_angle(const Problem& pb, const std::vector<int>& members, const std::vector<char>& side,
                    const std::vector<int>& slot, const PreparedPrimitive& a, const PreparedPrimitive& b, int label,
                    const Chromosome& ch) {
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t s = 0; s < members.size(); ++s) {
    const int i = members[s];
    bool border = false;
    for (int j : pb.graph.neighbors(std::size_t(i)))
      border |= ch.label[std::size_t(j)] == label && side[std::size_t(slot[std::size_t(j)])] != side[s];
    if (!border) continue;
    Vec3 na, nb;
    a.distance(pb.points[std::size_t(i)], &na);
    b.distance(pb.points[std::size_t(i)], &nb);
    sum += std::acos(std::min(1.0, std::abs(na.dot(nb))));
    ++n;
  }
  return n ? sum / double(n) : 0.0;
}

// Patch `k` split from the band of `rings` graph rings along its border with patch `seed`, then
// alternating refits and likelier-primitive assignment. Returns false when a part gets too small
// or a fit fails.
bool try_split(const Problem& pb, const Chromosome& ch, int k, int seed, int rings, std::vector<int>& slot,
               Split& out) {
  const Patch& p = ch.patches[std::size_t(k)];
  const std::vector<int>& mem = p.members;
  const std::size_t m = std::size_t(std::max(2 * pb.min_size, 24));
  for (std::size_t s = 0; s < mem.size(); ++s) slot[std::size_t(mem[s])] = int(s);
  std::vector<int> depth(mem.size(), -1), queue;
  for (std::size_t s = 0; s < mem.size(); ++s)
    for (int j : pb.graph.neighbors(std::size_t(mem[s])))
      if (ch.label[std::size_t(j)] == seed) {
        depth[s] = 0;
        queue.push_back(int(s));
        break;
      }
  for (std::size_t h = 0; h < queue.size(); ++h) {
    const int s = queue[h];
    if (depth[std::size_t(s)] + 1 >= rings) continue;
    for (int j : pb.graph.neighbors(std::size_t(mem[std::size_t(s)])))
      if (ch.label[std::size_t(j)] == k && depth[std::size_t(slot[std::size_t(j)])] < 0)
        depth[std::size_t(slot[std::size_t(j)])] = depth[std::size_t(s)] + 1, queue.push_back(slot[std::size_t(j)]);
  }
  std::vector<char> side(mem.size());
  for (std::size_t s = 0; s < mem.size(); ++s) side[s] = depth[s] >= 0;
  std::vector<int> band, rest;
  Fit fb, fr;
  for (int round = 0; round < 4; ++round) {
    band.clear();
    rest.clear();
    for (std::size_t s = 0; s < mem.size(); ++s) (side[s] ? band : rest).push_back(mem[s]);
    if (band.size() < m || rest.size() < m) return false;
    // The first round chooses the types; later rounds refine them on the reassigned points.
    fb = fit_patch(pb, band, round ? &fb.primitive : nullptr);
    fr = fit_patch(pb, rest, round ? &fr.primitive : nullptr);
    if (!fb.valid || !fr.valid) return false;
    if (round == 3) break;
    const PreparedPrimitive on_band(fb.primitive), on_rest(fr.primitive);
    bool moved = false;
    for (std::size_t s = 0; s < mem.size(); ++s) {
      const double rb = pb.rho(mem[s], on_band), rr = pb.rho(mem[s], on_rest);
      const char want = rb < rr ? 1 : rr < rb ? 0 : side[s];
      moved |= want != side[s];
      side[s] = want;
    }
    if (!moved) {
      band.clear();
      rest.clear();
      for (std::size_t s = 0; s < mem.size(); ++s) (side[s] ? band : rest).push_back(mem[s]);
      break;
    }
  }
  if (band.size() < m || rest.size() < m) return false;
  const PreparedPrimitive a(fb.primitive), b(fr.primitive);
  out.band_cost = cost_of(pb, band, a);
  out.rest_cost = cost_of(pb, rest, b);
  const double T = pb.truncation;
  out.delta = pb.w_error * (out.band_cost + out.rest_cost - p.cost) / T +
              pb.w_prior * (pb.patch_cost + pb.size_term(band.size()) + pb.size_term(rest.size()) -
                            pb.size_term(mem.size()));
  // The new boundary is not charged; instead the split must save crease_margin more patches'
  // priors: two free fits of one face's halves exploit local biases and gain a few noise points
  // wherever they are tried.
  if (!(out.delta < -pb.w_prior * pb.crease_margin * pb.patch_cost)) return false;
  if (crease_angle(pb, mem, side, slot, a, b, k, ch) < pb.crease) return false;
  out.band = std::move(band);
  out.band_fit = fb;
  out.rest_fit = fr;
  return true;
}

}  // namespace

int split_creases(const Problem& pb, Chromosome& ch, int rings) {
  if (!(pb.crease > 0)) return 0;
  int splits = 0;
  std::vector<int> slot(pb.size(), 0);
  for (int pass = 0; pass < 2; ++pass) {
    refresh(pb, ch);
    const std::size_t K = ch.patches.size();
    const auto pairs = adjacent_pairs(pb, ch);
    std::vector<std::vector<int>> seeds(K);  // neighbours by shared edges, most first
    for (const auto& [ab, count] : pairs) {
      if (count < 4) continue;
      seeds[std::size_t(ab.first)].push_back(ab.second);
      seeds[std::size_t(ab.second)].push_back(ab.first);
    }
    bool split = false;
    for (std::size_t k = 0; k < K; ++k) {
      const Patch& p = ch.patches[k];
      if (!pb.crease_planes && p.prim.primitive().type == PrimitiveType::plane) continue;
      if (p.members.size() < std::size_t(4 * std::max(2 * pb.min_size, 24))) continue;
      Split best;
      for (std::size_t s = 0; s < std::min<std::size_t>(3, seeds[k].size()); ++s) {
        Split t;
        if (try_split(pb, ch, int(k), seeds[k][s], rings, slot, t) && t.delta < best.delta) best = std::move(t);
      }
      if (best.band.empty()) continue;
      const int c = int(ch.patches.size());
      ch.patches.emplace_back();
      for (int i : best.band) ch.set(i, c);
      auto install = [&](Patch& q, const Fit& f, double cost) {
        q.prim = PreparedPrimitive(f.primitive);
        q.cost = cost;
        q.dirty = false;
        q.cost_valid = true;
      };
      install(ch.patches[std::size_t(c)], best.band_fit, best.band_cost);
      install(ch.patches[k], best.rest_fit, best.rest_cost);
      ch.patches[std::size_t(c)].fitted_size = best.band.size();
      ch.patches[k].fitted_size = ch.patches[k].members.size() - best.band.size();
      split = true;
      ++splits;
    }
    if (!split) break;
  }
  refresh(pb, ch);
  return splits;
}

}  // namespace primrecon::seg
