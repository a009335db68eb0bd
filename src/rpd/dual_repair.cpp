// SPDX-License-Identifier: GPL-3.0-or-later
#include "rpd/dual_repair.hpp"

#include "core/mesh_topology.hpp"
#include "rpd/hole_fill.hpp"

#include <algorithm>
#include <limits>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <queue>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include <tbb/parallel_sort.h>

namespace primrecon::rpd_detail {
namespace {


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
    for (int e = 0; e < 3; ++e) recs.push_back({undirected_edge_key(faces[f][e], faces[f][(e + 1) % 3]), int(f)});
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

// Removes the face-connected components (through shared edges) of fewer than `min_faces` faces.
// No closed surface of a part is that small at the sampling's resolution; such a piece is a
// sliver of a cell left over by the other repairs (hex_nut, 50k points, 0.5% noise: one face on
// three collinear feature points, which the hole filler then closed with its reverse, a pillow).
// Their seeds are inserted into the main surface afterwards, like every isolated seed.
std::size_t remove_small_components(const std::vector<EdgeRec>& recs, std::vector<char>& alive, int min_faces) {
  if (min_faces <= 1) return 0;
  std::vector<int> root(alive.size());
  std::iota(root.begin(), root.end(), 0);
  auto find = [&](int x) {
    while (root[std::size_t(x)] != x) x = root[std::size_t(x)] = root[std::size_t(root[std::size_t(x)])];
    return x;
  };
  for_each_edge(recs, [&](std::size_t b, std::size_t e) {
    for (std::size_t r = b + 1; r < e; ++r) {
      const int x = find(recs[b].face), y = find(recs[r].face);
      if (x != y) root[std::size_t(std::max(x, y))] = std::min(x, y);
    }
  });
  std::vector<int> size(alive.size(), 0);
  for (std::size_t f = 0; f < alive.size(); ++f)
    if (alive[f]) ++size[std::size_t(find(int(f)))];
  std::size_t removed = 0;
  for (std::size_t f = 0; f < alive.size(); ++f)
    if (alive[f] && size[std::size_t(find(int(f)))] < min_faces) {
      alive[f] = 0;
      ++removed;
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
      if (undirected_edge_key(x, y) == recs[b].key) {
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

// Ear clipping of a closed loop (shortest new diagonal first), never creating an edge for which
// `exists` is true. Empty when it gets stuck (every diagonal exists, or the loop pinches).
template <class Exists>
std::vector<Triangle> clip_ears(std::vector<int> loop, const std::vector<Vec3>& p, Exists&& exists) {
  std::vector<Triangle> added;
  std::unordered_set<std::uint64_t> diagonals;
  while (loop.size() > 3) {
    double best = std::numeric_limits<double>::infinity();
    std::size_t best_t = loop.size();
    for (std::size_t t = 0; t < loop.size(); ++t) {
      const int a = loop[(t + loop.size() - 1) % loop.size()], c = loop[(t + 1) % loop.size()];
      if (a == c || exists(undirected_edge_key(a, c)) || diagonals.count(undirected_edge_key(a, c))) continue;
      const double len = (p[std::size_t(a)] - p[std::size_t(c)]).squaredNorm();
      if (len < best) {
        best = len;
        best_t = t;
      }
    }
    if (best_t == loop.size()) return {};
    const std::size_t n = loop.size();
    const int a = loop[(best_t + n - 1) % n], b = loop[best_t], c = loop[(best_t + 1) % n];
    added.push_back({a, b, c});
    diagonals.insert(undirected_edge_key(a, c));
    loop.erase(loop.begin() + std::ptrdiff_t(best_t));
  }
  if (loop.size() != 3 || loop[0] == loop[1] || loop[1] == loop[2] || loop[2] == loop[0]) return {};
  added.push_back({loop[0], loop[1], loop[2]});
  return added;
}

// The faces, alive flags and edge use counts of one fill_holes call, kept up to date as holes are
// filled and regrown. The vertex-to-face incidence is only built when a hole needs regrowing.
struct HoleMesh {
  std::vector<Triangle>& faces;
  std::vector<char>& alive;
  std::unordered_map<std::uint64_t, int> uses;  // alive faces on each edge
  std::vector<std::vector<int>> vf;             // vertex -> faces (dead ones included; check alive)

  void add(const Triangle& t) {
    faces.push_back(t);
    alive.push_back(1);
    for (int e = 0; e < 3; ++e) ++uses[undirected_edge_key(t[e], t[(e + 1) % 3])];
    if (!vf.empty())
      for (int v : t) vf[std::size_t(v)].push_back(int(faces.size()) - 1);
  }
  void remove(int f) {
    alive[std::size_t(f)] = 0;
    const Triangle& t = faces[std::size_t(f)];
    for (int e = 0; e < 3; ++e) --uses[undirected_edge_key(t[e], t[(e + 1) % 3])];
  }
  void build_incidence(std::size_t vertex_count) {
    if (!vf.empty()) return;
    vf.resize(vertex_count);
    for (std::size_t f = 0; f < faces.size(); ++f)
      if (alive[f])
        for (int v : faces[f]) vf[std::size_t(v)].push_back(int(f));
  }
  // The alive face other than those in `skip` that holds edge (x, y), or -1.
  template <class Skip>
  int face_on(int x, int y, Skip&& skip) const {
    for (int g : vf[std::size_t(x)]) {
      if (!alive[std::size_t(g)] || skip(g)) continue;
      const Triangle& t = faces[std::size_t(g)];
      if (t[0] == y || t[1] == y || t[2] == y) return g;
    }
    return -1;
  }
};

// Fallback for a hole that ear clipping could not close, or whose boundary could not be traced
// into one oriented loop (a face on its rim turned the wrong way, or the loop pinched at a
// vertex): remove the faces round the hole's vertices, one more ring per try, and clip the new,
// larger loop. Every vertex of the removed faces that is not on the new loop leaves the mesh
// (restricted_power_diagram inserts such seeds again afterwards). The removed region must not
// touch another hole, and its new boundary must be a single loop, traced from the orientation of
// the faces outside it. `large`: each fill is checked against the other faces (see fill_holes);
// with `keep_crossing` too, when no ring gives a fill that misses them, the first crossing fill
// found (the smallest region) is kept rather than leave the hole open, and *crossed is set.
// Returns the faces removed (0 = not closed, nothing changed).
std::size_t regrow_and_fill(Context& ctx, HoleMesh& m, const std::vector<int>& hole_vertices,
                            const std::unordered_set<std::uint64_t>& hole_keys, const std::vector<Vec3>& p,
                            int max_rings, int max_edges, bool large, bool keep_crossing = false,
                            bool* crossed = nullptr) {
  m.build_incidence(p.size());
  std::vector<int> crossing_region;       // the kept last resort's region and fill
  std::vector<Triangle> crossing_fill;
  const auto replace = [&](std::vector<int> removed, const std::vector<Triangle>& added) {
    std::sort(removed.begin(), removed.end());
    for (int f : removed) m.remove(f);
    for (const Triangle& t : added) m.add(t);
    return removed.size();
  };
  std::unordered_set<int> region;
  std::vector<int> frontier = hole_vertices;
  for (int ring = 0; ring < max_rings; ++ring) {
    std::vector<int> next;
    for (int v : frontier)
      for (int f : m.vf[std::size_t(v)])
        if (m.alive[std::size_t(f)] && region.insert(f).second)
          for (int w : m.faces[std::size_t(f)]) next.push_back(w);
    std::sort(next.begin(), next.end());
    next.erase(std::unique(next.begin(), next.end()), next.end());
    frontier = std::move(next);
    const auto in_region = [&](int g) { return region.count(g) != 0; };

    std::unordered_map<std::uint64_t, int> region_uses;
    std::vector<std::pair<int, int>> loop_edges;  // (start, end), against the outside face
    bool touches_other_hole = false;
    for (int f : region) {
      const Triangle& t = m.faces[std::size_t(f)];
      for (int e = 0; e < 3; ++e) {
        const int x = t[e], y = t[(e + 1) % 3];
        const std::uint64_t key = undirected_edge_key(x, y);
        ++region_uses[key];
        if (m.uses.at(key) == 1 && !hole_keys.count(key)) touches_other_hole = true;
        const int g = m.face_on(x, y, in_region);
        if (g < 0) continue;
        if (traverses(m.faces[std::size_t(g)], x, y)) loop_edges.push_back({y, x});
        else loop_edges.push_back({x, y});
      }
    }
    if (touches_other_hole) return 0;
    std::sort(loop_edges.begin(), loop_edges.end());
    loop_edges.erase(std::unique(loop_edges.begin(), loop_edges.end()), loop_edges.end());
    if (loop_edges.size() < 3 || int(loop_edges.size()) > max_edges) continue;
    // One loop through every edge, each vertex left exactly once.
    bool single = true;
    for (std::size_t k = 1; k < loop_edges.size(); ++k) single &= loop_edges[k].first != loop_edges[k - 1].first;
    if (!single) continue;
    std::vector<int> loop{loop_edges[0].first};
    for (int v = loop_edges[0].second; v != loop[0] && loop.size() <= loop_edges.size();) {
      loop.push_back(v);
      auto it = std::lower_bound(loop_edges.begin(), loop_edges.end(), std::make_pair(v, std::numeric_limits<int>::min()));
      if (it == loop_edges.end() || it->first != v) break;
      v = it->second;
    }
    if (loop.size() != loop_edges.size()) continue;
    const auto exists = [&](std::uint64_t key) {
      auto u = m.uses.find(key);
      auto r = region_uses.find(key);
      return u != m.uses.end() && u->second - (r == region_uses.end() ? 0 : r->second) > 0;
    };
    std::vector<Triangle> added;
    if (large) {  // see fill_holes: planar first, and never through another face
      const auto outside = [&](std::size_t f) { return m.alive[f] && !region.count(int(f)); };
      const auto reject_crossing = [&] {
        if (added.empty() || !fill_meets_others(ctx, m.faces, outside, p, added)) return;
        if (keep_crossing && crossing_fill.empty()) {
          crossing_region.assign(region.begin(), region.end());
          crossing_fill = added;
        }
        added.clear();
      };
      added = fill_planar_loop(loop, p, exists);
      reject_crossing();
      if (added.empty()) added = clip_ears(loop, p, exists);
      reject_crossing();
    } else {
      added = clip_ears(loop, p, exists);
    }
    if (added.empty()) continue;
    return replace(std::vector<int>(region.begin(), region.end()), added);
  }
  if (crossing_fill.empty()) return 0;
  if (crossed) *crossed = true;
  return replace(std::move(crossing_region), crossing_fill);
}

// Fills boundary loops of at most max_edges edges by ear clipping (shortest new diagonal first),
// never creating an edge that already exists; holes that fails are regrown (regrow_and_fill).
// Longer loops, up to max_large_edges, are filled by fill_planar_loop, whose triangles cannot cross
// one another, or failing that by the same ear clipping, provided the new faces meet no other face
// (a long loop round a thin wall's rim would otherwise be closed through the other sheet). With
// close_crossing, no hole the regrowing can reach is left open (see the last resorts below).
void fill_holes(Context& ctx, const std::vector<EdgeRec>& recs, std::vector<Triangle>& faces, std::vector<char>& alive,
                const std::vector<Vec3>& p, int max_edges, int max_large_edges, int regrow_rings, bool close_crossing,
                RepairCounts& counts) {
  // Hole edges run opposite to the boundary edges; traced edge by edge so that a vertex where
  // two holes touch (two outgoing hole edges) still decomposes into closed loops.
  std::vector<std::pair<int, int>> hole;  // (start, end)
  for_each_edge(recs, [&](std::size_t b, std::size_t e) {
    if (e - b != 1) return;
    const Triangle& t = faces[std::size_t(recs[b].face)];
    for (int k = 0; k < 3; ++k) {
      const int x = t[k], y = t[(k + 1) % 3];
      if (undirected_edge_key(x, y) == recs[b].key) hole.push_back({y, x});
    }
  });
  if (hole.empty()) return;
  std::sort(hole.begin(), hole.end());
  HoleMesh m{faces, alive, {}, {}};
  m.uses.reserve(recs.size());
  for (const EdgeRec& r : recs) ++m.uses[r.key];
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
  // Hole edges by vertex, either end (for the regrowing fallback, built when first needed).
  std::unordered_map<int, std::vector<std::size_t>> at_vertex;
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
    if (ok && int(loop.size()) > max_edges) {
      if (int(loop.size()) <= max_large_edges) {
        const auto exists = [&](std::uint64_t key) {
          auto u = m.uses.find(key);
          return u != m.uses.end() && u->second > 0;
        };
        const auto is_alive = [&](std::size_t f) { return alive[f] != 0; };
        std::vector<Triangle> added = fill_planar_loop(loop, p, exists);
        std::vector<Triangle> crossing;  // the first fill found, kept for the last resort below
        if (!added.empty() && fill_meets_others(ctx, faces, is_alive, p, added)) crossing = std::exchange(added, {});
        if (added.empty()) added = clip_ears(loop, p, exists);
        if (!added.empty() && fill_meets_others(ctx, faces, is_alive, p, added)) {
          if (crossing.empty()) crossing = std::move(added);
          added.clear();
        }
        if (!added.empty()) {
          for (const Triangle& t : added) m.add(t);
          ++counts.holes_filled;
          ++counts.holes_filled_large;
          counts.hole_triangles_added += added.size();
          continue;
        }
        // Else the faces round it go, ring by ring, as for a small hole the clipper cannot close.
        std::vector<int> verts = loop;
        std::sort(verts.begin(), verts.end());
        verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
        std::unordered_set<std::uint64_t> keys;
        for (std::size_t k = 0; k < loop.size(); ++k) keys.insert(undirected_edge_key(loop[k], loop[(k + 1) % loop.size()]));
        const std::size_t before = faces.size();
        const std::size_t removed = regrow_and_fill(ctx, m, verts, keys, p, regrow_rings, 2 * max_large_edges, true);
        if (removed > 0) {
          ++counts.holes_filled;
          ++counts.holes_filled_large;
          ++counts.holes_regrown;
          counts.hole_faces_removed += removed;
          counts.hole_triangles_added += faces.size() - before;
          continue;
        }
        // Last resort: a closed part's output must be closed, so the fill stays even though it
        // crosses other faces (thin_plate at 1%: a hole between two sheets 1.7σ apart, which any
        // fill crosses). The crossings are left to the untangling and counted there.
        if (close_crossing && !crossing.empty()) {
          for (const Triangle& t : crossing) m.add(t);
          counts.crossing_fill.insert(counts.crossing_fill.end(), crossing.begin(), crossing.end());
          ++counts.holes_filled;
          ++counts.holes_filled_large;
          ++counts.holes_closed_crossing;
          counts.hole_triangles_added += crossing.size();
          continue;
        }
      }
      ++counts.holes_left;
      ++counts.holes_too_large;
      continue;
    }
    if (ok && loop.size() >= 3) {
      const std::vector<Triangle> added = clip_ears(loop, p, [&](std::uint64_t key) {
        auto u = m.uses.find(key);
        return u != m.uses.end() && u->second > 0;
      });
      if (!added.empty()) {
        for (const Triangle& t : added) m.add(t);
        ++counts.holes_filled;
        counts.hole_triangles_added += added.size();
        continue;
      }
    }
    // The whole boundary component of e0 (undirected), all its edges consumed here.
    if (at_vertex.empty())
      for (std::size_t k = 0; k < hole.size(); ++k) {
        at_vertex[hole[k].first].push_back(k);
        at_vertex[hole[k].second].push_back(k);
      }
    std::vector<int> verts;
    std::unordered_set<std::uint64_t> keys;
    std::vector<std::size_t> stack{e0};
    std::unordered_set<std::size_t> seen{e0};
    while (!stack.empty()) {
      const std::size_t k = stack.back();
      stack.pop_back();
      used[k] = 1;
      keys.insert(undirected_edge_key(hole[k].first, hole[k].second));
      for (int w : {hole[k].first, hole[k].second}) {
        verts.push_back(w);
        for (std::size_t j : at_vertex[w])
          if (seen.insert(j).second) stack.push_back(j);
      }
    }
    std::sort(verts.begin(), verts.end());
    verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
    const std::size_t before = faces.size();
    const bool long_boundary = int(keys.size()) > max_edges;
    std::size_t removed =
        long_boundary ? 0 : regrow_and_fill(ctx, m, verts, keys, p, regrow_rings, 4 * max_edges, false);
    // Last resort, so that a closed part gives a closed output: the same regrowing, each fill
    // checked against the other faces as for a long hole, and the first crossing fill kept when
    // none misses them. It takes what the small-hole path leaves (every diagonal exists, or the
    // rim pinches) and boundaries too long for it that cannot be traced into one oriented loop
    // (anchor_dense at 1% with the coaxial snap: 82 edges round a face turned the wrong way).
    bool crossed = false;
    if (removed == 0 && (long_boundary ? int(keys.size()) <= max_large_edges : close_crossing))
      removed = regrow_and_fill(ctx, m, verts, keys, p, regrow_rings,
                                long_boundary ? 2 * max_large_edges : 4 * max_edges, true, close_crossing, &crossed);
    if (removed == 0) {
      ++counts.holes_left;
      if (long_boundary) ++counts.holes_too_large;
      continue;
    }
    if (crossed) {
      counts.crossing_fill.insert(counts.crossing_fill.end(), faces.begin() + std::ptrdiff_t(before), faces.end());
      ++counts.holes_closed_crossing;
      ++counts.holes_regrown_crossing;
    }
    ++counts.holes_filled;
    ++counts.holes_regrown;
    if (!ok) ++counts.holes_untraced;
    if (long_boundary) ++counts.holes_filled_large;
    counts.hole_faces_removed += removed;
    counts.hole_triangles_added += faces.size() - before;
  }
}

}  // namespace

void repair_dual(Context& ctx, std::vector<Triangle>& faces, const std::vector<Vec3>& positions,
                 const RepairLimits& limits, RepairCounts& counts) {
  std::vector<char> alive(faces.size(), 1);
  for (int round = 0; round < 4; ++round) {
    const std::size_t before_faces = faces.size();
    auto recs = edge_records(ctx, faces, alive);
    const std::size_t e = remove_nonmanifold_edges(recs, faces, alive, positions);
    const std::size_t v = split_nonmanifold_vertices(faces, alive, positions.size());
    counts.nonmanifold_removed += e;
    counts.nonmanifold_vertex_removed += v;
    if (e != 0 || v != 0) recs = edge_records(ctx, faces, alive);
    const std::size_t c = remove_small_components(recs, alive, limits.min_component_faces);
    counts.small_component_faces_removed += c;
    if (c != 0) recs = edge_records(ctx, faces, alive);
    // Flips keep every edge's key and faces, so the records stay valid for the hole search.
    counts.orientation_flips += orient(recs, faces, alive);
    const std::size_t left_before = counts.holes_left, large_before = counts.holes_too_large;
    fill_holes(ctx, recs, faces, alive, positions, limits.max_hole_edges, limits.max_large_hole_edges, limits.regrow_rings,
               limits.close_crossing, counts);
    if (e == 0 && v == 0 && c == 0 && faces.size() == before_faces) break;
    if (round < 3) counts.holes_left = left_before, counts.holes_too_large = large_before;  // recounted next round
  }
  std::size_t w = 0;
  for (std::size_t f = 0; f < faces.size(); ++f)
    if (alive[f]) faces[w++] = faces[f];
  faces.resize(w);
}

}  // namespace primrecon::rpd_detail
