// SPDX-License-Identifier: GPL-3.0-or-later
#include "connectivity/noise_scale.hpp"

#include "core/parallel.hpp"
#include "core/statistics.hpp"
#include "spatial/kdtree.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

namespace primrecon {

NoiseScale noise_scale(Context& ctx, const KdTree& tree, const std::vector<Vec3>& points, int k, double ratio,
                       int max_k) {
  NoiseScale s;
  s.k = k;
  constexpr std::size_t kSamples = 2000;
  // Wide enough to span a few σ at the noise where k = 48 fails (50k points, 1%), small enough
  // that a part's curvature adds little (box_hole at 0.5%: σ within 10% of the true one).
  const int fit = std::min<int>(160, int(points.size()));
  if (k >= int(points.size()) || fit < 10) return s;
  const std::size_t m = std::min(points.size(), kSamples);
  std::vector<double> rms(m), reach(m);
  parallel_for(ctx, m, [&](std::size_t a) {
    const Vec3& q = points[a * points.size() / m];
    thread_local std::vector<int> idx;
    thread_local std::vector<double> d2;
    tree.knn(q, std::max(fit, k + 1), idx, d2);  // includes the point itself
    reach[a] = std::sqrt(d2[std::size_t(k)]);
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
  s.reach = median(reach);
  const double r = s.reach > 0 ? s.sigma / s.reach : 0.0;
  if (ratio > 0 && r > ratio) s.k = std::max(k, int(std::min(double(k) * (r / ratio) * (r / ratio), double(max_k))));
  return s;
}

}  // namespace primrecon
