// SPDX-License-Identifier: GPL-3.0-or-later
#include "connectivity/sign_rules.hpp"

#include "core/parallel.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <utility>

namespace primrecon::normals_detail {

namespace {

constexpr double kWallParallel = 0.5;    // least |cos| between a sheet point's normal and the wall's axis
constexpr double kWallEnd = 0.15;        // lateral centroid offset of a wall's end, share of the ball radius
constexpr double kWallSheetSpread = 2.5; // a sheet's points lie within this many of its rms spreads
constexpr double kWallMinGap = 0.25;     // least sheet distance, share of the k-neighbour reach
constexpr double kWallMinNoise = 0.05;   // least noise level σ for the rule, share of the k-neighbour reach
constexpr double kWallOpposed = 0.02;    // least share of the k nearest with opposed normals (n_i·n_j < −0.5)
constexpr double kWallTilted = 0.5;      // |cos| from the axis beyond which a normal counts as along it

}  // namespace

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
    tree.radius_unsorted(points[i], reach_factor * std::sqrt(reach2), idx);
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

}  // namespace primrecon::normals_detail
