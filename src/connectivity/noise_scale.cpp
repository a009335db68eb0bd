// SPDX-License-Identifier: GPL-3.0-or-later
#include "connectivity/noise_scale.hpp"

#include "core/parallel.hpp"
#include "core/statistics.hpp"
#include "spatial/kdtree.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

namespace primrecon {

namespace {

// Weighted plane of the first n of idx (weight 0 or 1); returns the rms offset of the kept points
// and sets `normal`/`centre`.
double plane_rms(const std::vector<Vec3>& points, const std::vector<int>& idx, int n, const std::vector<char>& keep,
                 Vec3& normal, Vec3& centre) {
  Vec3 c = Vec3::Zero();
  int used = 0;
  for (int j = 0; j < n; ++j)
    if (keep[std::size_t(j)]) c += points[std::size_t(idx[std::size_t(j)])], ++used;
  if (used < 4) return -1;
  c /= used;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int j = 0; j < n; ++j)
    if (keep[std::size_t(j)]) {
      const Vec3 d = points[std::size_t(idx[std::size_t(j)])] - c;
      cov += d * d.transpose();
    }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov / used);
  normal = eig.eigenvectors().col(0);
  centre = c;
  return std::sqrt(std::max(eig.eigenvalues()[0], 0.0));
}

// RMS noise of the `fit` nearest points (idx, sorted by distance) about their plane, robust to a
// second sheet or face inside the ball: starting from the plane of the nearest quarter (on the
// query's own sheet), the plane is refit to the points within kClip of its current noise estimate,
// whose rms is corrected for the clipped tails of a Gaussian. A thin wall (pipe_tee, 6.5σ thick at
// 0.5% noise) otherwise puts both sheets in the ball and doubled σ.
double clipped_residual(const std::vector<Vec3>& points, const std::vector<int>& idx, int fit) {
  constexpr double kClip = 2.5;
  // rms of a unit Gaussian restricted to |x| < kClip: sqrt(1 − 2cφ(c) / (2Φ(c) − 1)).
  const double phi = std::exp(-0.5 * kClip * kClip) / std::sqrt(2 * M_PI);
  const double trunc = std::sqrt(1 - 2 * kClip * phi / std::erf(kClip / std::sqrt(2.0)));
  thread_local std::vector<char> keep;
  keep.assign(std::size_t(fit), 0);
  const int start = std::max(10, fit / 8);
  for (int j = 0; j < start; ++j) keep[std::size_t(j)] = 1;
  Vec3 normal, centre;
  double s = plane_rms(points, idx, fit, keep, normal, centre);
  if (s < 0) return 0;
  for (int iter = 0; iter < 12 && s > 0; ++iter) {
    for (int j = 0; j < fit; ++j)
      keep[std::size_t(j)] = std::abs(normal.dot(points[std::size_t(idx[std::size_t(j)])] - centre)) < kClip * s;
    const double r = plane_rms(points, idx, fit, keep, normal, centre);
    if (r < 0) break;
    const double next = r / trunc;
    const bool done = std::abs(next - s) < 1e-3 * s;
    s = next;
    if (done) break;
  }
  return s;
}

}  // namespace

NoiseScale noise_scale(Context& ctx, const KdTree& tree, const std::vector<Vec3>& points, int k, double ratio,
                       int max_k, bool clipped, double sheets) {
  NoiseScale s;
  s.k = k;
  constexpr std::size_t kSamples = 2000;
  // Wide enough to span a few σ at the noise where k = 48 fails (50k points, 1%), small enough
  // that a part's curvature adds little (box_hole at 0.5%: σ within 10% of the true one).
  const int fit = std::min<int>(160, int(points.size()));
  if (k >= int(points.size()) || fit < 10) return s;
  const std::size_t m = std::min(points.size(), kSamples);
  const bool both = !clipped && sheets > 0;
  std::vector<double> rms(m), reach(m), clipped_rms(both ? m : 0);
  parallel_for(ctx, m, [&](std::size_t a) {
    const Vec3& q = points[a * points.size() / m];
    thread_local std::vector<int> idx;
    thread_local std::vector<double> d2;
    tree.knn(q, std::max(fit, k + 1), idx, d2);  // includes the point itself
    reach[a] = std::sqrt(d2[std::size_t(k)]);
    if (clipped) return void(rms[a] = clipped_residual(points, idx, fit));
    if (both) clipped_rms[a] = clipped_residual(points, idx, fit);
    Vec3 c = Vec3::Zero();
    for (int j = 0; j < fit; ++j) c += points[std::size_t(idx[std::size_t(j)])];
    c /= fit;
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (int j = 0; j < fit; ++j) {
      const Vec3 d = points[std::size_t(idx[std::size_t(j)])] - c;
      cov += d * d.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov / fit, Eigen::EigenvaluesOnly);
    rms[a] = std::sqrt(std::max(eig.eigenvalues()[0], 0.0));
  });
  // The fitted plane absorbs 3 of the offsets' degrees of freedom.
  s.sigma = median(rms) * std::sqrt(double(fit) / double(fit - 3));
  if (both) {
    const double sc = median(clipped_rms) * std::sqrt(double(fit) / double(fit - 3));
    s.sheet_ratio = sc > 0 ? s.sigma / sc : 0.0;
    if (s.sheet_ratio > sheets) s.sigma = sc;
  }
  s.reach = median(reach);
  const double r = s.reach > 0 ? s.sigma / s.reach : 0.0;
  if (ratio > 0 && r > ratio) s.k = std::max(k, int(std::min(double(k) * (r / ratio) * (r / ratio), double(max_k))));
  return s;
}

}  // namespace primrecon
