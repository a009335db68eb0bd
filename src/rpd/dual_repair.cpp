// SPDX-License-Identifier: GPL-3.0-or-later
#include "rpd/dual_repair.hpp"

#include <algorithm>
#include <limits>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <queue>
#include <unordered_map>
#include <unordered_set>

#include <tbb/parallel_sort.h>

namespace primrecon::rpd_detail {
namespace {

std::uint64_t edge_key(int a, int b) {
  const auto lo = std::uint32_t(std::min(a, b)), hi = std::uint32_t(std::max(a, b));
  return (std::uint64_t(lo) << 32) | hi;
}

struct EdgeRec {
  std::uint64_t key;
  int face;
  bool operator<(const EdgeRec& o) const { return key != o.key ? key < o.key : face < o.face; }
};

std::vector<EdgeRec> edge_records(Context& ctx, const std::vector<Triangle>& faces, const std::vector<char>& alive) {
  std::vector<EdgeRec> recs;
  recs.reserve(faces.size() * 3);
  for (std::size_t f = 0; f < faces.size(); ++f) {
    if (!alive[f]) continue;
    for (int e = 0; e < 3; ++e) recs.push_back({edge_key(faces[f][e], faces[f][(e + 1) % 3]), int(f)});
  }
  ctx.arena().execute([&] { tbb::parallel_sort(recs.begin(), recs.end()); });  // keys are unique
  return recs;
}

// Calls fn(begin, end) for each run of records on one edge.
template <class Fn>
void for_each_edge(const std::vector<EdgeRec>& recs, Fn&& fn) {
  for (std::size_t b = 0; b < recs.size();) {
    std::size_t e = b + 1;
    while (e < recs.size() && recs[e].key == recs[b].key) ++e;
    fn(b, e);
    b = e;
  }
}

// 4 sqrt(3) area / sum of squared edge lengths: 1 for equilateral, 0 for degenerate.
double quality(const Triangle& t, const std::vector<Vec3>& p) {
  const Vec3& a = p[std::size_t(t[0])];
  const Vec3& b = p[std::size_t(t[1])];
  const Vec3& c = p[std::size_t(t[2])];
  const double s = (b - a).squaredNorm() + (c - b).squaredNorm() + (a - c).squaredNorm();
  if (!(s > 0.0)) return 0.0;
  return 2.0 * std::sqrt(3.0) * (b - a).cross(c - a).norm() / s;
}

// True when face f traverses a -> b (rather than b -> a).
bool traverses(const Triangle& t, int a, int b) {
  for (int e = 0; e < 3; ++e)
    if (t[e] == a && t[(e + 1) % 3] == b) return true;
  return false;
}

std::size_t remove_nonmanifold_edges(const std::vector<EdgeRec>& recs, const std::vector<Triangle>& faces,
                                     std::vector<char>& alive, const std::vector<Vec3>& p) {
  std::size_t removed = 0;
  for_each_edge(recs, [&](std::size_t b, std::size_t e) {
    if (e - b <= 2) return;
    std::vector<std::pair<double, int>> inc;
    for (std::size_t r = b; r < e; ++r)
      if (alive[std::size_t(recs[r].face)]) inc.push_back({quality(faces[std::size_t(recs[r].face)], p), recs[r].face});
    if (inc.size() <= 2) return;
    // Best two stay; ties keep the lower face index.
    std::sort(inc.begin(), inc.end(), [](const auto& x, const auto& y) {
      return x.first != y.first ? x.first > y.first : x.second < y.second;
    });
    for (std::size_t k = 2; k < inc.size(); ++k) {
      alive[std::size_t(inc[k].second)] = 0;
      ++removed;
    }
  });
  return removed;
}

std::size_t split_nonmanifold_vertices(const std::vector<Triangle>& faces, std::vector<char>& alive,
                                       std::size_t vertex_count) {
  std::vector<int> start(vertex_count + 1, 0);
  for (std::size_t f = 0; f < faces.size(); ++f)
    if (alive[f])
      for (int v : faces[f]) ++start[std::size_t(v) + 1];
  std::partial_sum(start.begin(), start.end(), start.begin());
  std::vector<int> inc(std::size_t(start.back()));
  std::vector<int> fill(start.begin(), start.end() - 1);
  for (std::size_t f = 0; f < faces.size(); ++f)
    if (alive[f])
      for (int v : faces[f]) inc[std::size_t(fill[std::size_t(v)]++)] = int(f);

  std::size_t removed = 0;
  std::vector<int> local, group;
  for (std::size_t v = 0; v < vertex_count; ++v) {
    local.clear();
    for (int k = start[v]; k < start[v + 1]; ++k)
      if (alive[std::size_t(inc[std::size_t(k)])]) local.push_back(inc[std::size_t(k)]);
    if (local.size() < 2) continue;
    // Fans: faces around v joined through a shared edge (v, w).
    group.assign(local.size(), -1);
    int groups = 0;
    for (std::size_t s = 0; s < local.size(); ++s) {
      if (group[s] >= 0) continue;
      group[s] = groups;
      std::vector<std::size_t> stack{s};
      while (!stack.empty()) {
        const std::size_t a = stack.back();
        stack.pop_back();
        for (std::size_t b = 0; b < local.size(); ++b) {
          if (group[b] >= 0) continue;
          const Triangle& ta = faces[std::size_t(local[a])];
          const Triangle& tb = faces[std::size_t(local[b])];
          bool share = false;
          for (int x : ta)
            if (x != int(v) && (x == tb[0] || x == tb[1] || x == tb[2])) share = true;
          if (share) {
            group[b] = groups;
            stack.push_back(b);
          }
        }
      }
      ++groups;
    }
    if (groups < 2) continue;
    std::vector<int> size(std::size_t(groups), 0);
    for (int g : group) ++size[std::size_t(g)];
    // Largest fan stays (ties: the one met first, i.e. holding the lowest face index).
    const int keep = int(std::max_element(size.begin(), size.end()) - size.begin());
    for (std::size_t s = 0; s < local.size(); ++s) {
      if (group[s] != keep) {
        alive[std::size_t(local[s])] = 0;
        ++removed;
      }
    }
  }
  return removed;
}

// Re-orients the faces that disagree with most of their neighbours.
std::size_t orient(const std::vector<EdgeRec>& recs, std::vector<Triangle>& faces, const std::vector<char>& alive) {
  std::vector<std::array<int, 3>> nbr(faces.size(), {-1, -1, -1});
  std::vector<std::array<char, 3>> same(faces.size(), {0, 0, 0});
  auto add = [&](int f, int g, bool s) {
    for (int k = 0; k < 3; ++k)
      if (nbr[std::size_t(f)][k] < 0) {
        nbr[std::size_t(f)][k] = g;
        same[std::size_t(f)][k] = s;
        return;
      }
  };
  for_each_edge(recs, [&](std::size_t b, std::size_t e) {
    if (e - b != 2) return;
    const int f = recs[b].face, g = recs[b + 1].face;
    const Triangle& tf = faces[std::size_t(f)];
    int a = -1, c = -1;
    for (int k = 0; k < 3; ++k) {
      const int x = tf[k], y = tf[(k + 1) % 3];
      if (edge_key(x, y) == recs[b].key) {
        a = x;
        c = y;
      }
    }
    const bool s = traverses(faces[std::size_t(g)], a, c);
    add(f, g, s);
    add(g, f, s);
  });
  // The faces come oriented by the surface's normals, which is right almost everywhere; a
  // global propagation would carry one wrong face's orientation across a whole component (and
  // cannot be consistent on a non-orientable piece), so each face only follows its neighbours'
  // majority, a few sweeps long.
  std::size_t flips = 0;
  for (int sweep = 0; sweep < 4; ++sweep) {
    std::size_t changed = 0;
    for (std::size_t f = 0; f < faces.size(); ++f) {
      if (!alive[f]) continue;
      int agree = 0, disagree = 0;
      for (int k = 0; k < 3; ++k) {
        if (nbr[f][k] < 0) continue;
        (same[f][k] ? disagree : agree) += 1;
      }
      if (disagree <= agree) continue;
      std::swap(faces[f][1], faces[f][2]);
      ++changed;
      for (int k = 0; k < 3; ++k) {
        const int g = nbr[f][k];
        if (g < 0) continue;
        same[f][k] ^= 1;
        for (int m = 0; m < 3; ++m)
          if (nbr[std::size_t(g)][m] == int(f)) same[std::size_t(g)][m] ^= 1;
      }
    }
    flips += changed;
    if (changed == 0) break;
  }
  return flips;
}

// Fills boundary loops of at most max_edges edges by ear clipping (shortest new diagonal first),
// never creating an edge that already exists.
void fill_holes(const std::vector<EdgeRec>& recs, std::vector<Triangle>& faces, std::vector<char>& alive,
                const std::vector<Vec3>& p, int max_edges, RepairCounts& counts) {
  // Hole edges run opposite to the boundary edges; traced edge by edge so that a vertex where
  // two holes touch (two outgoing hole edges) still decomposes into closed loops.
  std::vector<std::pair<int, int>> hole;  // (start, end)
  for_each_edge(recs, [&](std::size_t b, std::size_t e) {
    if (e - b != 1) return;
    const Triangle& t = faces[std::size_t(recs[b].face)];
    for (int k = 0; k < 3; ++k) {
      const int x = t[k], y = t[(k + 1) % 3];
      if (edge_key(x, y) == recs[b].key) hole.push_back({y, x});
    }
  });
  if (hole.empty()) return;
  std::sort(hole.begin(), hole.end());
  std::unordered_set<std::uint64_t> edges;
  edges.reserve(recs.size());
  for (const EdgeRec& r : recs) edges.insert(r.key);
  std::vector<char> used(hole.size(), 0);
  // First unused hole edge leaving v, or -1.
  auto next_edge = [&](int v) -> long {
    auto it = std::lower_bound(hole.begin(), hole.end(), std::make_pair(v, std::numeric_limits<int>::min()));
    for (; it != hole.end() && it->first == v; ++it) {
      const long id = long(it - hole.begin());
      if (!used[std::size_t(id)]) return id;
    }
    return -1;
  };
  std::vector<int> loop;
  for (std::size_t e0 = 0; e0 < hole.size(); ++e0) {
    if (used[e0]) continue;
    loop.clear();
    used[e0] = 1;
    loop.push_back(hole[e0].first);
    int v = hole[e0].second;
    bool ok = true;
    while (v != hole[e0].first) {
      const long id = next_edge(v);
      if (id < 0) {
        ok = false;  // orientation breaks here: no way on
        break;
      }
      used[std::size_t(id)] = 1;
      loop.push_back(v);
      v = hole[std::size_t(id)].second;
    }
    if (!ok || loop.size() < 3 || int(loop.size()) > max_edges) {
      ++counts.holes_left;
      continue;
    }
    std::vector<Triangle> added;
    while (loop.size() > 3) {
      double best = std::numeric_limits<double>::infinity();
      std::size_t best_t = loop.size();
      for (std::size_t t = 0; t < loop.size(); ++t) {
        const int a = loop[(t + loop.size() - 1) % loop.size()], c = loop[(t + 1) % loop.size()];
        if (a == c || edges.count(edge_key(a, c))) continue;
        const double len = (p[std::size_t(a)] - p[std::size_t(c)]).squaredNorm();
        if (len < best) {
          best = len;
          best_t = t;
        }
      }
      if (best_t == loop.size()) break;
      const std::size_t n = loop.size();
      const int a = loop[(best_t + n - 1) % n], b = loop[best_t], c = loop[(best_t + 1) % n];
      added.push_back({a, b, c});
      edges.insert(edge_key(a, c));
      loop.erase(loop.begin() + std::ptrdiff_t(best_t));
    }
    if (loop.size() != 3 || loop[0] == loop[1] || loop[1] == loop[2] || loop[2] == loop[0]) {
      ++counts.holes_left;
      continue;  // the diagonals already inserted only make later ears more cautious
    }
    added.push_back({loop[0], loop[1], loop[2]});
    for (const Triangle& t : added) {
      faces.push_back(t);
      alive.push_back(1);
    }
    ++counts.holes_filled;
    counts.hole_triangles_added += added.size();
  }
}

}  // namespace

void repair_dual(Context& ctx, std::vector<Triangle>& faces, const std::vector<Vec3>& positions, int max_hole_edges,
                 RepairCounts& counts) {
  std::vector<char> alive(faces.size(), 1);
  for (int round = 0; round < 4; ++round) {
    const std::size_t before_faces = faces.size();
    auto recs = edge_records(ctx, faces, alive);
    const std::size_t e = remove_nonmanifold_edges(recs, faces, alive, positions);
    const std::size_t v = split_nonmanifold_vertices(faces, alive, positions.size());
    counts.nonmanifold_removed += e;
    counts.nonmanifold_vertex_removed += v;
    if (e != 0 || v != 0) recs = edge_records(ctx, faces, alive);
    // Flips keep every edge's key and faces, so the records stay valid for the hole search.
    counts.orientation_flips += orient(recs, faces, alive);
    const std::size_t left_before = counts.holes_left;
    fill_holes(recs, faces, alive, positions, max_hole_edges, counts);
    if (e == 0 && v == 0 && faces.size() == before_faces) break;
    if (round < 3) counts.holes_left = left_before;  // recounted by the next round
  }
  std::size_t w = 0;
  for (std::size_t f = 0; f < faces.size(); ++f)
    if (alive[f]) faces[w++] = faces[f];
  faces.resize(w);
}

}  // namespace primrecon::rpd_detail
