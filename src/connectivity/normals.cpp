// SPDX-License-Identifier: GPL-3.0-or-later
#include "connectivity/normals.hpp"

#include "connectivity/edge_planes.hpp"
#include "connectivity/noise_scale.hpp"
#include "connectivity/normals_detail.hpp"
#include "connectivity/sheet_edges.hpp"
#include "connectivity/sign_rules.hpp"
#include "connectivity/wedge.hpp"

#include "connectivity/visibility.hpp"

#include "core/errors.hpp"
#include "core/parallel.hpp"
#include "spatial/kdtree.hpp"

#include <Eigen/Eigenvalues>
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <deque>
#include <numbers>
#include <queue>
#include <tuple>

namespace primrecon {

using namespace normals_detail;

void NormalParams::visit(ParamVisitor& v) {
  v.field("k", k, "PCA neighbourhood size: the point and its k nearest neighbours (default 48)");
  v.field("noise_ratio", noise_ratio,
          "noise over the reach of the k-th neighbour, sigma/R, above which k grows as (sigma/R)^2 up to max_k "
          "(default 0.28; 0 = off)");
  v.field("max_k", max_k, "largest PCA neighbourhood the noise-adaptive k grows to (default 96)");
  v.field("noise_clipped", noise_clipped,
          "measure sigma for the noise-adaptive k with clipped plane fits (points within 2.5 sigma of the plane), "
          "so that thin walls and creases do not inflate it (default false)");
  v.field("noise_sheets", noise_sheets,
          "use the clipped fits' sigma for the noise-adaptive k where the plain fits' sigma exceeds it more than "
          "this many times (a second sheet in the fits, e.g. a thin wall; default 1.5; 0 = off)");
  v.field("offset_tolerance", offset_tolerance,
          "PCA refit tolerance in multiples of the noise level σ: neighbours farther than this from the plane "
          "stop pulling it (default 12)");
  v.field("thin_tolerance", thin_tolerance,
          "tight PCA refit width in multiples of σ, used where it keeps thin_gain times the support of the "
          "wide fit at that width (thin walls under noise; default 3; 0 = off)");
  v.field("thin_gain", thin_gain, "support ratio that selects the tight refit (default 1.1)");
  v.field("wedge_angle", wedge_angle,
          "acute-edge rule: where a point's neighbourhood splits into two half-planes meeting at less than this "
          "angle (degrees), the point takes its most likely face's normal (default 0 = off)");
  v.field("wedge_hedge", wedge_hedge,
          "acute-edge rule: where the less likely face's posterior exceeds this, the point takes the blend of "
          "both faces' normals (default 0 = never; at most 0.5)");
  v.field("edge_angle", edge_angle,
          "own-face planes at acute edges: where the two best supported planes of a point's wider neighbourhood "
          "form an edge whose normals are more than this many degrees apart, the point takes the line of its "
          "likelier face (default 0 = off)");
  v.field("edge_hedge", edge_hedge,
          "own-face planes at acute edges: where the less likely face's posterior exceeds this, the point takes "
          "the blend of both faces' normals (default 0 = never; at most 0.5)");
  v.field("radius", radius, "PCA neighbourhood radius in multiples of the average spacing δ; 0 = use k (default 0)");
  v.field("orientation", orientation,
          "orientation method: mst (spanning tree over mirrored-normal confidence, default), bfs (paper), "
          "hoppe (spanning tree over 1-|ni.nj|), none");
  v.field("visibility", visibility,
          "seed the orientation with every point whose outward side an occupancy grid of the points tells "
          "(flood fill of the exterior; default true)");
  v.field("orient_k", orient_k, "neighbours per point in the orientation graph (default 12)");
  v.field("sheet_elevation", sheet_elevation,
          "drop orientation-graph edges across a thin wall: normal lines within 30 degrees and each end off the "
          "other's tangent plane by at least this share of their distance (default 0.7; 0 = keep all)");
  v.field("sheet_offset", sheet_offset,
          "least offset of such an edge's ends from each other's tangent plane, in multiples of the noise level "
          "(default 4)");
  v.field("consistency_passes", consistency_passes,
          "consistency passes after the orientation: a point flips when the sum of n_i.n_j over its PCA "
          "neighbourhood is negative (default 3; 0 = off)");
  v.field("slab_share", slab_share,
          "two-sheet rule of the consistency passes: where agreeing and opposed neighbours each carry at least "
          "this share of the weight and lie on their normals' side, a point takes the sign of its side of the "
          "mid-plane (default 0.25; 0 = off)");
  v.field("wall_reach", wall_reach,
          "neighbourhood across thin walls, in multiples of the distance to the k-th neighbour: a point whose "
          "neighbours along its normal form two parallel sheets with opposed signs takes its own sheet's sign "
          "(default 2; 0 = off)");
  v.field("wall_separation", wall_separation,
          "least distance between the two sheets' mean offsets for the wall rule, in multiples of the noise "
          "level (default 2)");
}

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void check_points(const std::vector<Vec3>& points) {
  if (points.size() < 3)
    throw InputError(fmt::format("normal estimation needs at least 3 points, got {}", points.size()));
  for (std::size_t i = 0; i < points.size(); ++i)
    if (!points[i].allFinite())
      throw InputError(fmt::format("point {} has NaN or infinite coordinates", i));
}

void check_params(const NormalParams& p) {
  if (p.k < 3) throw UsageError(fmt::format("normals: k must be at least 3 (got {})", p.k));
  if (!(p.offset_tolerance > 0))
    throw UsageError(fmt::format("normals: offset_tolerance must be > 0 (got {})", p.offset_tolerance));
  if (p.noise_ratio < 0) throw UsageError(fmt::format("normals: noise_ratio must be >= 0 (got {})", p.noise_ratio));
  if (!(p.noise_sheets == 0 || p.noise_sheets >= 1))
    throw UsageError(fmt::format("normals: noise_sheets must be 0 (off) or at least 1 (got {})", p.noise_sheets));
  if (p.max_k < 3) throw UsageError(fmt::format("normals: max_k must be at least 3 (got {})", p.max_k));
  if (p.radius < 0) throw UsageError(fmt::format("normals: radius must be >= 0 (got {})", p.radius));
  if (p.orient_k < 1) throw UsageError(fmt::format("normals: orient_k must be at least 1 (got {})", p.orient_k));
  if (!(p.sheet_elevation >= 0 && p.sheet_elevation <= 1))
    throw UsageError(fmt::format("normals: sheet_elevation must be in [0, 1] (got {})", p.sheet_elevation));
  if (!(p.sheet_offset >= 0))
    throw UsageError(fmt::format("normals: sheet_offset must be >= 0 (got {})", p.sheet_offset));
  if (!(p.slab_share >= 0 && p.slab_share <= 0.5))
    throw UsageError(fmt::format("normals: slab_share must be in [0, 0.5] (got {})", p.slab_share));
  if (p.thin_tolerance < 0)
    throw UsageError(fmt::format("normals: thin_tolerance must be >= 0 (got {})", p.thin_tolerance));
  if (!(p.thin_gain >= 1))
    throw UsageError(fmt::format("normals: thin_gain must be >= 1 (got {})", p.thin_gain));
  if (!(p.wedge_angle >= 0 && p.wedge_angle < 180))
    throw UsageError(fmt::format("normals: wedge_angle must be in [0, 180) degrees (got {})", p.wedge_angle));
  if (!(p.edge_hedge >= 0 && p.edge_hedge <= 0.5))
    throw UsageError(fmt::format("normals: edge_hedge must be in [0, 0.5] (got {})", p.edge_hedge));
  if (!(p.edge_angle == 0 || (p.edge_angle >= 90 && p.edge_angle < 180)))
    throw UsageError(fmt::format("normals: edge_angle must be 0 (off) or in [90, 180) degrees (got {})", p.edge_angle));
  if (!(p.wedge_hedge >= 0 && p.wedge_hedge <= 0.5))
    throw UsageError(fmt::format("normals: wedge_hedge must be in [0, 0.5] (got {})", p.wedge_hedge));
  if (p.wall_reach < 0) throw UsageError(fmt::format("normals: wall_reach must be >= 0 (got {})", p.wall_reach));
  if (p.wall_separation < 0)
    throw UsageError(fmt::format("normals: wall_separation must be >= 0 (got {})", p.wall_separation));
  if (p.consistency_passes < 0)
    throw UsageError(fmt::format("normals: consistency_passes must be >= 0 (got {})", p.consistency_passes));
  if (p.orientation != "mst" && p.orientation != "bfs" && p.orientation != "hoppe" && p.orientation != "none")
    throw UsageError(fmt::format("normals: unknown orientation '{}' (use mst, bfs, hoppe or none)", p.orientation));
}

// `pca_table`, when given, is the PCA's kNN table of the same points (self included, sorted by
// distance, k > this k): its first k other points are the k nearest, so no second tree or search.
Graph symmetric_knn_graph(Context& ctx, const std::vector<Vec3>& points, int k, const KnnTable* pca_table) {
  k = std::min<int>(k, int(points.size()) - 1);
  KnnTable t;
  const std::size_t n = points.size();
  if (pca_table && pca_table->k > k && pca_table->index.size() == n * std::size_t(pca_table->k)) {
    t.k = k;
    t.index.assign(n * std::size_t(k), -1);
    parallel_for(ctx, n, [&](std::size_t i) {
      const int* row = pca_table->row(i);
      std::size_t out = i * std::size_t(k);
      const std::size_t end = out + std::size_t(k);
      for (int c = 0; c < pca_table->k && out < end; ++c)
        if (row[c] >= 0 && std::size_t(row[c]) != i) t.index[out++] = row[c];
    }, 1024);
  } else {
    KdTree tree(points);
    t = tree.knn_self(ctx, k);
  }
  std::vector<std::size_t> deg(n, 0);
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < k; ++c) {
      const int j = t.row(i)[c];
      if (j < 0 || std::size_t(j) == i) continue;
      ++deg[i], ++deg[std::size_t(j)];
    }
  Graph g;
  g.start.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) g.start[i + 1] = g.start[i] + deg[i];
  g.adj.resize(g.start[n]);
  std::vector<std::size_t> fill(g.start.begin(), g.start.end() - 1);
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < k; ++c) {
      const int j = t.row(i)[c];
      if (j < 0 || std::size_t(j) == i) continue;
      g.adj[fill[i]++] = j;
      g.adj[fill[std::size_t(j)]++] = int(i);
    }
  // Sort and deduplicate each row (mutual neighbours appear twice), then compact.
  std::vector<std::size_t> new_end(n);
  parallel_for(ctx, n, [&](std::size_t i) {
    auto b = g.adj.begin() + long(g.start[i]), e = g.adj.begin() + long(g.start[i + 1]);
    std::sort(b, e);
    new_end[i] = std::size_t(std::unique(b, e) - g.adj.begin());
  });
  std::size_t out = 0;
  std::vector<std::size_t> start(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    start[i] = out;
    for (std::size_t a = g.start[i]; a < new_end[i]; ++a) g.adj[out++] = g.adj[a];
  }
  start[n] = out;
  g.adj.resize(out);
  g.start = std::move(start);
  return g;
}

// Agreement of n_j with n_i carried across the edge i->j: n_i mirrored through the edge's
// perpendicular bisector plane. For two points of a circle (a smooth bend, a sharp edge seen
// from symmetric points, or the two sheets of a thin plate) the mirrored normal equals n_j, so
// the sign of this product decides the relative orientation and its magnitude the confidence.
// For tangent edges it reduces to n_i·n_j (Hoppe's rule). Symmetric in i and j.
// Under noise the edge direction itself is noisy; the mirror term is damped by how far the
// edge leaves the tangent planes compared with the noise level `noise` (same length unit).
double mirrored_agreement(const Vec3& pi, const Vec3& ni, const Vec3& pj, const Vec3& nj, double noise) {
  const Vec3 d = pj - pi;
  const double len2 = d.squaredNorm();
  if (len2 <= 0) return ni.dot(nj);
  const double off2 = 0.5 * (std::pow(ni.dot(d), 2) + std::pow(nj.dot(d), 2));
  const double damp = off2 > 0 ? off2 / (off2 + noise * noise) : 0.0;
  return ni.dot(nj) - 2.0 * damp * ni.dot(d) * nj.dot(d) / len2;
}

// Seed of a component: among its extreme points along ±x, ±y, ±z, the one whose normal is the
// most aligned with that axis; outward there means pointing along the axis.
std::size_t choose_seed(const std::vector<Vec3>& points, std::vector<Vec3>& normals, const std::vector<int>& members) {
  std::array<std::size_t, 6> ext;
  ext.fill(std::size_t(members[0]));
  for (int m : members) {
    const auto i = std::size_t(m);
    for (int a = 0; a < 3; ++a) {
      if (points[i][a] > points[ext[std::size_t(2 * a)]][a]) ext[std::size_t(2 * a)] = i;
      if (points[i][a] < points[ext[std::size_t(2 * a + 1)]][a]) ext[std::size_t(2 * a + 1)] = i;
    }
  }
  std::size_t best = ext[0];
  double best_align = -1, best_sign = 1;
  for (int d = 0; d < 6; ++d) {
    const std::size_t i = ext[std::size_t(d)];
    const double sign = d % 2 == 0 ? 1.0 : -1.0;
    const double align = std::abs(normals[i][d / 2]);
    if (align > best_align) best_align = align, best = i, best_sign = sign * (normals[i][d / 2] < 0 ? -1 : 1);
  }
  if (best_sign < 0) normals[best] = -normals[best];
  return best;
}

std::vector<std::vector<int>> components(const Graph& g) {
  const std::size_t n = g.start.size() - 1;
  std::vector<int> comp(n, -1);
  std::vector<std::vector<int>> out;
  std::vector<int> stack;
  for (std::size_t s = 0; s < n; ++s) {
    if (comp[s] >= 0) continue;
    const int id = int(out.size());
    out.emplace_back();
    comp[s] = id;
    stack.assign(1, int(s));
    while (!stack.empty()) {
      const int i = stack.back();
      stack.pop_back();
      out.back().push_back(i);
      for (std::size_t a = g.start[std::size_t(i)]; a < g.start[std::size_t(i) + 1]; ++a) {
        const int j = g.adj[a];
        if (comp[std::size_t(j)] < 0) comp[std::size_t(j)] = id, stack.push_back(j);
      }
    }
  }
  return out;
}

enum class Method { mst, hoppe, bfs };

double edge_agreement(const std::vector<Vec3>& points, const std::vector<Vec3>& normals, std::size_t i, std::size_t j,
                      Method method, double noise) {
  return method == Method::mst ? mirrored_agreement(points[i], normals[i], points[j], normals[j], noise)
                               : normals[i].dot(normals[j]);
}

// Vote weight of one neighbour: its agreement times its confidence |agreement| (the paper's plain
// sum for bfs).
double vote_weight(double s, Method method) { return method == Method::bfs ? s : s * std::abs(s); }

// Orients the component of `seeds` (already oriented, not yet marked visited; points visited
// before the call stay as they are). Decisions use only already visited neighbours (the paper's
// "visited points weigh more", taken to the limit).
void propagate(const std::vector<Vec3>& points, std::vector<Vec3>& normals, const Graph& g,
               const std::vector<std::size_t>& seeds, Method method, double noise, std::vector<char>& visited,
               NormalsDiagnostics& diag, ProgressScope& progress) {
  auto agreement = [&](std::size_t i, std::size_t j) { return edge_agreement(points, normals, i, j, method, noise); };
  // Sign vote of the visited neighbours of j, each weighted by its confidence |a|.
  auto settle = [&](std::size_t j, double tree_agreement) {
    double vote = 0;
    for (std::size_t a = g.start[j]; a < g.start[j + 1]; ++a) {
      const auto i = std::size_t(g.adj[a]);
      if (!visited[i]) continue;
      vote += vote_weight(agreement(i, j), method);
    }
    if (std::abs(tree_agreement) < 0.5) ++diag.low_confidence;
    if (vote < 0) {
      normals[j] = -normals[j];
      ++diag.flipped;
    }
    visited[j] = 1;
    progress.advance();
  };
  for (std::size_t seed : seeds) visited[seed] = 1, progress.advance();
  if (method == Method::bfs) {
    std::deque<std::size_t> queue(seeds.begin(), seeds.end());
    while (!queue.empty()) {
      const std::size_t i = queue.front();
      queue.pop_front();
      for (std::size_t a = g.start[i]; a < g.start[i + 1]; ++a) {
        const auto j = std::size_t(g.adj[a]);
        if (visited[j]) continue;
        settle(j, agreement(i, j));
        queue.push_back(j);
      }
    }
    return;
  }
  // Prim's algorithm: always settle next the unvisited point with the most confident edge to
  // the visited set. Ties break by index so the order is deterministic.
  using Item = std::tuple<double, int, int>;  // (1 - |agreement|, point, parent)
  std::priority_queue<Item, std::vector<Item>, std::greater<>> heap;
  auto push_neighbours = [&](std::size_t i) {
    for (std::size_t a = g.start[i]; a < g.start[i + 1]; ++a) {
      const auto j = std::size_t(g.adj[a]);
      if (!visited[j]) heap.emplace(1.0 - std::abs(agreement(i, j)), int(j), int(i));
    }
  };
  for (std::size_t seed : seeds) push_neighbours(seed);
  while (!heap.empty()) {
    const auto [w, j, parent] = heap.top();
    heap.pop();
    if (visited[std::size_t(j)]) continue;
    settle(std::size_t(j), 1.0 - w);
    push_neighbours(std::size_t(j));
  }
}

// `wedge_sigma`: the noise σ for the acute-edge rule (0 = measure it here when the rule is on).
std::vector<Vec3> pca_normals_impl(Context& ctx, const std::vector<Vec3>& points, const KdTree& tree,
                                   const NormalParams& params, double spacing, std::vector<double>* planarity,
                                   KnnTable* table_out, double wedge_sigma = 0, NormalsDiagnostics* diag = nullptr,
                                   double noise_sigma = 0) {
  check_params(params);
  check_points(points);
  const std::size_t n = points.size();
  std::vector<Vec3> normals(n);
  if (planarity) planarity->assign(n, 0.0);
  ProgressScope progress(ctx, "normals: PCA", n);
  if (params.radius > 0) {
    if (!(spacing > 0)) throw InternalError("pca_normals: radius neighbourhoods need the average spacing");
    const double r = params.radius * spacing;
    parallel_for(ctx, n, [&](std::size_t i) {
      thread_local std::vector<int> idx;
      tree.radius(points[i], r, idx);
      if (idx.size() < 3) {  // too sparse here: fall back to the k nearest
        thread_local std::vector<double> d;
        tree.knn(points[i], params.k + 1, idx, d);
      }
      const PlaneFit f = fit_plane(points, idx.data(), idx.size());
      normals[i] = f.normal;
      if (planarity) (*planarity)[i] = f.planarity;
      progress.advance();
    });
    progress.done();
    return normals;
  }
  // Two candidate planes, each refined by weighting the k nearest points by their offset from
  // it (tolerance h): one from the few nearest points, one from all k; the one that keeps the
  // larger total weight wins. Points of another sheet (thin walls) or another face (sharp edges)
  // then stop pulling the plane; under noise (h = 5 sigma) the k-point fit wins and the result
  // stays an ordinary PCA of the k nearest.
  // k neighbours besides the point itself (CGAL's convention, so that the benchmark's k = 48
  // compares equal neighbourhoods).
  const int k = std::min<int>(params.k + 1, int(n));
  const int k0 = std::min(k, 10);
  KnnTable table = tree.knn_all(ctx, points, k);
  const KnnTable& t = table;
  std::vector<double> res(n);
  parallel_for(ctx, n, [&](std::size_t i) { res[i] = fit_plane(points, t.row(i), std::size_t(k0)).residual; });
  std::nth_element(res.begin(), res.begin() + long(n / 2), res.end());
  const double sigma = res[n / 2] * std::sqrt(double(k0) / double(std::max(k0 - 3, 1)));
  // The 10-point σ above saturates near 0.43δ under strong noise; the wedge likelihood needs the
  // real one (the clipped 160-point fits, which a crease does not inflate).
  WedgeParams wedge;
  if (params.wedge_angle > 0) {
    wedge.sigma = wedge_sigma > 0 ? wedge_sigma : noise_scale(ctx, tree, points, params.k, 0.0, params.k, true).sigma;
    wedge.max_cos = std::cos(params.wedge_angle * std::numbers::pi / 180);
    wedge.hedge = params.wedge_hedge;
  }
  std::vector<std::int8_t> wedge_state(params.wedge_angle > 0 ? n : 0, 0);
  const bool edges = params.edge_angle > 0;
  std::vector<Vec3> centres(edges ? n : 0);
  parallel_for(ctx, n, [&](std::size_t i) {
    const int* row = t.row(i);
    const double reach = std::sqrt(t.row_sq_distance(i)[k - 1]);
    const double h = std::max(params.offset_tolerance * sigma, 0.1 * (std::isfinite(reach) ? reach : 0.0));
    // Fit from the `start` nearest, refit twice with offset weights of width hw; support = total
    // weight at width hs of the final plane.
    auto refine = [&](int start, double hw, double hs, double& support) {
      PlaneFit f = fit_plane(points, row, std::size_t(start));
      for (int iter = 0; iter < 2 && hw > 0; ++iter) {
        const Vec3 nn = f.normal, c = f.centre;
        auto weight = [&](std::size_t j) {
          const double off = nn.dot(points[std::size_t(row[j])] - c) / hw;
          return std::exp(-off * off);
        };
        f = fit_plane(points, row, std::size_t(k), weight);
      }
      support = 0;
      if (hs > 0)
        for (int j = 0; j < k; ++j)
          if (row[j] >= 0) {
            const double off = f.normal.dot(points[std::size_t(row[j])] - f.centre) / hs;
            support += std::exp(-off * off);
          }
      return f;
    };
    PlaneFit best;
    double best_support = -1;
    for (int start : {k, k0}) {
      PlaneFit f = fit_plane(points, row, std::size_t(start));
      double support = 0;
      for (int iter = 0; iter < 2 && h > 0; ++iter) {
        const Vec3 nn = f.normal, c = f.centre;
        support = 0;
        auto weight = [&](std::size_t j) {
          const double off = nn.dot(points[std::size_t(row[j])] - c) / h;
          return std::exp(-off * off);
        };
        for (int j = 0; j < k; ++j)
          if (row[j] >= 0) support += weight(std::size_t(j));
        f = fit_plane(points, row, std::size_t(k), weight);
      }
      if (support > best_support + 1e-9) best_support = support, best = f;
      if (start == k0) break;
    }
    if (params.thin_tolerance > 0 && sigma > 0) {
      // A second sheet or face inside the neighbourhood (a thin wall under noise) leaves the wide
      // plane with little support at a tight width; a plane refit at that width from the few
      // nearest points then keeps its own sheet.
      const double ht = std::max(params.thin_tolerance * sigma, 0.1 * (std::isfinite(reach) ? reach : 0.0));
      if (ht < h) {
        double wide = 0, tight = 0;
        const PlaneFit f = refine(k0, ht, ht, tight);
        for (int j = 0; j < k; ++j)
          if (row[j] >= 0) {
            const double off = best.normal.dot(points[std::size_t(row[j])] - best.centre) / ht;
            wide += std::exp(-off * off);
          }
        if (tight > params.thin_gain * wide) best = f;
      }
    }
    normals[i] = best.normal;
    if (edges) centres[i] = best.centre;
    if (wedge.sigma > 0) {
      // A ball three times the PCA's: at 0.5% noise the PCA's 48 nearest reach about 3σ, too little
      // to see two faces apart (with them the rule fired on 1,802 freeform points and fixed none).
      thread_local std::vector<int> widx;
      thread_local std::vector<double> wd2;
      tree.knn(points[i], std::min<int>(3 * k, int(n)), widx, wd2);
      const WedgeNormal w = wedge_normal(points, widx.data(), widx.size(), std::size_t(k0), wedge);
      if (w.found) normals[i] = w.normal, wedge_state[i] = w.blended ? 2 : 1;
    }
    if (planarity) (*planarity)[i] = best.planarity;
    progress.advance();
  });
  progress.done();
  if (edges) {
    EdgePlaneParams ep;
    ep.min_angle = params.edge_angle;
    ep.sigma = noise_sigma > 0 ? noise_sigma : sigma;
    ep.hedge = params.edge_hedge;
    const EdgePlaneResult er = acute_edge_planes(ctx, points, tree, normals, centres, t, ep);
    if (diag) diag->edge_flagged = er.flagged, diag->edge_points = er.changed, diag->edge_blended = er.blended,
      diag->edge_refit = er.refit, diag->edge_ball = er.mean_ball;
  }
  if (diag)
    for (const std::int8_t w : wedge_state) diag->wedge_points += w > 0, diag->wedge_blended += w == 2;
  if (table_out) *table_out = std::move(table);
  return normals;
}

// `tree` (of `points`) and `pca_table` come together from estimate_normals, or are both null.
void orient_impl(Context& ctx, const std::vector<Vec3>& points, std::vector<Vec3>& normals,
                 const NormalParams& params, NormalsDiagnostics* diag_out, const KnnTable* pca_table,
                 const KdTree* tree) {
  check_params(params);
  check_points(points);
  if (normals.size() != points.size())
    throw InternalError(fmt::format("orient_normals: {} normals for {} points", normals.size(), points.size()));
  NormalsDiagnostics local;
  NormalsDiagnostics& diag = diag_out ? *diag_out : local;
  diag.flipped = diag.low_confidence = diag.components = diag.visibility_seeds = 0;
  if (params.orientation == "none") return;
  const auto t0 = std::chrono::steady_clock::now();
  const Method method = params.orientation == "bfs" ? Method::bfs
                        : params.orientation == "hoppe" ? Method::hoppe
                                                        : Method::mst;
  Graph g = symmetric_knn_graph(ctx, points, params.orient_k, pca_table);
  // The mirrored rule needs edge directions that noise does not dominate: use the centroids of
  // the graph neighbourhoods, whose offset across the surface is about sigma / sqrt(degree).
  std::vector<Vec3> centres(points.size());
  double noise = 0;
  auto measure = [&] {
    parallel_for(ctx, points.size(), [&](std::size_t i) {
      Vec3 c = points[i];
      for (std::size_t a = g.start[i]; a < g.start[i + 1]; ++a) c += points[std::size_t(g.adj[a])];
      centres[i] = c / double(g.degree(i) + 1);
    });
    // Noise level: median over the points of the rms offset of their neighbours from their
    // tangent plane (flat regions dominate the median), scaled to the centroids' noise.
    std::vector<double> offset(points.size());
    parallel_for(ctx, points.size(), [&](std::size_t i) {
      // Median, not mean: neighbours on another sheet (thin parts) must not count as noise.
      thread_local std::vector<double> off;
      off.clear();
      for (std::size_t a = g.start[i]; a < g.start[i + 1]; ++a)
        off.push_back(std::abs(normals[i].dot(points[std::size_t(g.adj[a])] - centres[i])));
      if (off.empty()) return void(offset[i] = 0);
      std::nth_element(off.begin(), off.begin() + long(off.size() / 2), off.end());
      offset[i] = 1.4826 * off[off.size() / 2];  // median absolute offset -> standard deviation
    });
    std::nth_element(offset.begin(), offset.begin() + long(offset.size() / 2), offset.end());
    const double mean_degree = double(g.adj.size()) / double(points.size());
    noise = 3.0 * offset[offset.size() / 2] / std::sqrt(mean_degree + 1);
    diag.noise = offset[offset.size() / 2];
  };
  measure();
  diag.sheet_edges = 0;
  if (params.sheet_elevation > 0) {
    // Unchanged graph (and output) where no edge crosses a wall.
    g = drop_cross_sheet_edges(ctx, points, normals, g, params.sheet_elevation, params.sheet_offset * diag.noise,
                               &diag.sheet_edges);
    if (diag.sheet_edges > 0) measure();
  }
  const auto comps = components(g);
  diag.components = comps.size();
  std::vector<char> visited(points.size(), 0);
  ProgressScope progress(ctx, "normals: orientation", points.size());
  // Seeds: every point whose outward side the occupancy grid tells (it needs no sign), so that
  // the traversal never has to carry a sign across an acute edge or a thin wall where those
  // are known; components without any such point start from their extreme point.
  std::vector<std::int8_t> vote(points.size(), 0);
  if (params.visibility) {
    // δ from the PCA's kNN table when there is one (its rows are sorted by distance, self first).
    double spacing = 0;
    if (pca_table && pca_table->k > 6 && pca_table->index.size() == points.size() * std::size_t(pca_table->k)) {
      for (std::size_t i = 0; i < points.size(); ++i) {
        const double* d2 = pca_table->row_sq_distance(i);
        double s = 0;
        for (int c = 1; c <= 6; ++c) s += std::isfinite(d2[c]) ? std::sqrt(d2[c]) : 0.0;
        spacing += s / 6;
      }
      spacing /= double(points.size());
    } else {
      spacing = average_spacing(ctx, points);
    }
    vote = visibility_votes(ctx, points, normals, spacing, diag.noise).vote;
  }
  for (const auto& members : comps) {
    std::vector<std::size_t> seeds;
    for (int m : members)
      if (vote[std::size_t(m)] != 0) {
        if (vote[std::size_t(m)] < 0) normals[std::size_t(m)] = -normals[std::size_t(m)], ++diag.flipped;
        seeds.push_back(std::size_t(m));
      }
    diag.visibility_seeds += seeds.size();
    if (seeds.empty()) seeds.push_back(choose_seed(points, normals, members));
    propagate(centres, normals, g, seeds, method, noise, visited, diag, progress);
  }
  const WallGroups wall =
      pca_table && tree ? wall_groups(ctx, points, normals, *pca_table, *tree, diag.noise,
                                      params.consistency_passes > 0 ? params.wall_reach : 0.0, params.wall_separation)
                        : WallGroups{};
  diag.wall_points = wall.rows;
  diag.relaxed = consistency_passes(ctx, points, normals, g, pca_table, diag.noise, params.offset_tolerance,
                                    params.consistency_passes, params.slab_share, vote, wall);
  progress.done();
  diag.orient_seconds = seconds_since(t0);
}

}  // namespace

std::vector<Vec3> pca_normals(Context& ctx, const std::vector<Vec3>& points, const NormalParams& params,
                              double spacing, std::vector<double>* planarity) {
  return pca_normals_impl(ctx, points, KdTree(points), params, spacing, planarity, nullptr);
}

void orient_normals(Context& ctx, const std::vector<Vec3>& points, std::vector<Vec3>& normals,
                    const NormalParams& params, NormalsDiagnostics* diag_out) {
  orient_impl(ctx, points, normals, params, diag_out, nullptr, nullptr);
}

NormalsResult estimate_normals(Context& ctx, const std::vector<Vec3>& points, const NormalParams& params) {
  check_params(params);
  check_points(points);
  NormalsResult r;
  r.diagnostics.points = points.size();
  const auto t0 = std::chrono::steady_clock::now();
  if (params.radius > 0) r.diagnostics.spacing = average_spacing(ctx, points);
  const KdTree tree(points);  // one tree for the noise scale, the PCA and the wall rule
  NormalParams used = params;
  if (params.radius <= 0 && params.noise_ratio > 0) {
    const NoiseScale s = noise_scale(ctx, tree, points, params.k, params.noise_ratio, params.max_k, params.noise_clipped,
                                     params.noise_sheets);
    r.diagnostics.noise_sheet_ratio = s.sheet_ratio;
    used.k = s.k;
    r.diagnostics.noise_to_reach = s.reach > 0 ? s.sigma / s.reach : 0.0;
    r.diagnostics.noise_sigma = s.sigma;
  }
  r.diagnostics.k = used.k;
  KnnTable table;  // reused by the orientation graph (empty with radius neighbourhoods)
  const double wedge_sigma = params.noise_clipped ? r.diagnostics.noise_sigma : 0.0;
  r.normals = pca_normals_impl(ctx, points, tree, used, r.diagnostics.spacing, &r.planarity, &table, wedge_sigma,
                               &r.diagnostics, r.diagnostics.noise_sigma);
  r.diagnostics.pca_seconds = seconds_since(t0);
  orient_impl(ctx, points, r.normals, used, &r.diagnostics, &table, &tree);
  return r;
}

}  // namespace primrecon
