// SPDX-License-Identifier: GPL-3.0-or-later
// The GA's operators (paper §2.5): five mutations and the boundary-exchange crossover. Each works
// locally on the graph and refits only the patches it touches.
#include "segmentation/chromosome.hpp"

#include <functional>
#include <iterator>
#include <map>

namespace primrecon::seg {

namespace {

std::vector<int> current_members(const Chromosome& ch, int patch) {
  std::vector<int> m;
  const Patch& p = ch.patches[std::size_t(patch)];
  m.reserve(p.members.size());
  for (int i : p.members)
    if (ch.label[std::size_t(i)] == patch) m.push_back(i);
  return m;
}

// Adjacent patches of `patch` with the number of graph edges they share, most shared first.
std::vector<std::pair<int, int>> adjacent_patches(const Problem& pb, const Chromosome& ch, const std::vector<int>& members,
                                                  int patch) {
  std::vector<int> shared(ch.patches.size(), 0);
  for (int i : members)
    for (int j : pb.graph.neighbors(std::size_t(i))) {
      const int l = ch.label[std::size_t(j)];
      if (l >= 0 && l != patch) ++shared[std::size_t(l)];
    }
  std::vector<std::pair<int, int>> out;
  for (std::size_t l = 0; l < shared.size(); ++l)
    if (shared[l]) out.emplace_back(int(l), shared[l]);
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  return out;
}

double cost_on(const Problem& pb, const std::vector<int>& members, const PreparedPrimitive& prim) {
  double c = 0;
  for (int i : members) c += pb.rho(i, prim);
  return c;
}

// Best patch among the point's graph neighbours (and its own when `own` >= 0), by ρ.
int best_neighbour_patch(const Problem& pb, const Chromosome& ch, int i, double& best_rho, int exclude = -2) {
  int best = -1;
  best_rho = std::numeric_limits<double>::infinity();
  for (int j : pb.graph.neighbors(std::size_t(i))) {
    const int l = ch.label[std::size_t(j)];
    if (l < 0 || l == exclude || l == best) continue;
    const double r = pb.rho(i, ch.patches[std::size_t(l)].prim);
    if (r < best_rho) {
      best_rho = r;
      best = l;
    }
  }
  return best;
}

// Patch `into` takes every point of `from` (leaving it empty) with the union's fitted
// primitive and cost, so that it needs no refit until it changes again.
void absorb(Chromosome& ch, int into, int from, const Primitive& prim, std::vector<int> members, double cost) {
  for (int i : ch.patches[std::size_t(from)].members) ch.label[std::size_t(i)] = into;
  Patch& ta = ch.patches[std::size_t(into)];
  ta.prim = PreparedPrimitive(prim);
  ta.members = std::move(members);
  ta.cost = cost;
  ta.cost_valid = true;
  ta.dirty = false;
  ta.fitted_size = ta.members.size();
  Patch& tb = ch.patches[std::size_t(from)];
  tb.members.clear();
  tb.dirty = false;
  tb.cost_valid = false;
}

}  // namespace

bool merge_adjacent(const Problem& pb, Chromosome& ch, int a, std::size_t max_candidates) {
  const std::vector<int> ma = current_members(ch, a);
  if (ma.empty()) return false;
  const double T = pb.truncation;
  auto cost_of_patch = [&](int k, const std::vector<int>& m) {
    const Patch& p = ch.patches[std::size_t(k)];
    return p.cost_valid ? p.cost : cost_on(pb, m, p.prim);
  };
  const double cost_a = cost_of_patch(a, ma);
  double best_delta = 0;
  int best_b = -1;
  Primitive best_prim;
  bool best_refit = false;
  double best_cost = 0;
  std::vector<int> best_union;
  const auto adj = adjacent_patches(pb, ch, ma, a);
  for (std::size_t c = 0; c < adj.size() && c < max_candidates; ++c) {
    const int b = adj[c].first;
    const std::vector<int> mb = current_members(ch, b);
    const double cost_b = cost_of_patch(b, mb);
    const double prior = -pb.patch_cost + pb.size_term(ma.size() + mb.size()) - pb.size_term(ma.size()) -
                         pb.size_term(mb.size()) - pb.edge_cost * adj[c].second;
    double delta, union_cost;
    Primitive prim;
    const bool a_small = ma.size() * 4 < mb.size(), b_small = mb.size() * 4 < ma.size();
    if (a_small || b_small) {
      // A small patch joining a much larger one: keep the large one's primitive, pay O(small).
      const std::vector<int>& small = a_small ? ma : mb;
      const int big = a_small ? b : a;
      union_cost = cost_on(pb, small, ch.patches[std::size_t(big)].prim) + (a_small ? cost_b : cost_a);
      delta = pb.w_error * (union_cost - cost_a - cost_b) / T + pb.w_prior * prior;
      prim = ch.patches[std::size_t(big)].prim.primitive();
    } else {
      std::vector<int> uni = ma;
      uni.insert(uni.end(), mb.begin(), mb.end());
      // Cheap screen on an even sample of the union before the full robust fit.
      std::vector<int> sample;
      const double stride = double(uni.size()) / 200.0;
      if (uni.size() > 400)
        for (int k = 0; k < 200; ++k) sample.push_back(uni[std::size_t(double(k) * stride)]);
      if (!sample.empty()) {
        const Fit quick = fit_best(FitData{pb.points, pb.normals, &sample}, pb.fit);
        if (!quick.valid || cost_on(pb, sample, PreparedPrimitive(quick.primitive)) > 0.5 * T * double(sample.size()))
          continue;
      }
      const Fit f = fit_patch(pb, uni);
      if (!f.valid) continue;
      union_cost = cost_on(pb, uni, PreparedPrimitive(f.primitive));
      delta = pb.w_error * (union_cost - cost_a - cost_b) / T + pb.w_prior * prior;
      prim = f.primitive;
    }
    if (delta < best_delta) {
      best_delta = delta;
      best_b = b;
      best_prim = prim;
      best_cost = union_cost;
      best_refit = a_small || b_small;
      best_union = ma;
      best_union.insert(best_union.end(), mb.begin(), mb.end());
    }
  }
  if (best_b < 0) return false;
  for (int i : best_union) ch.label[std::size_t(i)] = a;
  Patch& pa = ch.patches[std::size_t(a)];
  const std::size_t big_fitted = std::max(pa.fitted_size, ch.patches[std::size_t(best_b)].fitted_size);
  pa.prim = PreparedPrimitive(best_prim);
  pa.members = std::move(best_union);
  pa.cost = best_cost;
  pa.cost_valid = true;
  // Kept primitive: refit later with a warm start; new fit: already optimal for the union.
  pa.dirty = best_refit;
  pa.fitted_size = best_refit ? big_fitted : pa.members.size();
  Patch& pbb = ch.patches[std::size_t(best_b)];
  pbb.members.clear();
  pbb.dirty = false;
  pbb.cost_valid = false;
  return true;
}

// One primitive for the union of a and b that explains each part almost as well as its own
// primitive: per part, the mean ρ under the union's refit exceeds the part's own mean ρ by at most
// pb.equivalence_slack.
bool equivalent_union(const Problem& pb, const Patch& a, const Patch& b, const std::vector<int>& uni, Primitive& out,
                      double& union_cost) {
  const Fit f = fit_patch(pb, uni);
  if (!f.valid) return false;
  const PreparedPrimitive pu(f.primitive);
  const double ca = cost_on(pb, a.members, pu), cb = cost_on(pb, b.members, pu);
  if (ca > a.cost + pb.equivalence_slack * double(a.members.size())) return false;
  if (cb > b.cost + pb.equivalence_slack * double(b.members.size())) return false;
  out = f.primitive;
  union_cost = ca + cb;
  return true;
}

std::vector<std::pair<std::pair<int, int>, int>> adjacent_pairs(const Problem& pb, const Chromosome& ch) {
  std::map<std::pair<int, int>, int> shared;
  for (std::size_t i = 0; i < pb.size(); ++i) {
    const int a = ch.label[i];
    if (a < 0) continue;
    for (int j : pb.graph.neighbors(i)) {
      const int b = ch.label[std::size_t(j)];
      if (b > a) ++shared[{a, b}];
    }
  }
  std::vector<std::pair<std::pair<int, int>, int>> pairs(shared.begin(), shared.end());
  std::stable_sort(pairs.begin(), pairs.end(), [](const auto& x, const auto& y) { return x.second > y.second; });
  return pairs;
}

void merge_equivalent(const Problem& pb, Chromosome& ch) {
  for (int sweep = 0; sweep < 8; ++sweep) {
    const auto pairs = adjacent_pairs(pb, ch);
    std::vector<char> touched(ch.patches.size(), 0);
    bool merged = false;
    for (const auto& [ab, count] : pairs) {
      const auto [a, b] = ab;
      if (touched[std::size_t(a)] || touched[std::size_t(b)]) continue;
      const Patch& pa = ch.patches[std::size_t(a)];
      const Patch& pbb = ch.patches[std::size_t(b)];
      if (pa.members.empty() || pbb.members.empty()) continue;
      std::vector<int> uni = pa.members;
      uni.insert(uni.end(), pbb.members.begin(), pbb.members.end());
      Primitive prim;
      double cost = 0;
      if (!equivalent_union(pb, pa, pbb, uni, prim, cost)) continue;
      absorb(ch, a, b, prim, std::move(uni), cost);
      touched[std::size_t(a)] = touched[std::size_t(b)] = 1;
      merged = true;
    }
    refresh(pb, ch);
    if (!merged) break;
  }
}

bool split_misfit(const Problem& pb, Chromosome& ch, int a) {
  const std::vector<int> ma = current_members(ch, a);
  const std::size_t m = std::size_t(std::max(pb.min_size, 4));
  if (ma.size() < 2 * m) return false;
  const PreparedPrimitive prim = ch.patches[std::size_t(a)].prim;
  // Patch-local arrays: this runs once per offspring (and on every patch of every greedy
  // individual), and arrays the size of the cloud cost more to allocate and clear than the
  // patch's own work. A member's slot is its position in the sorted member list.
  std::vector<int> sorted;
  const bool in_order = std::is_sorted(ma.begin(), ma.end());
  if (!in_order) sorted = ma, std::sort(sorted.begin(), sorted.end());
  const std::vector<int>& keys = in_order ? ma : sorted;
  auto slot = [&](int i) -> std::ptrdiff_t {  // -1: not a member
    const auto it = std::lower_bound(keys.begin(), keys.end(), i);
    return it != keys.end() && *it == i ? it - keys.begin() : -1;
  };
  // Signed distances in units of σ, averaged over the point and its graph neighbours in the
  // patch: noise averages out (to ≈ σ/√7 on a 6-neighbour graph) while the offset of a surface
  // the primitive does not describe stays.
  std::vector<double> d(keys.size());
  for (std::size_t k = 0; k < keys.size(); ++k) d[k] = prim.distance(pb.points[std::size_t(keys[k])]) / pb.sigma;
  std::vector<signed char> side(keys.size(), 0);
  for (std::size_t k = 0; k < keys.size(); ++k) {
    double s = d[k];
    int c = 1;
    for (int j : pb.graph.neighbors(std::size_t(keys[k])))
      if (ch.label[std::size_t(j)] == a) {
        const std::ptrdiff_t t = slot(j);
        if (t >= 0) s += d[std::size_t(t)];
        ++c;
      }
    s /= c;
    side[k] = s > pb.split_offset ? 1 : s < -pb.split_offset ? -1 : 2;
  }
  // Connected pieces of each offset side become patches of their own (in member order, so that
  // the new patches' labels do not depend on how the members are stored).
  bool split = false;
  std::vector<int> piece;
  for (int i0 : ma) {
    const std::size_t k0 = std::size_t(slot(i0));
    const signed char sd = side[k0];
    if (sd != 1 && sd != -1) continue;
    piece.assign(1, i0);
    side[k0] = 0;
    for (std::size_t h = 0; h < piece.size(); ++h)
      for (int j : pb.graph.neighbors(std::size_t(piece[h]))) {
        if (ch.label[std::size_t(j)] != a) continue;
        const std::ptrdiff_t t = slot(j);
        if (t >= 0 && side[std::size_t(t)] == sd) {
          side[std::size_t(t)] = 0;
          piece.push_back(j);
        }
      }
    if (piece.size() < m || piece.size() * 2 > ma.size()) continue;
    const int l = int(ch.patches.size());
    ch.patches.emplace_back();
    for (int i : piece) ch.set(i, l);
    split = true;
  }
  return split;
}

void split_sweep(const Problem& pb, Chromosome& ch) {
  Chromosome before = ch;
  bool any = false;
  const std::size_t K = ch.patches.size();
  for (std::size_t k = 0; k < K; ++k) any |= split_misfit(pb, ch, int(k));
  if (!any) return;
  refresh(pb, ch);
  fine_tune_boundaries(pb, ch, 2);
  absorb_noise(pb, ch);
  merge_sweep(pb, ch);
  fine_tune_boundaries(pb, ch, 2);
  if (!(ch.energy < before.energy)) ch = std::move(before);
}

// Whether patch c can be reached from patch a over the graph through points the union primitive
// explains (ρ < T), within `max_rings` rings: the gap between two pieces of one band lies on the
// band's surface (its points were taken by the neighbour within noise). Two faces that one
// primitive happens to fit (the opposite side walls of a plate on one cylinder) have the rest of
// the part between them, off that primitive.
bool bridged(const Problem& pb, const Chromosome& ch, int a, int c, const PreparedPrimitive& prim, int max_rings) {
  // From the smaller piece; the visited flags are allocated per call, which is rare (one per
  // candidate pair that passed the union fit).
  if (ch.patches[std::size_t(a)].members.size() > ch.patches[std::size_t(c)].members.size()) std::swap(a, c);
  std::vector<int> frontier = ch.patches[std::size_t(a)].members, next;
  std::vector<char> seen(pb.size(), 0);
  for (int i : frontier) seen[std::size_t(i)] = 1;
  for (int ring = 0; ring < max_rings && !frontier.empty(); ++ring) {
    next.clear();
    for (int i : frontier)
      for (int j : pb.graph.neighbors(std::size_t(i))) {
        if (seen[std::size_t(j)]) continue;
        seen[std::size_t(j)] = 1;
        if (ch.label[std::size_t(j)] == c) return true;
        if (pb.rho(j, prim) < pb.truncation) next.push_back(j);
      }
    frontier.swap(next);
  }
  return false;
}

bool is_plane(const Chromosome& ch, int k) {
  return ch.patches[std::size_t(k)].prim.primitive().type == PrimitiveType::plane;
}

std::vector<std::pair<int, int>> separated_pairs(const std::vector<std::vector<int>>& adj,
                                                 const std::function<bool(int, int)>& keep) {
  std::vector<std::pair<int, int>> cand;
  for (std::size_t b = 0; b < adj.size(); ++b)
    for (std::size_t x = 0; x < adj[b].size(); ++x)
      for (std::size_t y = x + 1; y < adj[b].size(); ++y) {
        const int a = adj[b][x], c = adj[b][y];
        if (!keep(a, c)) continue;
        if (std::binary_search(adj[std::size_t(a)].begin(), adj[std::size_t(a)].end(), c)) continue;
        cand.emplace_back(a, c);
      }
  std::sort(cand.begin(), cand.end());
  cand.erase(std::unique(cand.begin(), cand.end()), cand.end());
  return cand;
}

bool one_band(const Problem& pb, const Chromosome& ch, int a, int c, bool curved_only) {
  // On an even sample of the union (most candidate pairs are not one surface), before any full
  // robust fit.
  const Patch& pa = ch.patches[std::size_t(a)];
  const Patch& pc = ch.patches[std::size_t(c)];
  std::vector<int> sample;
  const std::size_t n = pa.members.size() + pc.members.size(), cap = 100;
  for (std::size_t k = 0; k < std::min(cap, n); ++k) {
    const std::size_t t = n <= cap ? k : std::size_t(double(k) * double(n) / double(cap));
    sample.push_back(t < pa.members.size() ? pa.members[t] : pc.members[t - pa.members.size()]);
  }
  const Fit quick = fit_best(FitData{pb.points, pb.normals, &sample}, pb.fit);
  if (!quick.valid || (curved_only && quick.primitive.type == PrimitiveType::plane)) return false;
  const PreparedPrimitive pq(quick.primitive);
  return cost_on(pb, sample, pq) <= 0.5 * pb.truncation * double(sample.size()) && bridged(pb, ch, a, c, pq);
}

std::vector<int> largest_first(const Chromosome& ch) {
  std::vector<int> order(ch.patches.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = int(k);
  std::stable_sort(order.begin(), order.end(), [&](int x, int y) {
    return ch.patches[std::size_t(x)].members.size() > ch.patches[std::size_t(y)].members.size();
  });
  return order;
}

bool merge_separated(const Problem& pb, Chromosome& ch) {
  const double T = pb.truncation;
  bool any = false;
  for (int sweep = 0; sweep < 3; ++sweep) {
    const std::size_t K = ch.patches.size();
    const std::vector<std::vector<int>> adj = patch_neighbours(pb, ch);
    // Candidates: two patches of one type that do not touch but share a neighbour patch, the
    // smaller first (the pieces of a band a larger face cut apart).
    // Curved pieces of a band may have been typed differently (a short piece of a cone is fitted
    // as well by a sphere or a cylinder); a plane pairs only with a plane.
    std::vector<std::pair<int, int>> cand =
        separated_pairs(adj, [&](int a, int c) { return is_plane(ch, a) == is_plane(ch, c); });
    auto size_of = [&](const std::pair<int, int>& p) {
      return ch.patches[std::size_t(p.first)].members.size() + ch.patches[std::size_t(p.second)].members.size();
    };
    std::stable_sort(cand.begin(), cand.end(), [&](const auto& x, const auto& y) { return size_of(x) < size_of(y); });
    std::vector<char> touched(K, 0);
    bool merged = false;
    for (const auto& [a, c] : cand) {
      if (touched[std::size_t(a)] || touched[std::size_t(c)]) continue;
      const Patch& pa = ch.patches[std::size_t(a)];
      const Patch& pc = ch.patches[std::size_t(c)];
      if (!one_band(pb, ch, a, c, false)) continue;
      std::vector<int> uni = pa.members;
      uni.insert(uni.end(), pc.members.begin(), pc.members.end());
      const Fit f = fit_patch(pb, uni);
      if (!f.valid) continue;
      const PreparedPrimitive pu(f.primitive);
      const double union_cost = cost_on(pb, uni, pu);
      // No boundary edge changes: the two patches do not touch.
      const double prior = -pb.patch_cost + pb.size_term(uni.size()) - pb.size_term(pa.members.size()) -
                           pb.size_term(pc.members.size());
      if (!(pb.w_error * (union_cost - pa.cost - pc.cost) / T + pb.w_prior * prior < 0)) continue;
      absorb(ch, a, c, f.primitive, std::move(uni), union_cost);
      touched[std::size_t(a)] = touched[std::size_t(c)] = 1;
      merged = true;
    }
    refresh(pb, ch);
    any |= merged;
    if (!merged) break;
  }
  return any;
}

void merge_sweep(const Problem& pb, Chromosome& ch) {
  // Largest patches first: they have the most reliable primitives to absorb their neighbours into.
  for (int k : largest_first(ch))
    for (int guard = 0; guard < 16 && merge_adjacent(pb, ch, k); ++guard) {
    }
  refresh(pb, ch);
}

bool merge_all_neighbours(const Problem& pb, Chromosome& ch) {
  bool any = false;
  for (int sweep = 0; sweep < 4; ++sweep) {
    bool merged = false;
    // Largest patches first, as merge_sweep; labels shift after a kept merge, so the order is
    // rebuilt then.
    std::vector<int> order = largest_first(ch);
    for (std::size_t r = 0; r < ch.patches.size();) {
      Chromosome trial = ch;
      // merge_adjacent's estimate keeps the larger part's primitive for a small part; the refit
      // that follows may choose another type, so the energy after it decides.
      if (merge_adjacent(pb, trial, order[r], std::numeric_limits<std::size_t>::max())) refresh(pb, trial);
      if (trial.energy < ch.energy) {
        ch = std::move(trial);
        order = largest_first(ch);
        merged = any = true;  // the patch at this rank may merge again
      } else {
        ++r;
      }
    }
    if (!merged) break;
  }
  return any;
}

void absorb_noise(const Problem& pb, Chromosome& ch) {
  for (int sweep = 0; sweep < 8; ++sweep) {
    bool changed = false;
    for (std::size_t i = 0; i < pb.size(); ++i) {
      if (ch.label[i] >= 0) continue;
      double r;
      const int b = best_neighbour_patch(pb, ch, int(i), r);
      if (b >= 0 && r < pb.truncation) {
        ch.set(int(i), b);
        changed = true;
      }
    }
    if (!changed) break;
  }
  refresh(pb, ch);
}

void assign_leftovers(const Problem& pb, Chromosome& ch) {
  std::vector<std::pair<int, int>> moves;
  for (int sweep = 0; sweep < 8; ++sweep) {
    moves.clear();
    for (std::size_t i = 0; i < pb.size(); ++i) {
      if (ch.label[i] >= 0) continue;
      int best = -1;
      double best_d = pb.truncation * pb.sigma * pb.sigma;
      for (int j : pb.graph.neighbors(i)) {
        const int l = ch.label[std::size_t(j)];
        if (l < 0 || l == best) continue;
        const double d = ch.patches[std::size_t(l)].prim.distance(pb.points[i]);
        if (d * d < best_d) best_d = d * d, best = l;
      }
      if (best >= 0) moves.emplace_back(int(i), best);
    }
    if (moves.empty()) break;
    // The primitives stay as the energy chose them: labels change, fits do not.
    for (const auto& [i, l] : moves) ch.label[std::size_t(i)] = l;
  }
  refresh(pb, ch);
  for (Patch& p : ch.patches) p.cost = cost_on(pb, p.members, p.prim);
  ch.energy = energy(pb, ch);
}

void dissolve_small(const Problem& pb, Chromosome& ch) {
  bool any = false;
  for (std::size_t k = 0; k < ch.patches.size(); ++k) {
    const std::vector<int> m = current_members(ch, int(k));
    if (m.empty() || m.size() >= std::size_t(std::max(4, pb.min_size))) continue;
    for (int i : m) ch.set(i, -1);
    any = true;
  }
  if (any) absorb_noise(pb, ch);
}

void expand_patch(const Problem& pb, Chromosome& ch, int a, int rings) {
  const std::vector<int> ma = current_members(ch, a);
  if (ma.empty()) return;
  const PreparedPrimitive prim = ch.patches[std::size_t(a)].prim;
  std::vector<int> frontier;
  for (int i : ma)
    for (int j : pb.graph.neighbors(std::size_t(i)))
      if (ch.label[std::size_t(j)] != a) frontier.push_back(j);
  for (int ring = 0; ring < rings && !frontier.empty(); ++ring) {
    std::vector<int> next;
    for (int q : frontier) {
      const int own = ch.label[std::size_t(q)];
      if (own == a) continue;
      const double ra = pb.rho(q, prim);
      const double ro = own >= 0 ? pb.rho(q, ch.patches[std::size_t(own)].prim) : pb.truncation;
      if (ra < pb.truncation && ra < ro - 0.25) {
        ch.set(q, a);
        for (int j : pb.graph.neighbors(std::size_t(q)))
          if (ch.label[std::size_t(j)] != a) next.push_back(j);
      }
    }
    frontier.swap(next);
  }
}

void contract_patch(const Problem& pb, Chromosome& ch, int a) {
  const std::vector<int> ma = current_members(ch, a);
  const PreparedPrimitive prim = ch.patches[std::size_t(a)].prim;
  for (int i : ma) {
    const double r = pb.rho(i, prim);
    double rb;
    const int b = best_neighbour_patch(pb, ch, i, rb, a);
    if (b >= 0 && rb < pb.truncation && rb < r - 1.0) ch.set(i, b);
    else if (r >= pb.truncation) ch.set(i, -1);
  }
}

void fine_tune_boundaries(const Problem& pb, Chromosome& ch, int sweeps) {
  std::vector<std::pair<int, int>> moves;
  for (int s = 0; s < sweeps; ++s) {
    moves.clear();
    // Jacobi sweep: decide every boundary point on the same primitives, then move.
    for (std::size_t i = 0; i < pb.size(); ++i) {
      const int own = ch.label[i];
      if (own < 0) continue;
      bool boundary = false;
      for (int j : pb.graph.neighbors(i)) boundary |= ch.label[std::size_t(j)] != own;
      if (!boundary) continue;
      double rb;
      const int b = best_neighbour_patch(pb, ch, int(i), rb, own);
      if (b >= 0 && rb < pb.rho(int(i), ch.patches[std::size_t(own)].prim) - 0.5) moves.emplace_back(int(i), b);
    }
    for (const auto& [i, b] : moves) ch.set(i, b);
    refresh(pb, ch);
    if (moves.empty()) break;
  }
}

void crossover(const Problem& pb, Chromosome& child, const Chromosome& other, Rng& rng) {
  if (child.patches.size() < 2) return;
  const int a = int(std::min(child.patches.size() - 1, std::size_t(uniform01(rng) * double(child.patches.size()))));
  const std::vector<int> ma = current_members(child, a);
  const auto adj = adjacent_patches(pb, child, ma, a);
  if (adj.empty()) return;
  const int b = adj[std::min(adj.size() - 1, std::size_t(uniform01(rng) * double(adj.size())))].first;
  // The boundary region: points of a and b within three rings of their common boundary.
  std::vector<int> region;
  std::vector<char> in(pb.size(), 0);
  for (int i : ma)
    for (int j : pb.graph.neighbors(std::size_t(i)))
      if (child.label[std::size_t(j)] == b) {
        if (!in[std::size_t(i)]) in[std::size_t(i)] = 1, region.push_back(i);
        if (!in[std::size_t(j)]) in[std::size_t(j)] = 1, region.push_back(j);
      }
  for (int ring = 0, begin = 0; ring < 3; ++ring) {
    const int end = int(region.size());
    for (int k = begin; k < end; ++k)
      for (int j : pb.graph.neighbors(std::size_t(region[std::size_t(k)]))) {
        const int l = child.label[std::size_t(j)];
        if ((l == a || l == b) && !in[std::size_t(j)]) in[std::size_t(j)] = 1, region.push_back(j);
      }
    begin = end;
  }
  // Which of the other parent's patches play a and b there: the majority labels.
  std::map<int, int> votes_a, votes_b;
  for (int i : region) ++(child.label[std::size_t(i)] == a ? votes_a : votes_b)[other.label[std::size_t(i)]];
  auto majority = [](const std::map<int, int>& v) {
    int best = -1, count = 0;
    for (const auto& [l, c] : v)
      if (c > count) best = l, count = c;
    return best;
  };
  const int oa = majority(votes_a), ob = majority(votes_b);
  if (oa < 0 || ob < 0 || oa == ob) return;
  for (int i : region) {
    const int l = other.label[std::size_t(i)];
    if (l == oa) child.set(i, a);
    else if (l == ob) child.set(i, b);
  }
  refresh(pb, child);
}

}  // namespace primrecon::seg
