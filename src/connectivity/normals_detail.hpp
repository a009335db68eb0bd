// Internal to stage 1's normals (normals.cpp, sign_rules.cpp): the weighted plane fit of a
// neighbourhood and the orientation graph. Not part of the library's interface.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/types.hpp"

#include <Eigen/Eigenvalues>

#include <cmath>
#include <cstddef>
#include <vector>

namespace primrecon::normals_detail {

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

inline PlaneFit fit_plane(const std::vector<Vec3>& pts, const int* idx, std::size_t n) {
  return fit_plane(pts, idx, n, [](std::size_t) { return 1.0; });
}

// Symmetric kNN graph in CSR form, neighbours sorted by index (deterministic).
struct Graph {
  std::vector<std::size_t> start;
  std::vector<int> adj;
  std::size_t degree(std::size_t i) const { return start[i + 1] - start[i]; }
};

}  // namespace primrecon::normals_detail
