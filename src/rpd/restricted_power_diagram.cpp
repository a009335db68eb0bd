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

namespace primrecon {
namespace {

using namespace rpd_detail;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

void validate(const TriangleMesh& surface, const std::vector<Vec3>& seeds, const std::vector<double>& weights,
              const RpdParams& params) {
  if (surface.faces.empty()) throw InputError("restricted power diagram: the surface mesh has no faces");
  if (seeds.empty()) throw InputError("restricted power diagram: no seed points");
  if (!weights.empty() && weights.size() != seeds.size())
    throw InputError(fmt::format("restricted power diagram: {} weights for {} seeds (give one weight per seed, "
                                 "or none for a Voronoi diagram)", weights.size(), seeds.size()));
  if (seeds.size() >= std::size_t(1) << 31) throw InputError("restricted power diagram: too many seeds (max 2^31)");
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
  if (params.neighbours < 1)
    throw UsageError(fmt::format("rpd neighbours must be >= 1 (got {})", params.neighbours));
  if (!(params.sheet_angle > 0.0 && params.sheet_angle <= 180.0))
    throw UsageError(fmt::format("rpd sheet_angle must be in (0, 180] degrees (got {})", params.sheet_angle));
  if (params.max_hole_edges < 0)
    throw UsageError(fmt::format("rpd max_hole_edges must be >= 0 (got {})", params.max_hole_edges));
}

struct DualTri {
  Triangle t;  // t[0] is the smallest seed index
  int face;
  Vec3 witness;
};

struct ChunkOut {
  std::vector<DualTri> tris;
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
  if (params.project_seeds || sheets) {
    std::vector<double> dist;
    std::vector<int> face;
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
  for (ChunkOut& o : outs) {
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
  {
    std::size_t w = 0;
    for (std::size_t r = 0; r < tris.size(); ++r) {
      if (w > 0 && set_key(tris[w - 1].t) == set_key(tris[r].t)) continue;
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
  diag.seconds_cells = seconds_since(t0);

  t0 = Clock::now();
  result.dual.vertices = seeds;
  result.dual.faces = result.rdt;
  if (params.repair) {
    RepairCounts rc;
    rpd_detail::repair_dual(ctx, result.dual.faces, positions, params.max_hole_edges, rc);
    diag.nonmanifold_removed = rc.nonmanifold_removed;
    diag.nonmanifold_vertex_removed = rc.nonmanifold_vertex_removed;
    diag.holes_filled = rc.holes_filled;
    diag.hole_triangles_added = rc.hole_triangles_added;
    diag.holes_left = rc.holes_left;
    diag.orientation_flips = rc.orientation_flips;
  }
  std::vector<char> used(seeds.size(), 0);
  for (const Triangle& t : result.dual.faces)
    for (int v : t) used[std::size_t(v)] = 1;
  diag.isolated_seeds = std::size_t(std::count(used.begin(), used.end(), 0));
  diag.seconds_repair = seconds_since(t0);
  ctx.report("rpd: done", 1.0);
  return result;
}

}  // namespace primrecon
