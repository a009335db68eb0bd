// SPDX-License-Identifier: GPL-3.0-or-later
#include "connectivity/wedge.hpp"

#include "connectivity/normals_detail.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace primrecon::normals_detail {

namespace {

// rms offset of the ball from its plane, in σ, below which one plane explains it (a curved face
// of radius 0.3 in a 144-point ball at 0.5% noise adds about 0.1σ).
constexpr double kGate = 1.15;
constexpr double kFar = 3.0;          // offset from the own plane, in σ, beyond which a point seeds the other
constexpr double kLeastShare = 0.15;  // least share of the ball in each plane
constexpr double kLeastAngle = 0.966; // |cos| between the planes below which they cross (15°)
// Largest cos of the opening angle (22°): a single noisy sheet split by the k-means crosses itself at
// 16–28° in a ball a few σ wide (freeform's real wedges open at 35° and more; 30° lost 100 of them).
constexpr double kNarrowest = 0.927;
// Least distance of each plane's centroid from the crease line, share of the ball's radius: a
// single sheet split into two crossing planes has both centroids on the line.
constexpr double kCentroidOff = 0.05;
constexpr double kOnSide = 0.75;      // least share of a plane's points on its own side of the crease line
constexpr double kSideSlack = 1.5;    // in σ: how far behind the crease line a point still counts on its side

// log Φ(z), finite for very negative z.
double log_phi(double z) { return std::log(std::max(0.5 * std::erfc(-z / std::sqrt(2.0)), 1e-300)); }

}  // namespace

WedgeNormal wedge_normal(const std::vector<Vec3>& points, const int* row, std::size_t n, std::size_t own,
                         const WedgeParams& p) {
  WedgeNormal out;
  if (!(p.sigma > 0) || n < 12 || row[0] < 0) return out;
  // Only valid indices from here on (kNN rows pad with −1 when the cloud is small).
  thread_local std::vector<int> valid;
  valid.clear();
  for (std::size_t j = 0; j < n; ++j)
    if (row[j] >= 0) valid.push_back(row[j]);
  if (valid.size() < 12) return out;
  row = valid.data(), n = valid.size();
  const Vec3 x = points[std::size_t(row[0])];
  const std::size_t least = std::max<std::size_t>(6, std::size_t(kLeastShare * double(n)));
  // Several starts, the split with the least squared offsets wins: the plane of the `own` nearest
  // and the points far from it (a point inside one face), and the ball cut in two across each of
  // its two wide axes (a point on the crease, whose own nearest straddle it too).
  thread_local std::vector<std::int8_t> label, trial;
  Vec3 mean = Vec3::Zero();
  for (std::size_t j = 0; j < n; ++j) mean += points[std::size_t(row[j])];
  mean /= double(n);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (std::size_t j = 0; j < n; ++j) {
    const Vec3 d = points[std::size_t(row[j])] - mean;
    cov += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov / double(n));
  // One plane explains the ball: nothing to split.
  if (std::sqrt(std::max(eig.eigenvalues()(0), 0.0)) < kGate * p.sigma) return out;
  PlaneFit a, b;
  double best = INFINITY;
  for (int start = 0; start < 3; ++start) {
    trial.assign(n, 0);
    if (start == 0) {
      const PlaneFit f = fit_plane(points, row, std::min(own, n));
      for (std::size_t j = 0; j < n; ++j)
        trial[j] = std::abs(f.normal.dot(points[std::size_t(row[j])] - f.centre)) > kFar * p.sigma;
    } else {
      const Vec3 axis = eig.eigenvectors().col(start);
      for (std::size_t j = 0; j < n; ++j) trial[j] = axis.dot(points[std::size_t(row[j])] - mean) > 0;
    }
    PlaneFit ta, tb;
    double score = INFINITY;
    // 2-plane k-means: each point to the nearer plane, then refit both.
    for (int iter = 0; iter < 8; ++iter) {
      std::size_t count[2] = {0, 0};
      for (std::size_t j = 0; j < n; ++j) ++count[trial[j]];
      if (count[0] < least || count[1] < least) break;
      ta = fit_plane(points, row, n, [&](std::size_t j) { return trial[j] == 0 ? 1.0 : 0.0; });
      tb = fit_plane(points, row, n, [&](std::size_t j) { return trial[j] == 1 ? 1.0 : 0.0; });
      bool changed = false;
      score = 0;
      for (std::size_t j = 0; j < n; ++j) {
        const Vec3& q = points[std::size_t(row[j])];
        const double oa = std::abs(ta.normal.dot(q - ta.centre)), ob = std::abs(tb.normal.dot(q - tb.centre));
        const std::int8_t l = ob < oa ? 1 : 0;
        changed |= l != trial[j];
        trial[j] = l;
        score += std::min(oa, ob) * std::min(oa, ob);
      }
      if (!changed) break;
    }
    std::size_t count[2] = {0, 0};
    for (std::size_t j = 0; j < n; ++j) ++count[trial[j]];
    if (count[0] < least || count[1] < least || !(score < best)) continue;
    best = score, a = ta, b = tb, label = trial;
  }
  if (!std::isfinite(best)) return out;
  const double c = a.normal.dot(b.normal);
  if (std::abs(c) > kLeastAngle) return out;
  // The crease line: its point nearest x, x + α n_a + β n_b, lies on both planes.
  const Vec3 t = a.normal.cross(b.normal).normalized();
  const double ra = a.normal.dot(a.centre - x), rb = b.normal.dot(b.centre - x), det = 1 - c * c;
  const Vec3 l0 = x + ((ra - c * rb) / det) * a.normal + ((rb - c * ra) / det) * b.normal;
  // In-plane directions from the line towards each plane's points.
  Vec3 ua = t.cross(a.normal), ub = t.cross(b.normal);
  if (ua.dot(a.centre - l0) < 0) ua = -ua;
  if (ub.dot(b.centre - l0) < 0) ub = -ub;
  std::size_t side[2] = {0, 0}, count[2] = {0, 0};
  for (std::size_t j = 0; j < n; ++j) {
    const Vec3 d = points[std::size_t(row[j])] - l0;
    const int l = label[j];
    ++count[l];
    side[l] += (l == 0 ? ua : ub).dot(d) > -kSideSlack * p.sigma;
  }
  const double radius = (points[std::size_t(row[n - 1])] - x).norm();
  if (ua.dot(a.centre - l0) < kCentroidOff * radius || ub.dot(b.centre - l0) < kCentroidOff * radius) return out;
  // Two half-planes meeting at the line (not two planes crossing, nor a curved sheet split in two).
  if (double(side[0]) < kOnSide * double(count[0]) || double(side[1]) < kOnSide * double(count[1])) return out;
  if (ua.dot(ub) <= p.max_cos || ua.dot(ub) > kNarrowest) return out;  // not sharp enough, or a false split
  const double s2 = 2 * p.sigma * p.sigma;
  const Vec3 d = x - l0;
  const double la = -std::pow(a.normal.dot(d), 2) / s2 + log_phi(ua.dot(d) / p.sigma);
  const double lb = -std::pow(b.normal.dot(d), 2) / s2 + log_phi(ub.dot(d) / p.sigma);
  const double pa = 1 / (1 + std::exp(std::clamp(lb - la, -700.0, 700.0)));
  out.found = true;
  out.face_a = a.normal.dot(ub) < 0 ? a.normal : Vec3(-a.normal);
  out.face_b = b.normal.dot(ua) < 0 ? b.normal : Vec3(-b.normal);
  out.opening = ua.dot(ub);
  out.minority = std::min(pa, 1 - pa);
  if (p.hedge > 0 && out.minority > p.hedge) {
    // Each normal turned away from the other face: their sum is within 90° of both outward normals
    // whether the edge is convex or concave, so the orientation can make it right for either face.
    out.normal = (out.face_a + out.face_b).normalized();
    out.blended = true;
  } else {
    out.normal = pa >= 0.5 ? a.normal : b.normal;
  }
  return out;
}

}  // namespace primrecon::normals_detail
