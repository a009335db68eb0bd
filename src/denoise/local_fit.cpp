// SPDX-License-Identifier: GPL-3.0-or-later
#include "denoise/local_fit.hpp"

#include "core/parallel.hpp"

#include <Eigen/Dense>

#include <cmath>
#include <limits>
#include <numbers>

namespace primrecon::detail {

namespace {

constexpr int nb = 6;  // height field 1, u, v, u², uv, v²
using Vec6 = Eigen::Matrix<double, nb, 1>;
using Mat6 = Eigen::Matrix<double, nb, nb>;

struct PointFit {
  bool ok = false;
  Vec3 position = Vec3::Zero();
  double offset = 0, se = 0;
};

// The fit at point i. Two passes: the second leaves out the neighbours beyond 2.5 σ of the first
// fit (points of the other sheet of a thin wall whose normal was flipped, the other face at an edge).
PointFit fit_point(const KdTree& tree, const std::vector<Vec3>& pts, const std::vector<Vec3>& nrm,
                   const std::vector<char>& feature, const Primitive& prim, std::size_t i, double R, double cos_max) {
  PointFit out;
  std::vector<int> idx;
  tree.radius(pts[i], R, idx);
  const Vec3 n = nrm[i], t1 = n.unitOrthogonal(), t2 = n.cross(t1);
  struct Near {
    double w, h;
    Vec6 u;
  };
  std::vector<Near> near;
  near.reserve(idx.size());
  for (int jj : idx) {
    const auto j = std::size_t(jj);
    if (feature[j] || nrm[j].dot(n) < cos_max) continue;
    const Vec3 d = pts[j] - pts[i];
    const double x = d.dot(t1) / R, y = d.dot(t2) / R;
    Vec6 u;
    u << 1.0, x, y, x * x, x * y, y * y;
    near.push_back({std::exp(-2.0 * (x * x + y * y)), d.dot(n), u});  // Gaussian, σ = R / 2
  }
  Vec6 c = Vec6::Zero();
  double cut = std::numeric_limits<double>::infinity();
  for (int pass = 0; pass < 2; ++pass) {
    const bool last = pass == 1;
    Mat6 A = Mat6::Zero(), B = Mat6::Zero();
    Vec6 b = Vec6::Zero();
    int K = 0;
    for (const Near& q : near) {
      if (std::abs(q.h - q.u.dot(c)) > cut) continue;
      A.selfadjointView<Eigen::Lower>().rankUpdate(q.u, q.w);
      if (last) B.selfadjointView<Eigen::Lower>().rankUpdate(q.u, q.w * q.w);
      b += q.w * q.h * q.u;
      ++K;
    }
    if (K < 3 * nb) return out;
    A = A.selfadjointView<Eigen::Lower>();
    const Eigen::LDLT<Mat6> ldlt(A);
    if (ldlt.info() != Eigen::Success || ldlt.rcond() < 1e-6) return out;
    const Vec6 c_new = ldlt.solve(b);
    double sw = 0, swe = 0;
    for (const Near& q : near) {
      if (std::abs(q.h - q.u.dot(c)) > cut) continue;
      const double e = q.h - q.u.dot(c_new);
      sw += q.w, swe += q.w * e * e;
    }
    c = c_new;
    const double sigma = std::sqrt(swe / sw * double(K) / double(K - nb));
    cut = 2.5 * sigma;
    if (last) {
      B = B.selfadjointView<Eigen::Lower>();
      const Mat6 Ainv = ldlt.solve(Mat6::Identity());
      out.se = sigma * std::sqrt(std::max(0.0, (Ainv * B * Ainv)(0, 0)));
    }
  }
  out.position = pts[i] + c[0] * n;
  out.offset = signed_distance(prim, out.position);
  out.ok = out.position.allFinite() && std::isfinite(out.offset) && std::isfinite(out.se);
  return out;
}

}  // namespace

// Why a separate fit and not the primitive's bias (pull.cpp): the bias fit reads only the patch's
// own points, so where the GA cut one free-form face into several tangent patches it extrapolates
// at every border, and its shrunken, weakened correction left freeform at precision 0.915 against
// bilateral smoothing's 0.982. Across tangent borders the normal filter keeps the neighbourhood
// on one face, and at a sharp edge on one side of it.
//
// A true primitive has off points at the test's false-positive rate (about 5% at 2 standard
// errors), and moving them onto their noisier fit roughens its face: on box at 0.5% noise that
// took the mesh's sharp-edge F1 from 0.98 to 0.74. A primitive over a free-form face is off along
// whole regions, so only patches with enough of their points off keep the flags. Which patches
// those are is decided on every 4th point first, so that a part of true primitives pays a quarter.
LocalFit local_quadric_fit(Context& ctx, const KdTree& tree, const std::vector<Vec3>& pts,
                           const std::vector<Vec3>& nrm, const std::vector<int>& seg,
                           const std::vector<char>& feature, std::span<const Primitive> prims, double delta,
                           const DenoiseParams& prm) {
  const std::size_t m = pts.size(), np = prims.size();
  LocalFit out;
  out.off_primitive.assign(m, 0);
  out.position = pts;
  out.offset.assign(m, 0.0);
  const double R = prm.freeform_radius * delta;
  if (R <= 0) return out;
  const double cos_max = std::cos(prm.max_normal_angle_deg * std::numbers::pi / 180.0);
  auto eligible = [&](std::size_t i) { return !feature[i] && seg[i] >= 0 && std::size_t(seg[i]) < np; };
  std::vector<PointFit> fit(m);
  std::vector<char> done(m, 0);
  constexpr std::size_t stride = 4;
  auto fit_all = [&](auto&& wanted) {
    parallel_for(ctx, m, [&](std::size_t i) {
      if (done[i] || !eligible(i) || !wanted(i)) return;
      fit[i] = fit_point(tree, pts, nrm, feature, prims[std::size_t(seg[i])], i, R, cos_max);
      done[i] = 1;
    });
  };
  auto is_off = [&](std::size_t i) { return fit[i].ok && std::abs(fit[i].offset) > prm.freeform_threshold * fit[i].se; };
  fit_all([&](std::size_t i) { return i % stride == 0; });
  std::vector<double> n_fit(np, 0.0), n_off(np, 0.0);
  for (std::size_t i = 0; i < m; i += stride)
    if (done[i] && fit[i].ok) n_fit[std::size_t(seg[i])] += 1, n_off[std::size_t(seg[i])] += is_off(i);
  std::vector<char> approximating(np, 0);
  for (std::size_t s = 0; s < np; ++s) {
    approximating[s] = n_fit[s] > 0 && n_off[s] >= prm.freeform_min_fraction * n_fit[s];
    out.patches += approximating[s];
  }
  fit_all([&](std::size_t i) { return approximating[std::size_t(seg[i])] != 0; });
  for (std::size_t i = 0; i < m; ++i) {
    if (!done[i] || !fit[i].ok) continue;
    ++out.fitted;
    if (!approximating[std::size_t(seg[i])] || !is_off(i)) continue;
    out.off_primitive[i] = 1;
    out.position[i] = fit[i].position;
    out.offset[i] = fit[i].offset;
  }
  return out;
}

}  // namespace primrecon::detail
