// SPDX-License-Identifier: GPL-3.0-or-later
#include "connectivity/edge_planes.hpp"

#include "connectivity/normals_detail.hpp"
#include "core/parallel.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cmath>
#include <numbers>

namespace primrecon::normals_detail {

namespace {

constexpr double kFlagLine = 0.866;    // a neighbour's line > 30° from the point's own flags the point
constexpr double kDistinct = 0.866;    // the second plane's line differs from the first by > 30°
constexpr double kMinShare = 0.15;     // least share of the ball on each face
constexpr double kOwnSide = 0.75;      // least share of a face's points on its side of the crease
constexpr double kInlier = 2.0;        // inlier width, multiples of σ
// Ball radius: the larger of 1.5 × the PCA's reach and 8σ. At 0.5% noise the 3k nearest reach only
// 5σ, and two faces meeting at 63° are not told apart there: the two-plane refit settles on
// blends 10–20° off both faces (screw's rim); at 8σ it settles within ~5° of each face.
constexpr double kBallReach = 1.5;
constexpr double kBallSigma = 8.0;
constexpr std::size_t kCandidates = 48;  // candidate planes scored per ball (evenly strided)
constexpr std::size_t kScored = 160;     // ball points each candidate is scored on (evenly strided)
// The candidates are blends 10–20° off their faces near the crease, so their angle understates the
// edge's; below this one (degrees, normals turned away from each other's neighbourhood) no refit can
// reach an acute edge, and the costly refit is skipped (curved faces: most examined points).
constexpr double kPreGate = 70.0;

double log_phi(double x) { return std::log(std::max(0.5 * std::erfc(-x / std::numbers::sqrt2), 1e-300)); }

Vec3 canonical(Vec3 n) {
  Eigen::Index m;
  n.cwiseAbs().maxCoeff(&m);
  return n(m) < 0 ? Vec3(-n) : n;
}

}  // namespace

EdgePlaneResult acute_edge_planes(Context& ctx, const std::vector<Vec3>& points, const KdTree& tree,
                                  std::vector<Vec3>& normals, const std::vector<Vec3>& centres,
                                  const KnnTable& table,
                                  const EdgePlaneParams& p) {
  EdgePlaneResult out;
  const std::size_t n = points.size();
  if (!(p.min_angle > 0) || table.k < 2 || table.index.size() != n * std::size_t(table.k)) return out;
  const double max_cos = std::cos(p.min_angle * std::numbers::pi / 180);
  const std::vector<Vec3> first = normals;
  std::vector<std::int8_t> state(n, 0);
  std::vector<std::uint32_t> ball(n, 0);
  parallel_for(ctx, n, [&](std::size_t i) {
    // Only where the neighbourhood's lines disagree can two faces meet (most points skip the query).
    bool flag = false;
    for (int c = 1; c < table.k && !flag; ++c) {
      const int j = table.row(i)[c];
      flag = j >= 0 && std::abs(first[i].dot(first[std::size_t(j)])) < kFlagLine;
    }
    if (!flag) return;
    state[i] = 1;
    thread_local std::vector<int> idx;
    const double reach_k = std::sqrt(table.row_sq_distance(i)[table.k - 1]);
    if (!std::isfinite(reach_k)) return;
    const double reach = std::max(kBallReach * reach_k, kBallSigma * p.sigma);
    tree.radius_unsorted(points[i], reach, idx);
    const std::size_t m = idx.size();
    ball[i] = std::uint32_t(m);
    if (m < 12) return;
    // Clean input: σ ≈ 0, and curvature over the ball decides what counts as on a plane.
    const double sigma = std::max(p.sigma, 0.02 * reach);
    const double tol = kInlier * sigma;
    const std::size_t scored_stride = (m + kScored - 1) / kScored;
    auto support = [&](const Vec3& nn, const Vec3& c) {
      double s = 0;
      for (std::size_t q = 0; q < m; q += scored_stride) {
        // Epanechnikov kernel: cheap (this runs 160 × 48 times per examined point).
        const double o = nn.dot(points[std::size_t(idx[q])] - c) / tol;
        s += std::max(0.0, 1.0 - o * o);
      }
      return s;
    };
    // Candidates: the first-pass planes of the ball's points.
    int a = -1, b = -1;
    double sa = -1, sb = -1;
    thread_local std::vector<double> score;
    score.assign(m, -1);
    const std::size_t stride = (m + kCandidates - 1) / kCandidates;
    for (std::size_t c = 0; c < m; c += stride) {
      const auto j = std::size_t(idx[c]);
      score[c] = support(first[j], centres[j]);
      if (score[c] > sa) sa = score[c], a = int(c);
    }
    const Vec3 na0 = first[std::size_t(idx[std::size_t(a)])];
    for (std::size_t c = 0; c < m; c += stride) {
      const auto j = std::size_t(idx[c]);
      if (std::abs(first[j].dot(na0)) < kDistinct && score[c] > sb) sb = score[c], b = int(c);
    }
    if (b < 0) return;
    std::array<Vec3, 2> nrm = {na0, first[std::size_t(idx[std::size_t(b)])]};
    std::array<Vec3, 2> cen = {centres[std::size_t(idx[std::size_t(a)])], centres[std::size_t(idx[std::size_t(b)])]};
    {
      Vec3 n0 = nrm[0], n1 = nrm[1];
      if (n0.dot(cen[1] - cen[0]) > 0) n0 = -n0;
      if (n1.dot(cen[0] - cen[1]) > 0) n1 = -n1;
      if (!(n0.dot(n1) < std::cos(kPreGate * std::numbers::pi / 180))) return;
    }
    state[i] = 2;
    // Refit both planes on the points nearer to each (offset-weighted).
    std::array<std::size_t, 2> count = {0, 0};
    thread_local std::array<std::vector<double>, 2> w;
    w[0].resize(m), w[1].resize(m);
    for (int iter = 0; iter < 5; ++iter) {
      for (std::size_t c = 0; c < m; ++c) {
        const Vec3& x = points[std::size_t(idx[c])];
        const double o0 = nrm[0].dot(x - cen[0]), o1 = nrm[1].dot(x - cen[1]);
        const bool first_nearer = std::abs(o0) <= std::abs(o1);
        w[0][c] = first_nearer ? std::exp(-(o0 / tol) * (o0 / tol)) : 0.0;
        w[1][c] = first_nearer ? 0.0 : std::exp(-(o1 / tol) * (o1 / tol));
      }
      std::array<PlaneFit, 2> f;
      for (int s = 0; s < 2; ++s)
        f[std::size_t(s)] = fit_plane(points, idx.data(), m, [&](std::size_t c) { return w[std::size_t(s)][c]; });
      for (int s = 0; s < 2; ++s) nrm[std::size_t(s)] = f[std::size_t(s)].normal, cen[std::size_t(s)] = f[std::size_t(s)].centre;
      if (std::abs(nrm[0].dot(nrm[1])) > kDistinct) return;  // the two planes merged: one face
    }
    for (int q : idx) {
      const Vec3& x = points[std::size_t(q)];
      const double o0 = std::abs(nrm[0].dot(x - cen[0])), o1 = std::abs(nrm[1].dot(x - cen[1]));
      if (std::min(o0, o1) < 1.25 * tol) ++count[o0 <= o1 ? 0 : 1];
    }
    if (double(std::min(count[0], count[1])) < kMinShare * double(m)) return;
    // Turn each normal away from the other face's points: outward at a convex edge, inward at a
    // concave one; either way their angle is the edge's, and only acute edges pass.
    for (int s = 0; s < 2; ++s)
      if (nrm[std::size_t(s)].dot(cen[std::size_t(1 - s)] - cen[std::size_t(s)]) > 0) nrm[std::size_t(s)] = -nrm[std::size_t(s)];
    if (!(nrm[0].dot(nrm[1]) < max_cos)) return;
    // Crease line: direction d, point x0 nearest to the query on both planes.
    const Vec3 d = nrm[0].cross(nrm[1]).normalized();
    Eigen::Matrix3d M;
    M.row(0) = nrm[0].transpose(), M.row(1) = nrm[1].transpose(), M.row(2) = d.transpose();
    const Vec3 x0 = M.partialPivLu().solve(Vec3(nrm[0].dot(cen[0]), nrm[1].dot(cen[1]), d.dot(points[i])));
    if (!x0.allFinite()) return;
    // In-plane direction of each face away from the crease, towards its own points.
    std::array<Vec3, 2> u;
    for (int s = 0; s < 2; ++s) {
      u[std::size_t(s)] = d.cross(nrm[std::size_t(s)]);
      if (u[std::size_t(s)].dot(cen[std::size_t(s)] - x0) < 0) u[std::size_t(s)] = -u[std::size_t(s)];
    }
    // A false wedge (a sliver of noisy points against a real face) does not lie on one side of a
    // crease; a real face does.
    std::array<std::size_t, 2> own = {0, 0}, all = {0, 0};
    for (int q : idx) {
      const Vec3& x = points[std::size_t(q)];
      const double o0 = std::abs(nrm[0].dot(x - cen[0])), o1 = std::abs(nrm[1].dot(x - cen[1]));
      if (std::min(o0, o1) >= 1.25 * tol) continue;
      const int s = o0 <= o1 ? 0 : 1;
      ++all[std::size_t(s)];
      own[std::size_t(s)] += u[std::size_t(s)].dot(x - x0) > 0;
    }
    for (int s = 0; s < 2; ++s)
      if (double(own[std::size_t(s)]) < kOwnSide * double(all[std::size_t(s)])) return;
    // The point's face: likelihood of a half-plane under Gaussian noise, exp(−b²/2σ²)·Φ(a/σ).
    std::array<double, 2> ll;
    for (int s = 0; s < 2; ++s) {
      const Vec3 x = points[i] - x0;
      const double bo = nrm[std::size_t(s)].dot(points[i] - cen[std::size_t(s)]) / sigma;
      ll[std::size_t(s)] = -0.5 * bo * bo + log_phi(u[std::size_t(s)].dot(x) / sigma);
    }
    // Posterior of the less likely face; above `hedge` the point takes the two faces' blend, which
    // lies within 90° of both faces' outward (or both inward) normals.
    const double minority = 1.0 / (1.0 + std::exp(std::abs(ll[0] - ll[1])));
    if (p.hedge > 0 && minority > p.hedge) {
      normals[i] = canonical((nrm[0] + nrm[1]).normalized());
      state[i] = 4;
    } else {
      normals[i] = canonical(nrm[ll[0] >= ll[1] ? 0 : 1]);
      state[i] = 3;
    }
  });
  for (const std::uint32_t b : ball) out.mean_ball += double(b);
  for (const std::int8_t s : state) out.flagged += s > 0, out.refit += s >= 2, out.changed += s >= 3, out.blended += s == 4;
  if (out.flagged > 0) out.mean_ball /= double(out.flagged);
  return out;
}

}  // namespace primrecon::normals_detail
