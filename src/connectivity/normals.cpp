// SPDX-License-Identifier: GPL-3.0-or-later
#include "connectivity/normals.hpp"

#include "connectivity/noise_scale.hpp"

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
#include <queue>
#include <tuple>

namespace primrecon {

void NormalParams::visit(ParamVisitor& v) {
  v.field("k", k, "PCA neighbourhood size: the point and its k nearest neighbours (default 48)");
  v.field("noise_ratio", noise_ratio,
          "noise over the reach of the k-th neighbour, sigma/R, above which k grows as (sigma/R)^2 up to max_k "
          "(default 0.28; 0 = off)");
  v.field("max_k", max_k, "largest PCA neighbourhood the noise-adaptive k grows to (default 96)");
  v.field("offset_tolerance", offset_tolerance,
          "PCA refit tolerance in multiples of the noise level σ: neighbours farther than this from the plane "
          "stop pulling it (default 12)");
  v.field("thin_tolerance", thin_tolerance,
          "tight PCA refit width in multiples of σ, used where it keeps thin_gain times the support of the "
          "wide fit at that width (thin walls under noise; default 3; 0 = off)");
  v.field("thin_gain", thin_gain, "support ratio that selects the tight refit (default 1.1)");
  v.field("radius", radius, "PCA neighbourhood radius in multiples of the average spacing δ; 0 = use k (default 0)");
  v.field("orientation", orientation,
          "orientation method: mst (spanning tree over mirrored-normal confidence, default), bfs (paper), "
          "hoppe (spanning tree over 1-|ni.nj|), none");
  v.field("visibility", visibility,
          "seed the orientation with every point whose outward side an occupancy grid of the points tells "
          "(flood fill of the exterior; default true)");
  v.field("orient_k", orient_k, "neighbours per point in the orientation graph (default 12)");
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
  if (p.max_k < 3) throw UsageError(fmt::format("normals: max_k must be at least 3 (got {})", p.max_k));
  if (p.radius < 0) throw UsageError(fmt::format("normals: radius must be >= 0 (got {})", p.radius));
  if (p.orient_k < 1) throw UsageError(fmt::format("normals: orient_k must be at least 1 (got {})", p.orient_k));
  if (!(p.slab_share >= 0 && p.slab_share <= 0.5))
    throw UsageError(fmt::format("normals: slab_share must be in [0, 0.5] (got {})", p.slab_share));
  if (p.thin_tolerance < 0)
    throw UsageError(fmt::format("normals: thin_tolerance must be >= 0 (got {})", p.thin_tolerance));
  if (!(p.thin_gain >= 1))
    throw UsageError(fmt::format("normals: thin_gain must be >= 1 (got {})", p.thin_gain));
  if (p.wall_reach < 0) throw UsageError(fmt::format("normals: wall_reach must be >= 0 (got {})", p.wall_reach));
  if (p.wall_separation < 0)
    throw UsageError(fmt::format("normals: wall_separation must be >= 0 (got {})", p.wall_separation));
  if (p.consistency_passes < 0)
    throw UsageError(fmt::format("normals: consistency_passes must be >= 0 (got {})", p.consistency_passes));
  if (p.orientation != "mst" && p.orientation != "bfs" && p.orientation != "hoppe" && p.orientation != "none")
    throw UsageError(fmt::format("normals: unknown orientation '{}' (use mst, bfs, hoppe or none)", p.orientation));
}

// Plane of a (weighted) neighbourhood: smallest-eigenvalue eigenvector of the covariance.
struct PlaneFit {
  Vec3 normal = Vec3::UnitZ();
  Vec3 centre = Vec3::Zero();
  double residual = 0;   // rms offset from the plane (sqrt of the smallest eigenvalue / weight)
  double planarity = 1;  // λ_min / (λ0 + λ1 + λ2)
};

// weight(j) < 0 skips entry j. The sign is made deterministic (largest component positive) so
// that orientation "none" is reproducible.
template <class Weight>
PlaneFit fit_plane(const std::vector<Vec3>& pts, const int* idx, std::size_t n, const Weight& weight) {
  PlaneFit f;
  Vec3 mean = Vec3::Zero();
  double wsum = 0;
  std::size_t used = 0;
  for (std::size_t j = 0; j < n; ++j) {
    if (idx[j] < 0) continue;
    const double w = weight(j);
    if (w <= 0) continue;
    mean += w * pts[std::size_t(idx[j])], wsum += w, ++used;
  }
  if (used < 3 || !(wsum > 0)) return f;
  mean /= wsum;
  Eigen::Matrix3d c = Eigen::Matrix3d::Zero();
  for (std::size_t j = 0; j < n; ++j) {
    if (idx[j] < 0) continue;
    const double w = weight(j);
    if (w <= 0) continue;
    const Vec3 d = pts[std::size_t(idx[j])] - mean;
    c += w * d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(c);
  Vec3 nrm = es.eigenvectors().col(0);  // eigenvalues ascending
  const double sum = es.eigenvalues().sum();
  f.centre = mean;
  f.planarity = sum > 0 ? std::max(0.0, es.eigenvalues()(0)) / sum : 1.0;
  f.residual = std::sqrt(std::max(0.0, es.eigenvalues()(0)) / wsum);
  if (!nrm.allFinite() || nrm.norm() < 0.5) return f;
  nrm.normalize();
  Eigen::Index m;
  nrm.cwiseAbs().maxCoeff(&m);
  f.normal = nrm(m) < 0 ? Vec3(-nrm) : nrm;
  return f;
}

PlaneFit fit_plane(const std::vector<Vec3>& pts, const int* idx, std::size_t n) {
  return fit_plane(pts, idx, n, [](std::size_t) { return 1.0; });
}

// Symmetric kNN graph in CSR form, neighbours sorted by index (deterministic).
struct Graph {
  std::vector<std::size_t> start;
  std::vector<int> adj;
  std::size_t degree(std::size_t i) const { return start[i + 1] - start[i]; }
};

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

// Neighbourhoods across a thin wall (`wall_reach`). On a wall about as thick as the noise, a
// point's k nearest hold few points of the other sheet, so neither the plain vote nor the
// two-sheet rule sees the wall, and near the mid-plane the vote is a coin toss (thin_plate at 0.5%:
// 2,659 wrong points that had not crossed the mid-plane). Here a point takes the ball of
// `wall_reach` × its k-neighbour reach; the ball's plane is the wall's axis (the ball spans both
// sheets and is wider than the wall, so noise hardly tilts it, while the point's own PCA normal
// can be 30° off); the ball's points within one reach of the axis line whose normals lie along the
// axis split into two sheets by a 1D 2-means of their offsets. A row is kept where both sheets
// hold ≥ 20% of them and their means are ≥ max(wall_separation σ, 0.25 reach) apart; the passes
// then use it (see consistency_passes).
constexpr double kWallParallel = 0.5;    // least |cos| between a sheet point's normal and the wall's axis
constexpr double kWallEnd = 0.15;        // lateral centroid offset of a wall's end, share of the ball radius
constexpr double kWallSheetSpread = 2.5; // a sheet's points lie within this many of its rms spreads
constexpr double kWallMinGap = 0.25;     // least sheet distance, share of the k-neighbour reach
constexpr double kWallMinNoise = 0.05;   // least noise level σ for the rule, share of the k-neighbour reach
constexpr double kWallOpposed = 0.02;    // least share of the k nearest with opposed normals (n_i·n_j < −0.5)
constexpr double kWallTilted = 0.5;      // |cos| from the axis beyond which a normal counts as along it

struct WallGroups {
  std::vector<std::size_t> start;  // CSR over points
  std::vector<int> nb;             // j + 1 for a neighbour above the mid-plane (along +n_i), −(j + 1) below
  std::vector<std::int8_t> side;   // the point's own side: +1 above, −1 below, 0 = no two-sheet row
  std::vector<Vec3> axis;          // the wall's axis (unit; "above" is along it), zero without a row
  std::size_t rows = 0;
};

WallGroups wall_groups(Context& ctx, const std::vector<Vec3>& points, const std::vector<Vec3>& normals,
                       const KnnTable& table, const KdTree& tree, double sigma, double reach_factor,
                       double separation) {
  const std::size_t n = points.size();
  WallGroups w;
  w.side.assign(n, 0);
  w.start.assign(n + 1, 0);
  w.axis.assign(n, Vec3::Zero());
  // No kNN table (radius neighbourhoods, or orient_normals alone): the rule is off.
  if (!(reach_factor > 0) || table.k < 2 || table.index.size() != n * std::size_t(table.k)) return w;
  std::vector<std::vector<int>> rows(n);
  parallel_for(ctx, n, [&](std::size_t i) {
    const double reach2 = table.row_sq_distance(i)[table.k - 1];
    if (!std::isfinite(reach2) || !(reach2 > 0)) return;
    // Clean or nearly clean input: the offset-weighted vote already keeps the sheets apart (and the
    // ball query would cost 50% more normals time on a clean thin plate for nothing).
    if (sigma < kWallMinNoise * std::sqrt(reach2)) return;
    // Only where the k nearest already hold opposed normals (another sheet, or signs in doubt) can
    // the rule change anything; elsewhere the ball query is skipped (most points of most parts).
    std::size_t opposed = 0;
    for (int c = 0; c < table.k; ++c) {
      const int j = table.row(i)[c];
      if (j >= 0 && normals[i].dot(normals[std::size_t(j)]) < -0.5) ++opposed;
    }
    if (double(opposed) < kWallOpposed * double(table.k)) return;
    thread_local std::vector<int> idx;
    thread_local std::vector<std::pair<int, double>> cand;
    tree.radius(points[i], reach_factor * std::sqrt(reach2), idx);
    // The wall's axis: the plane of the whole ball, which spans both sheets and is much wider than
    // the wall, so noise hardly tilts it (the point's own PCA normal can be 30° off there).
    const PlaneFit ball = fit_plane(points, idx.data(), idx.size());
    const Vec3 axis = ball.normal;
    cand.clear();
    for (int j : idx) {
      if (std::size_t(j) == i) continue;
      const Vec3 d = points[std::size_t(j)] - points[i];
      const double o = axis.dot(d);
      if (d.squaredNorm() - o * o > reach2 || std::abs(axis.dot(normals[std::size_t(j)])) < kWallParallel) continue;
      cand.emplace_back(j, o);
    }
    if (cand.size() < 10) return;
    // 1D 2-means of the offsets; the point itself (offset 0) counts in its own group.
    double m = 0;
    for (const auto& c : cand) m += c.second;
    m /= double(cand.size() + 1);
    double mean[2] = {0, 0}, sq[2] = {0, 0};
    std::size_t cnt[2] = {0, 0};
    for (int iter = 0; iter < 8; ++iter) {
      mean[0] = mean[1] = sq[0] = sq[1] = 0, cnt[0] = cnt[1] = 0;
      ++cnt[0 > m ? 0 : 1];
      for (const auto& c : cand) {
        const int g = c.second > m ? 0 : 1;
        mean[g] += c.second, sq[g] += c.second * c.second, ++cnt[g];
      }
      if (cnt[0] == 0 || cnt[1] == 0) return;
      mean[0] /= double(cnt[0]), mean[1] /= double(cnt[1]);
      const double next = 0.5 * (mean[0] + mean[1]);
      if (next == m) break;
      m = next;
    }
    const double total = double(cand.size() + 1);
    // The floor of 0.25 reach keeps clean single sheets (σ ≈ 0, offsets ≈ 0) out.
    if (double(cnt[0]) < 0.2 * total || double(cnt[1]) < 0.2 * total ||
        mean[0] - mean[1] < std::max(separation * sigma, kWallMinGap * std::sqrt(reach2)))
      return;
    // Near a wall's end (its rim) the ball holds the rim's face too, its plane tilts towards it and
    // the rim's own normals lie across the axis: no row there (the ball's centroid then lies off to
    // one side; clean thin plate: 3 rim points flipped without this test).
    const Vec3 off = ball.centre - points[i];
    if ((off - axis * axis.dot(off)).norm() > kWallEnd * reach_factor * std::sqrt(reach2)) return;
    const int own = 0 > m ? 0 : 1;
    const double spread = std::sqrt(std::max(0.0, sq[own] / double(cnt[own]) - mean[own] * mean[own]));
    // A point farther from its sheet's mean offset than 2.5 times the sheet's spread (a rim point
    // between two clean sheets) may keep a normal that lies across the axis (side ±2); on a sheet
    // the rule also turns normals that noise tilted across it (side ±1).
    const bool on_sheet = std::abs(mean[own]) <= kWallSheetSpread * spread;
    auto& row = rows[i];
    for (const auto& c : cand) row.push_back(c.second > m ? c.first + 1 : -(c.first + 1));
    w.side[i] = std::int8_t((own == 0 ? 1 : -1) * (on_sheet ? 1 : 2));
    w.axis[i] = axis;
  }, 256);
  for (std::size_t i = 0; i < n; ++i) w.start[i + 1] = w.start[i] + rows[i].size(), w.rows += !rows[i].empty();
  w.nb.reserve(w.start[n]);
  for (auto& r : rows) w.nb.insert(w.nb.end(), r.begin(), r.end());
  return w;
}

// The traversal decides each sign from the neighbours visited before it, through one tree
// edge's worth of evidence; under noise, points whose normal is nearly perpendicular to the
// truth (near sharp edges) then get a sign that is a coin toss. Each pass re-decides every sign
// by the sum of n_i·n_j over its whole PCA neighbourhood (the graph when there is no kNN table),
// i.e. by the side of the neighbours' mean oriented normal: ~4x more votes than the tree's one.
// Neighbours vote with the PCA refit's weight exp(-(offset/h)²), h = max(tolerance × σ, 0.1 ×
// reach), so that the other sheet of a clean thin wall, which did not pull the plane, does not
// vote either; under noise h is wide and every neighbour votes. Plain dot products, not the
// mirrored rule: with noise-level offsets the mirror term only adds noise (measured, see
// docs/method.md). Where the neighbourhood holds two outward sheets (the two-sheet rule,
// `slab_share`) the side of their mid-plane decides instead. Points with a `fixed` (visibility)
// sign are not re-decided. Jacobi passes: decisions use the previous pass's signs, so the result
// does not depend on the thread count.
std::size_t consistency_passes(Context& ctx, const std::vector<Vec3>& points, std::vector<Vec3>& normals,
                               const Graph& g, const KnnTable* table, double sigma, double tolerance, int passes,
                               double slab_share, const std::vector<std::int8_t>& fixed, const WallGroups& wall) {
  const std::size_t n = normals.size();
  const bool use_table = table && table->index.size() == n * std::size_t(table->k);
  std::vector<char> flip(n, 0);
  std::size_t total = 0;
  for (int pass = 0; pass < passes; ++pass) {
    parallel_for(ctx, n, [&](std::size_t i) {
      if (fixed[i] != 0) return void(flip[i] = 0);
      if (wall.side[i] != 0) {
        // Two sheets along the wall's axis: each sheet's mean normal component along it. Opposed
        // majorities (a wall with outward sheets, or a gap with facing ones) give the point its own
        // sheet's direction; its normal, however far its PCA tilted, takes the matching sign.
        const Vec3& axis = wall.axis[i];
        double a[2] = {0, 0};
        std::size_t c[2] = {0, 0};
        for (std::size_t e = wall.start[i]; e < wall.start[i + 1]; ++e) {
          const int code = wall.nb[e];
          const int s = code > 0 ? 0 : 1;
          a[s] += normals[std::size_t(std::abs(code) - 1)].dot(axis), ++c[s];
        }
        const double up = a[0] / double(std::max<std::size_t>(c[0], 1)), dn = a[1] / double(std::max<std::size_t>(c[1], 1));
        const double own = normals[i].dot(axis);
        const bool strict = std::abs(wall.side[i]) == 2;
        if (up * dn < 0 && std::min(std::abs(up), std::abs(dn)) > 0.2 && own != 0 &&
            (!strict || std::abs(own) >= kWallTilted))
          return void(flip[i] = (wall.side[i] > 0 ? up : dn) * own < 0);
      }
      thread_local std::vector<int> nb;
      nb.clear();
      if (use_table) {
        const int* row = table->row(i);
        for (int c = 0; c < table->k; ++c)
          if (row[c] >= 0 && std::size_t(row[c]) != i) nb.push_back(row[c]);
      } else {
        nb.assign(g.adj.begin() + long(g.start[i]), g.adj.begin() + long(g.start[i + 1]));
      }
      double reach2 = 0;
      for (int j : nb) reach2 = std::max(reach2, (points[std::size_t(j)] - points[i]).squaredNorm());
      const double h = std::max(tolerance * sigma, 0.1 * std::sqrt(reach2));
      double vote = 0;
      // Sheets: the neighbours whose normal agrees with n_i (+) and those opposed (−), each
      // weighted by |n_i·n_j|, with their mean offset along n_i.
      double wp = 0, wm = 0, op = 0, om = 0;
      for (int j : nb) {
        const double o = normals[i].dot(points[std::size_t(j)] - points[i]);
        const double d = normals[std::size_t(j)].dot(normals[i]);
        const double off = h > 0 ? o / h : 0.0;
        vote += std::exp(-off * off) * d;
        // Only near-parallel planes count as sheets: a tilted neighbour (another face at a
        // sharp edge, or a point whose PCA normal is off) says nothing about a mid-plane.
        if (d > 0.5) wp += d, op += d * o;
        else if (d < -0.5) wm -= d, om -= d * o;
      }
      const double need = slab_share * double(nb.size());
      if (slab_share > 0 && wp > 0 && wm > 0 && wp >= need && wm >= need && op / wp > om / wm) {
        // Two sheets with outward normals, each on its normal's side (a thin wall, or the two faces
        // of an acute edge): the point belongs to the sheet on its side of the mid-plane between
        // their mean offsets, the best any rule of position can do when noise mixes the sheets.
        flip[i] = 0.5 * (op / wp + om / wm) > 0;
      } else {
        flip[i] = vote < 0;
      }
    }, 1024);
    std::size_t count = 0;
    for (std::size_t j = 0; j < n; ++j)
      if (flip[j]) normals[j] = -normals[j], ++count;
    total += count;
    if (count == 0) break;
  }
  return total;
}

}  // namespace

namespace {

std::vector<Vec3> pca_normals_impl(Context& ctx, const std::vector<Vec3>& points, const KdTree& tree,
                                   const NormalParams& params, double spacing, std::vector<double>* planarity,
                                   KnnTable* table_out) {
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
    if (planarity) (*planarity)[i] = best.planarity;
    progress.advance();
  });
  progress.done();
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
  const Graph g = symmetric_knn_graph(ctx, points, params.orient_k, pca_table);
  const auto comps = components(g);
  diag.components = comps.size();
  // The mirrored rule needs edge directions that noise does not dominate: use the centroids of
  // the graph neighbourhoods, whose offset across the surface is about sigma / sqrt(degree).
  std::vector<Vec3> centres(points.size());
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
  const double noise = 3.0 * offset[offset.size() / 2] / std::sqrt(mean_degree + 1);
  diag.noise = offset[offset.size() / 2];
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
    const NoiseScale s = noise_scale(ctx, tree, points, params.k, params.noise_ratio, params.max_k);
    used.k = s.k;
    r.diagnostics.noise_to_reach = s.reach > 0 ? s.sigma / s.reach : 0.0;
  }
  r.diagnostics.k = used.k;
  KnnTable table;  // reused by the orientation graph (empty with radius neighbourhoods)
  r.normals = pca_normals_impl(ctx, points, tree, used, r.diagnostics.spacing, &r.planarity, &table);
  r.diagnostics.pca_seconds = seconds_since(t0);
  orient_impl(ctx, points, r.normals, used, &r.diagnostics, &table, &tree);
  return r;
}

}  // namespace primrecon
