// SPDX-License-Identifier: GPL-3.0-or-later
#include "rpd/restricted_power_diagram.hpp"

#include "core/errors.hpp"
#include "core/parallel.hpp"
#include "rpd/cell_clipper.hpp"
#include "rpd/dual_repair.hpp"
#include "rpd/projection.hpp"
#include "spatial/kdtree.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <unordered_map>

namespace primrecon {
namespace {

using namespace rpd_detail;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace

void validate(const RpdParams& params) {
  if (params.neighbours < 1)
    throw UsageError(fmt::format("rpd neighbours must be >= 1 (got {})", params.neighbours));
  if (!(params.sheet_angle > 0.0 && params.sheet_angle <= 180.0))
    throw UsageError(fmt::format("rpd sheet_angle must be in (0, 180] degrees (got {})", params.sheet_angle));
  if (params.max_hole_edges < 0)
    throw UsageError(fmt::format("rpd max_hole_edges must be >= 0 (got {})", params.max_hole_edges));
  if (params.min_component_faces < 0)
    throw UsageError(fmt::format("rpd min_component_faces must be >= 0 (got {})", params.min_component_faces));
  if (params.max_large_hole_edges < 0)
    throw UsageError(fmt::format("rpd max_large_hole_edges must be >= 0 (got {})", params.max_large_hole_edges));
  if (params.regrow_rings < 0)
    throw UsageError(fmt::format("rpd regrow_rings must be >= 0 (got {})", params.regrow_rings));
}

namespace {

void validate(const TriangleMesh& surface, const std::vector<Vec3>& seeds, const std::vector<double>& weights,
              const RpdParams& params) {
  if (surface.faces.empty()) throw InputError("restricted power diagram: the surface mesh has no faces");
  if (seeds.empty()) throw InputError("restricted power diagram: no seed points");
  if (!weights.empty() && weights.size() != seeds.size())
    throw InputError(fmt::format("restricted power diagram: {} weights for {} seeds (give one weight per seed, "
                                 "or none for a Voronoi diagram)", weights.size(), seeds.size()));
  if (seeds.size() >= std::size_t(1) << 31) throw InputError("restricted power diagram: too many seeds (max 2^31)");
  if (surface.faces.size() >= std::size_t(1) << 29)
    throw InputError("restricted power diagram: too many surface triangles (max 2^29)");
  for (std::size_t i = 0; i < seeds.size(); ++i)
    if (!seeds[i].allFinite()) throw InputError(fmt::format("restricted power diagram: seed {} is not finite", i));
  for (std::size_t i = 0; i < weights.size(); ++i)
    if (!std::isfinite(weights[i]))
      throw InputError(fmt::format("restricted power diagram: weight {} is not finite", i));
  for (std::size_t i = 0; i < surface.vertices.size(); ++i)
    if (!surface.vertices[i].allFinite())
      throw InputError(fmt::format("restricted power diagram: surface vertex {} is not finite", i));
  const int nv = int(surface.vertices.size());
  for (std::size_t f = 0; f < surface.faces.size(); ++f)
    for (int v : surface.faces[f])
      if (v < 0 || v >= nv)
        throw InputError(fmt::format("restricted power diagram: surface face {} uses vertex {} of {}", f, v, nv));
  validate(params);
}

struct DualTri {
  Triangle t;  // t[0] is the smallest seed index
  int face;
  Vec3 witness;
};

// One non-empty (seed, surface triangle) polygon and which triangle edges it has an edge on (bit
// e: edge e, from corner e to corner e + 1), for the connected components of the cell. Packed in
// 8 bytes (face < 2^29, checked): there are about four per seed, 8 M at 1 M seeds.
struct Piece {
  int seed;
  unsigned face_edges;  // face << 3 | edge bits
  int face() const { return int(face_edges >> 3); }
  unsigned edges() const { return face_edges & 7u; }
  bool operator<(const Piece& o) const { return seed != o.seed ? seed < o.seed : face_edges < o.face_edges; }
};
Piece make_piece(int seed, int face, unsigned edges) { return {seed, (unsigned(face) << 3) | edges}; }

struct ChunkOut {
  std::vector<DualTri> tris;
  std::vector<Piece> pieces_list;
  std::vector<RestrictedCell> cells;
  std::size_t pieces = 0, degenerate = 0, uncovered = 0;
  ClipStats stats;
};

// Seeds near point c, best power distance first, enough of them to be sure the first owns c.
void start_candidates(const SeedSet& seeds, const Vec3& c, const Vec3& face_normal, std::vector<int>& out,
                      std::vector<double>& sq) {
  const std::size_t n = seeds.positions->size();
  int k = int(std::min<std::size_t>(8, n));
  std::vector<std::pair<double, int>> order;
  while (true) {
    seeds.tree->knn(c, k, out, sq);
    order.clear();
    double worst_sq = 0.0;
    for (std::size_t t = 0; t < out.size(); ++t) {
      if (out[t] < 0) continue;
      worst_sq = std::max(worst_sq, sq[t]);
      if (!seeds.competes(out[t], face_normal)) continue;
      order.push_back({sq[t] - (seeds.weights ? seeds.weights[out[t]] : 0.0), out[t]});
    }
    std::sort(order.begin(), order.end());
    // A seed outside the k nearest has power >= worst_sq - max_weight.
    if (std::size_t(k) >= n || (!order.empty() && order.front().first < worst_sq - seeds.max_weight)) break;
    k = int(std::min<std::size_t>(std::size_t(k) * 4, n));
  }
  out.clear();
  for (const auto& [pw, j] : order) out.push_back(j);
}

void process_face(const TriangleMesh& surface, std::size_t f, const SeedSet& seeds, const RpdParams& params,
                  CellClipper& clipper, std::vector<int>& queue, std::vector<int>& cand, std::vector<double>& sq,
                  std::vector<std::atomic<unsigned char>>& has_cell, ChunkOut& out) {
  ClipInput in;
  for (int k = 0; k < 3; ++k) in.corner[k] = surface.vertices[std::size_t(surface.faces[f][k])];
  in.seeds = seeds.positions->data();
  in.weights = seeds.weights;
  if (triangle_degenerate(in)) {
    ++out.degenerate;
    return;
  }
  const Vec3 centroid = (in.corner[0] + in.corner[1] + in.corner[2]) / 3.0;
  const Vec3 normal = (in.corner[1] - in.corner[0]).cross(in.corner[2] - in.corner[0]).normalized();
  // Any seed whose cell meets the triangle will do as a start; with equal weights the nearest
  // seed to the centroid owns it (up to rounding), which one cheap query finds.
  cand.clear();
  if (!seeds.weights) {
    const int s = seeds.tree->nearest(centroid);
    if (seeds.competes(s, normal)) cand.push_back(s);
  }

  // The cells meeting a convex triangle are connected through shared edges, so a walk from one
  // non-empty cell over the bisectors of its polygon's edges finds them all.
  queue.clear();
  std::size_t head = 0;
  for (int attempt = 0; attempt < 2; ++attempt) {
    if (attempt == 1) {
      if (!queue.empty() && !clipper.polygon().empty()) break;
      start_candidates(seeds, centroid, normal, cand, sq);
    }
    for (const int s : cand) {
      if (std::find(queue.begin(), queue.end(), s) != queue.end()) continue;
      clipper.clip(in, normal, s, seeds, out.stats);
      queue.push_back(s);
      if (!clipper.polygon().empty()) break;
    }
  }
  if (queue.empty()) {
    ++out.uncovered;
    return;
  }
  head = queue.size() - 1;  // the last one tried is the non-empty start, or nothing was found
  bool first = true;
  while (head < queue.size()) {
    const int i = queue[head++];
    if (!first) clipper.clip(in, normal, i, seeds, out.stats);
    first = false;
    const auto& poly = clipper.polygon();
    if (poly.empty()) continue;
    ++out.pieces;
    has_cell[std::size_t(i)].store(1, std::memory_order_relaxed);
    unsigned edges = 0;
    for (const PolyVertex& v : poly)
      if (!is_bisector(v.next)) edges |= 1u << edge_of(v.next);
    out.pieces_list.push_back(make_piece(i, int(f), edges));
    for (const PolyVertex& v : poly) {
      if (is_bisector(v.next) && std::find(queue.begin(), queue.end(), v.next) == queue.end())
        queue.push_back(v.next);
      // A vertex of two bisectors: cells i, prev, next meet here. Seed i's polygon is
      // counter-clockwise, so (i, prev, next) is counter-clockwise about the face normal.
      if (is_bisector(v.prev) && is_bisector(v.next) && i < v.prev && i < v.next)
        out.tris.push_back({{i, v.prev, v.next}, int(f), v.x});
    }
    if (params.keep_cells) {
      RestrictedCell cell;
      cell.seed = i;
      cell.surface_face = int(f);
      for (const PolyVertex& v : poly) cell.polygon.push_back(v.x);
      out.cells.push_back(std::move(cell));
    }
  }
}

// Each seed's restricted cell can fall apart into several pieces on a coarse or curved surface
// (a cell reaching over a ridge, or round a thin feature, onto triangles where another seed's
// cell cuts it in two). Such a cell is not a disc and its dual is not a manifold. As geogram does
// for its restricted Delaunay triangulation, only the connected component that holds the seed is
// kept: pieces (seed, f) and (seed, g) are connected when f and g share a surface edge that both
// polygons have an edge on. The component on the seed's own triangle (the one it projects to)
// stays; when that triangle holds no piece (a power cell that misses its seed), the one with the
// most pieces. `pieces` is sorted by (seed, face); returns, per piece, whether it is
// dropped.
struct ComponentCounts {
  std::size_t split_seeds = 0, dropped_pieces = 0;
};

std::vector<char> seed_components(Context& ctx, const TriangleMesh& surface, const std::vector<Piece>& pieces,
                                  const std::vector<std::size_t>& seed_begin, const std::vector<int>& seed_face,
                                  ComponentCounts& counts) {
  std::vector<char> dropped(pieces.size(), 0);
  // Faces around each surface vertex (CSR), to find the triangle across an edge.
  const std::size_t nv = surface.vertices.size();
  std::vector<int> vf_start(nv + 1, 0);
  for (const Triangle& t : surface.faces)
    for (int v : t) ++vf_start[std::size_t(v) + 1];
  for (std::size_t v = 0; v < nv; ++v) vf_start[v + 1] += vf_start[v];
  std::vector<int> vf(static_cast<std::size_t>(vf_start[nv]));
  {
    std::vector<int> fill(vf_start.begin(), vf_start.end() - 1);
    for (std::size_t f = 0; f < surface.faces.size(); ++f)
      for (int v : surface.faces[f]) vf[std::size_t(fill[std::size_t(v)]++)] = int(f);
  }
  const std::size_t n_seeds = seed_begin.size() - 1;
  constexpr std::size_t chunk = 4096;
  std::vector<ComponentCounts> chunk_counts((n_seeds + chunk - 1) / chunk);
  parallel_for(ctx, chunk_counts.size(), [&](std::size_t c) {
    std::vector<int> parent;
    std::vector<int> comp_size;
    ComponentCounts& cc = chunk_counts[c];
    const std::size_t end = std::min(n_seeds, (c + 1) * chunk);
    for (std::size_t s = c * chunk; s < end; ++s) {
      const std::size_t b = seed_begin[s], e = seed_begin[s + 1], m = e - b;
      if (m < 2) continue;
      parent.resize(m);
      for (std::size_t k = 0; k < m; ++k) parent[k] = int(k);
      auto find = [&](int x) {
        while (parent[std::size_t(x)] != x) x = parent[std::size_t(x)] = parent[std::size_t(parent[std::size_t(x)])];
        return x;
      };
      auto local = [&](int face) -> long {
        const auto it = std::lower_bound(pieces.begin() + long(b), pieces.begin() + long(e), make_piece(int(s), face, 0));
        return it != pieces.begin() + long(e) && it->face() == face ? long(it - pieces.begin() - long(b)) : -1;
      };
      for (std::size_t k = 0; k < m; ++k) {
        const Piece& pc = pieces[b + k];
        const Triangle& tf = surface.faces[std::size_t(pc.face())];
        for (int t = 0; t < 3; ++t) {
          if (!(pc.edges() & (1u << t))) continue;
          const int u = tf[t], v = tf[(t + 1) % 3];
          for (int q = vf_start[std::size_t(u)]; q < vf_start[std::size_t(u) + 1]; ++q) {
            const int g = vf[std::size_t(q)];
            if (g == pc.face()) continue;
            const Triangle& tg = surface.faces[std::size_t(g)];
            int eg = -1;
            for (int r = 0; r < 3; ++r) {
              const int x = tg[r], y = tg[(r + 1) % 3];
              if ((x == u && y == v) || (x == v && y == u)) eg = r;
            }
            if (eg < 0) continue;
            const long lg = local(g);
            if (lg < 0 || !(pieces[b + std::size_t(lg)].edges() & (1u << eg))) continue;
            parent[std::size_t(find(int(k)))] = find(int(lg));
          }
        }
      }
      int keep = -1;
      if (seed_face[s] >= 0) {
        const long ls = local(seed_face[s]);
        if (ls >= 0) keep = find(int(ls));
      }
      comp_size.assign(m, 0);
      bool split = false;
      for (std::size_t k = 0; k < m; ++k) {
        comp_size[std::size_t(find(int(k)))] += 1;
        if (find(int(k)) != find(0)) split = true;
      }
      if (!split) continue;
      ++cc.split_seeds;
      if (keep < 0) keep = int(std::max_element(comp_size.begin(), comp_size.end()) - comp_size.begin());
      for (std::size_t k = 0; k < m; ++k)
        if (find(int(k)) != keep) {
          dropped[b + k] = 1;
          ++cc.dropped_pieces;
        }
    }
  }, 1);
  for (const ComponentCounts& cc : chunk_counts) {
    counts.split_seeds += cc.split_seeds;
    counts.dropped_pieces += cc.dropped_pieces;
  }
  return dropped;
}

// A restricted cell with only two neighbours j, k (a small cell folded over a sharp edge: its
// boundary is one arc against j and one against k, on the two sides of the edge) meets both at
// two points, so its dual is the pair (i, j, k), (i, k, j): a "pillow" that no manifold holds,
// and the repair used to drop it and leave seed i isolated (the one isolated seed of fandisk at
// 50k). Such a cell cuts the j-k boundary in two, i.e. seed i lies on the dual edge (j, k): split
// that edge at i. `faces` holds each pillow once (the duplicate already dropped); a pillow whose
// seeds are in no other configuration than this one (i in no other face, edge (j, k) in exactly
// one other face each way) is split, others are left to the repair. Returns the seeds inserted.
std::size_t insert_pinched_seeds(std::vector<Triangle>& faces, const std::vector<Triangle>& pillows) {
  auto edge_key = [](int a, int b) {
    return (std::uint64_t(std::uint32_t(std::min(a, b))) << 32) | std::uint32_t(std::max(a, b));
  };
  std::unordered_map<int, int> valence;       // pillow seeds -> faces holding them
  for (const Triangle& t : pillows)
    for (int v : t) valence[v] = 0;
  for (const Triangle& t : faces)
    for (int v : t)
      if (auto it = valence.find(v); it != valence.end()) ++it->second;
  struct Split {
    std::size_t pillow_face = 0;
    int p = -1, q = -1, r = -1;
    long forward = -1, backward = -1;  // faces traversing q -> r and r -> q
    int count = 0;
  };
  std::unordered_map<std::uint64_t, Split> splits;  // by edge (q, r)
  for (const Triangle& pl : pillows) {
    for (int c = 0; c < 3; ++c) {
      const int p = pl[c];
      if (valence[p] != 1) continue;
      Split s;
      s.p = p;
      s.q = pl[(c + 1) % 3];
      s.r = pl[(c + 2) % 3];
      splits.emplace(edge_key(s.q, s.r), s);
      break;
    }
  }
  if (splits.empty()) return 0;
  for (std::size_t f = 0; f < faces.size(); ++f) {
    const Triangle& t = faces[f];
    for (int e = 0; e < 3; ++e) {
      const int a = t[e], b = t[(e + 1) % 3], c = t[(e + 2) % 3];
      auto it = splits.find(edge_key(a, b));
      if (it == splits.end()) continue;
      Split& s = it->second;
      ++s.count;
      if (c == s.p) {
        s.pillow_face = f;
      } else if (a == s.q) {
        s.forward = long(f);
      } else {
        s.backward = long(f);
      }
    }
  }
  std::size_t inserted = 0;
  std::vector<char> remove(faces.size(), 0);
  std::vector<Triangle> added;
  std::vector<std::pair<std::uint64_t, Split>> ordered(splits.begin(), splits.end());
  std::sort(ordered.begin(), ordered.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  for (const auto& [key, s] : ordered) {
    if (s.count != 3 || s.forward < 0 || s.backward < 0) continue;
    const auto fw = std::size_t(s.forward), bw = std::size_t(s.backward);
    if (remove[fw] || remove[bw] || remove[s.pillow_face]) continue;
    auto apex = [&](std::size_t f) {
      for (int v : faces[f])
        if (v != s.q && v != s.r) return v;
      return -1;
    };
    const int a = apex(fw), b = apex(bw);
    if (a == b || a == s.p || b == s.p) continue;
    remove[fw] = remove[bw] = remove[s.pillow_face] = 1;
    added.push_back({s.q, s.p, a});
    added.push_back({s.p, s.r, a});
    added.push_back({s.r, s.p, b});
    added.push_back({s.p, s.q, b});
    ++inserted;
  }
  std::size_t w = 0;
  for (std::size_t f = 0; f < faces.size(); ++f)
    if (!remove[f]) faces[w++] = faces[f];
  faces.resize(w);
  faces.insert(faces.end(), added.begin(), added.end());
  return inserted;
}

// A seed in no triangle of the repaired dual: a cell with a single neighbour, one whose triangles
// the repair removed, or (without weights) a seed whose projection coincides with another's (on
// box_hole's Poisson surface at 50k, two seeds 0.25 spacings apart at a corner project to the same
// mesh vertex). Every
// input point must be a vertex of the graph, so the seed is inserted into the nearest dual
// triangle among those round its nearest seeds (1-to-3 split: the mesh stays a closed, oriented
// 2-manifold). Returns the seeds inserted.
std::size_t insert_isolated_seeds(std::vector<Triangle>& faces, const std::vector<Vec3>& positions, const KdTree& tree,
                                  const std::vector<int>& isolated) {
  std::unordered_map<int, std::vector<int>> around;  // seed -> faces holding it (near the isolated ones)
  std::vector<int> near;
  std::vector<double> sq;
  for (int i : isolated) {
    tree.knn(positions[std::size_t(i)], 9, near, sq);
    for (int j : near) around.emplace(j, std::vector<int>{});
  }
  for (std::size_t f = 0; f < faces.size(); ++f)
    for (int v : faces[f])
      if (auto it = around.find(v); it != around.end()) it->second.push_back(int(f));
  std::size_t inserted = 0;
  for (int i : isolated) {
    const Vec3& p = positions[std::size_t(i)];
    tree.knn(p, 9, near, sq);
    double best = std::numeric_limits<double>::infinity();
    int best_face = -1;
    for (int j : near) {
      for (int f : around[j]) {
        const Triangle& t = faces[std::size_t(f)];
        if (t[0] != j && t[1] != j && t[2] != j) continue;  // split since the list was made
        const double d = (closest_on_triangle(p, positions[std::size_t(t[0])], positions[std::size_t(t[1])],
                                              positions[std::size_t(t[2])]) - p).squaredNorm();
        if (d < best || (d == best && f < best_face)) best = d, best_face = f;
      }
    }
    if (best_face < 0) continue;
    const Triangle t = faces[std::size_t(best_face)];
    faces[std::size_t(best_face)] = {t[0], t[1], i};
    faces.push_back({t[1], t[2], i});
    faces.push_back({t[2], t[0], i});
    const int nf = int(faces.size());
    for (int v : {t[0], t[1], t[2], i})
      if (auto it = around.find(v); it != around.end()) {
        it->second.push_back(nf - 2);
        it->second.push_back(nf - 1);
        if (v == i) it->second.push_back(best_face);
      }
    ++inserted;
  }
  return inserted;
}

}  // namespace

RpdResult restricted_power_diagram(Context& ctx, const TriangleMesh& surface, const std::vector<Vec3>& seeds,
                                   const std::vector<double>& weights, const RpdParams& params) {
  validate(surface, seeds, weights, params);
  RpdResult result;
  RpdDiagnostics& diag = result.diagnostics;
  diag.seeds = seeds.size();
  diag.surface_faces = surface.faces.size();

  auto t0 = Clock::now();
  const bool sheets = params.sheet_angle < 180.0;
  std::vector<Vec3> positions, seed_normals;
  std::vector<int> face(seeds.size(), -1);  // surface triangle each seed projects to (-1: not computed)
  if (params.project_seeds || sheets || params.seed_component_only) {
    std::vector<double> dist;
    std::vector<Vec3> projected = closest_points(ctx, surface, seeds, dist, face);
    if (params.project_seeds) {
      const double tol = 1e-12 * bounding_box(surface.vertices).diagonal();
      for (double d : dist) {
        if (d > tol) ++diag.seeds_projected;
        diag.max_projection_distance = std::max(diag.max_projection_distance, d);
      }
      positions = std::move(projected);
    }
    if (sheets) {
      seed_normals.resize(seeds.size());
      for (std::size_t i = 0; i < seeds.size(); ++i) {
        const Triangle& f = surface.faces[std::size_t(face[i])];
        const Vec3& a = surface.vertices[std::size_t(f[0])];
        seed_normals[i] = (surface.vertices[std::size_t(f[1])] - a).cross(surface.vertices[std::size_t(f[2])] - a).normalized();
      }
    }
  }
  if (!params.project_seeds) positions = seeds;
  diag.seconds_projection = seconds_since(t0);

  t0 = Clock::now();
  const KdTree tree(positions);
  const int k = int(std::min<std::size_t>(std::size_t(params.neighbours), seeds.size() - 1));
  const KnnTable knn = k > 0 ? tree.knn_self(ctx, k) : KnnTable{};
  SeedSet set;
  set.positions = &tree.points();
  set.weights = weights.empty() ? nullptr : weights.data();
  set.max_weight = weights.empty() ? 0.0 : *std::max_element(weights.begin(), weights.end());
  set.tree = &tree;
  set.knn = &knn;
  if (sheets) {
    set.normals = seed_normals.data();
    set.min_dot = std::cos(params.sheet_angle * 3.14159265358979323846 / 180.0) - 1e-12;
  }

  constexpr std::size_t chunk = 256;
  const std::size_t nf = surface.faces.size();
  const std::size_t chunks = (nf + chunk - 1) / chunk;
  std::vector<ChunkOut> outs(chunks);
  std::vector<std::atomic<unsigned char>> has_cell(seeds.size());
  for (auto& h : has_cell) h.store(0, std::memory_order_relaxed);
  {
    ProgressScope progress(ctx, "rpd: restricted cells", nf);
    parallel_for(ctx, chunks, [&](std::size_t c) {
      CellClipper clipper;
      std::vector<int> queue, cand;
      std::vector<double> sq;
      const std::size_t end = std::min(nf, (c + 1) * chunk);
      for (std::size_t f = c * chunk; f < end; ++f)
        process_face(surface, f, set, params, clipper, queue, cand, sq, has_cell, outs[c]);
      progress.advance(end - c * chunk);
    }, 1);
  }

  std::vector<DualTri> tris;
  // Pieces by seed (counting sort; chunks are in face order, so each seed's run is in face order).
  std::vector<std::size_t> seed_begin(seeds.size() + 1, 0);
  for (const ChunkOut& o : outs)
    for (const Piece& pc : o.pieces_list) ++seed_begin[std::size_t(pc.seed) + 1];
  for (std::size_t i = 0; i < seeds.size(); ++i) seed_begin[i + 1] += seed_begin[i];
  std::vector<Piece> pieces(seed_begin.back());
  {
    std::vector<std::size_t> fill(seed_begin.begin(), seed_begin.end() - 1);
    for (ChunkOut& o : outs) {
      for (const Piece& pc : o.pieces_list) pieces[fill[std::size_t(pc.seed)]++] = pc;
      std::vector<Piece>().swap(o.pieces_list);
    }
  }
  std::vector<char> dropped;
  std::vector<char> seed_dropped;
  if (params.seed_component_only) {
    ComponentCounts cc;
    dropped = seed_components(ctx, surface, pieces, seed_begin, face, cc);
    diag.split_cells = cc.split_seeds;
    diag.dropped_pieces = cc.dropped_pieces;
    seed_dropped.assign(seeds.size(), 0);
    for (std::size_t q = 0; q < pieces.size(); ++q)
      if (dropped[q]) seed_dropped[std::size_t(pieces[q].seed)] = 1;
  }
  auto piece_dropped = [&](int s, int f) {
    if (seed_dropped.empty() || !seed_dropped[std::size_t(s)]) return false;
    const auto b = pieces.begin() + long(seed_begin[std::size_t(s)]), e = pieces.begin() + long(seed_begin[std::size_t(s) + 1]);
    const auto it = std::lower_bound(b, e, make_piece(s, f, 0));
    return it != e && it->face() == f && dropped[std::size_t(it - pieces.begin())];
  };
  for (ChunkOut& o : outs) {
    if (!seed_dropped.empty()) {
      std::size_t w = 0;
      for (const DualTri& t : o.tris)
        if (!piece_dropped(t.t[0], t.face) && !piece_dropped(t.t[1], t.face) && !piece_dropped(t.t[2], t.face))
          o.tris[w++] = t;
      diag.dual_dropped += o.tris.size() - w;
      o.tris.resize(w);
      if (params.keep_cells) {
        w = 0;
        for (std::size_t r = 0; r < o.cells.size(); ++r) {
          if (piece_dropped(o.cells[r].seed, o.cells[r].surface_face)) continue;
          if (w != r) o.cells[w] = std::move(o.cells[r]);  // never self-move: it would empty the polygon
          ++w;
        }
        o.cells.resize(w);
      }
    }
    diag.cell_pieces += o.pieces;
    diag.degenerate_faces += o.degenerate;
    diag.uncovered_faces += o.uncovered;
    diag.neighbour_refetches += o.stats.refetches;
    diag.exact_fallbacks += o.stats.predicates.exact;
    diag.perturbed_ties += o.stats.predicates.ties;
    tris.insert(tris.end(), o.tris.begin(), o.tris.end());
    if (params.keep_cells)
      for (auto& cell : o.cells) result.cells.push_back(std::move(cell));
    o = ChunkOut{};
  }
  diag.dual_raw = tris.size();
  // Canonical order (smallest index first already; then by the vertex set) so that the repair
  // sees the same input whatever the thread count; the same three seeds met twice count once.
  auto set_key = [](const Triangle& t) {
    return std::array<int, 3>{t[0], std::min(t[1], t[2]), std::max(t[1], t[2])};
  };
  std::sort(tris.begin(), tris.end(), [&](const DualTri& a, const DualTri& b) {
    const auto ka = set_key(a.t), kb = set_key(b.t);
    if (ka != kb) return ka < kb;
    return a.face < b.face;
  });
  std::vector<Triangle> pillows;
  {
    std::size_t w = 0;
    for (std::size_t r = 0; r < tris.size(); ++r) {
      if (w > 0 && set_key(tris[w - 1].t) == set_key(tris[r].t)) {
        // Same three seeds met with opposite orientations: the two ends of a cell folded over a
        // sharp edge with only two neighbours (see insert_pinched_seeds).
        if (tris[w - 1].t[1] != tris[r].t[1] && (pillows.empty() || pillows.back() != tris[w - 1].t))
          pillows.push_back(tris[w - 1].t);
        continue;
      }
      tris[w++] = tris[r];
    }
    diag.dual_duplicates = tris.size() - w;
    tris.resize(w);
  }
  result.rdt.reserve(tris.size());
  result.rdt_witness.reserve(tris.size());
  result.rdt_face.reserve(tris.size());
  for (const DualTri& t : tris) {
    result.rdt.push_back(t.t);
    result.rdt_witness.push_back(t.witness);
    result.rdt_face.push_back(t.face);
  }
  std::vector<DualTri>().swap(tris);
  if (params.keep_cells)
    std::sort(result.cells.begin(), result.cells.end(), [](const RestrictedCell& a, const RestrictedCell& b) {
      return a.seed != b.seed ? a.seed < b.seed : a.surface_face < b.surface_face;
    });
  for (std::size_t i = 0; i < seeds.size(); ++i)
    if (!has_cell[i].load(std::memory_order_relaxed)) result.hidden_seeds.push_back(int(i));
  std::vector<Piece>().swap(pieces);
  diag.seconds_cells = seconds_since(t0);

  t0 = Clock::now();
  result.dual.vertices = seeds;
  result.dual.faces = result.rdt;
  if (params.repair && !pillows.empty()) diag.pinched_seeds_inserted = insert_pinched_seeds(result.dual.faces, pillows);
  if (params.repair) {
    RepairCounts rc;
    rpd_detail::repair_dual(ctx, result.dual.faces, positions,
                            {params.max_hole_edges, params.min_component_faces, params.regrow_rings,
                             params.max_large_hole_edges, params.close_crossing_holes},
                            rc);
    diag.nonmanifold_removed = rc.nonmanifold_removed;
    diag.nonmanifold_vertex_removed = rc.nonmanifold_vertex_removed;
    diag.holes_filled = rc.holes_filled;
    diag.hole_triangles_added = rc.hole_triangles_added;
    diag.holes_left = rc.holes_left;
    diag.holes_too_large = rc.holes_too_large;
    diag.small_component_faces_removed = rc.small_component_faces_removed;
    diag.holes_regrown = rc.holes_regrown;
    diag.hole_faces_removed = rc.hole_faces_removed;
    diag.holes_filled_large = rc.holes_filled_large;
    diag.holes_closed_crossing = rc.holes_closed_crossing;
    diag.holes_regrown_crossing = rc.holes_regrown_crossing;
    diag.holes_untraced = rc.holes_untraced;
    result.crossing_fill = std::move(rc.crossing_fill);
    diag.orientation_flips = rc.orientation_flips;
  }
  std::vector<char> used(seeds.size(), 0);
  for (const Triangle& t : result.dual.faces)
    for (int v : t) used[std::size_t(v)] = 1;
  if (params.repair && !result.dual.faces.empty()) {
    std::vector<int> isolated;
    for (std::size_t i = 0; i < seeds.size(); ++i)
      // Without weights a cell is empty only when another seed projects to the same surface point
      // (near a convex corner of the surface whole groups of seeds project to one mesh vertex);
      // its seed is still an input point, so it is inserted too. With weights it is truly hidden.
      if (!used[i] && (weights.empty() || has_cell[i].load(std::memory_order_relaxed))) isolated.push_back(int(i));
    if (!isolated.empty()) {
      diag.isolated_inserted = insert_isolated_seeds(result.dual.faces, positions, tree, isolated);
      for (const Triangle& t : result.dual.faces)
        for (int v : t) used[std::size_t(v)] = 1;
    }
  }
  diag.isolated_seeds = std::size_t(std::count(used.begin(), used.end(), 0));
  diag.seconds_repair = seconds_since(t0);
  result.seed_on_surface = std::move(positions);
  ctx.report("rpd: done", 1.0);
  return result;
}

}  // namespace primrecon
