// SPDX-License-Identifier: GPL-3.0-or-later
#include "denoise/pull.hpp"

#include "core/parallel.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace primrecon::detail {

namespace {

// Robust scale of a sample: 1.4826 × median |value| (reorders v).
double robust_scale(std::vector<double>& v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
  return 1.4826 * v[v.size() / 2];
}

}  // namespace


// Trust fades out where the patch's robust fit error exceeds what its local noise explains (a
// primitive approximating a free-form surface, paper §3.8). Local noise: each point's offset along
// its normal from the mean of its filtered neighbourhood (curvature adds r²/2R, negligible at
// r = 2δ), × √(K/(K+1)) for the noise of the mean itself. Both scales are robust so that the few
// mislabelled points of a real segmentation near patch borders do not decide a whole patch's trust.
PatchTrust patch_trust(const std::vector<int>& seg, const std::vector<char>& feature, const std::vector<Vec3>& pts,
                       const std::vector<Vec3>& nrm, const std::vector<int>& offsets, const std::vector<int>& nbr,
                       std::span<const Primitive> prims, double delta, const DenoiseParams& prm) {
  const std::size_t m = pts.size(), np = prims.size();
  std::vector<std::vector<double>> local(np), fit(np);
  for (std::size_t i = 0; i < m; ++i) {
    const int s = seg[i];
    const int K = offsets[i + 1] - offsets[i];
    if (s < 0 || std::size_t(s) >= np || K < 3 || feature[i]) continue;
    Vec3 c = Vec3::Zero();
    for (int k = offsets[i]; k < offsets[i + 1]; ++k) c += pts[nbr[k]];
    c /= double(K);
    const double d = signed_distance(prims[std::size_t(s)], pts[i]);
    if (!std::isfinite(d)) continue;
    local[s].push_back(std::abs((pts[i] - c).dot(nrm[i])) * std::sqrt(double(K) / double(K + 1)));
    fit[s].push_back(std::abs(d));
  }
  const double floor = 1e-4 * delta;  // noise-free input: both scales are ~0, the ratio means nothing
  const double hi = prm.primitive_max_fit_ratio, lo = 0.5 * (1.0 + hi);
  PatchTrust t;
  t.trust.assign(np, 0.0), t.rms.assign(np, 0.0), t.noise.assign(np, 0.0);
  double ratio_sum = 0, ratio_n = 0;
  for (std::size_t s = 0; s < np; ++s) {
    if (fit[s].size() < 10) continue;
    const double n_s = double(fit[s].size());
    t.rms[s] = robust_scale(fit[s]);
    t.noise[s] = robust_scale(local[s]);
    const double ratio = (t.rms[s] + floor) / (t.noise[s] + floor);
    t.trust[s] = hi > lo ? std::clamp((hi - ratio) / (hi - lo), 0.0, 1.0) : double(ratio <= hi);
    ratio_sum += ratio * n_s, ratio_n += n_s;
  }
  t.mean_ratio = ratio_n > 0 ? ratio_sum / ratio_n : 0.0;
  return t;
}

// The GA can only place a border between two faces within the noise, and leaves some points
// unassigned there: such a point, pulled onto its own primitive, lands on that primitive's
// extension past the edge, off the part (on box at 0.5% noise, 50k points, these were 70% of the
// points left farther than τ = 0.005). Each point (unassigned ones too) may take the primitive of
// a trusted patch within `relabel_radius` that meets its own at a sharp angle: the closest
// primitive whose projection lies on the part (see the loop), within the inlier distance. Its
// normal becomes that primitive's, signed like the nearest point of that patch. Decisions read
// the input labels only: order-independent.
std::size_t relabel_to_closest_primitive(Context& ctx, const KdTree& tree, const std::vector<Vec3>& pts,
                                         std::vector<Vec3>& nrm, std::vector<int>& seg,
                                         const std::vector<char>& feature, std::span<const Primitive> prims,
                                         const PatchTrust& t, double delta, const DenoiseParams& prm) {
  if (prm.relabel_radius <= 0) return 0;
  const std::size_t m = pts.size(), np = prims.size();
  const double floor = 1e-4 * delta;
  const double cos_sharp = std::cos(prm.relabel_min_angle_deg * std::numbers::pi / 180.0);
  std::vector<int> new_seg = seg;
  std::vector<Vec3> new_nrm = nrm;
  parallel_for(ctx, m, [&](std::size_t i) {
    if (feature[i]) return;
    std::vector<int> idx;
    tree.radius(pts[i], prm.relabel_radius * delta, idx);
    const int own = seg[i];
    // Candidates: the own patch and the trusted patches among the neighbours, each with its
    // neighbours (the point itself left out: its label is what is in question).
    // Only across a sharp border: between tangent patches (a free-form face cut into several
    // approximating primitives) either primitive is within the noise and switching only adds
    // the other one's approximation error.
    std::vector<int> cand;
    const bool has_own = own >= 0 && std::size_t(own) < np;
    const Vec3 n_own = has_own ? normal_at(prims[std::size_t(own)], pts[i]) : Vec3::Zero();
    if (has_own) cand.push_back(own);
    for (int j : idx) {
      const int c = seg[std::size_t(j)];
      if (c >= 0 && std::size_t(c) < np && !feature[std::size_t(j)] && t.trust[std::size_t(c)] > 0 &&
          std::find(cand.begin(), cand.end(), c) == cand.end() &&
          (!has_own || std::abs(normal_at(prims[std::size_t(c)], pts[i]).dot(n_own)) <= cos_sharp))
        cand.push_back(c);
    }
    if (cand.size() < 2 && own >= 0) return;
    // A projection onto c is valid when it lies on the same side of every other candidate c' as
    // c's own points here: past an edge, c's primitive continues off the part (convex edge: the
    // patch's points are inside c', the extension outside; concave: the reverse). Among the
    // valid ones, the closest within the inlier distance wins.
    int best = -1, sign_from = -1;
    double d_best = std::numeric_limits<double>::infinity();
    for (int c : cand) {
      const Primitive& P = prims[std::size_t(c)];
      const double d = std::abs(signed_distance(P, pts[i]));
      if (!(d < d_best) || (c != own && d > prm.primitive_inlier_rms * t.rms[std::size_t(c)] + floor)) continue;
      const Vec3 q = project(P, pts[i]);
      bool valid = q.allFinite();
      int first = -1;
      for (int c2 : cand) {
        if (c2 == c || !valid) continue;
        const Primitive& P2 = prims[std::size_t(c2)];
        double side = 0;
        for (int j : idx)
          if (seg[std::size_t(j)] == c && std::size_t(j) != i) side += signed_distance(P2, pts[std::size_t(j)]);
        const double dq = signed_distance(P2, q);
        if (side * dq < 0 && std::abs(dq) > 0.1 * delta) valid = false;
      }
      for (int j : idx)
        if (seg[std::size_t(j)] == c && std::size_t(j) != i) {
          first = j;
          break;
        }
      if (valid) best = c, d_best = d, sign_from = first;
    }
    if (best < 0 || best == own || sign_from < 0) return;
    Vec3 nb = normal_at(prims[std::size_t(best)], pts[i]);
    if (!nb.allFinite()) return;
    if (nb.dot(nrm[std::size_t(sign_from)]) < 0) nb = -nb;
    new_seg[i] = best;
    new_nrm[i] = nb;
  });
  std::size_t changed = 0;
  for (std::size_t i = 0; i < m; ++i) changed += new_seg[i] != seg[i];
  seg.swap(new_seg);
  nrm.swap(new_nrm);
  return changed;
}

// The pull of our extended eq. (3.1): λ_i (x_i − t_i)², t_i the move along n_i that lands on the
// primitive, corrected by the primitive's local bias. Stage 2 fits each primitive to thousands of
// points, so where the primitive is the true surface it is far less noisy than any 2δ
// neighbourhood average (at 1% noise the filtered neighbourhood alone leaves precision at 0.87).
// Where it only approximates the surface (a plane or cylinder over a gently curved free-form
// face: the trust test cannot see an approximation error below the noise, yet τ is below the
// noise), its distance to the patch's points is biased, smoothly along the patch: a weighted
// linear fit of the residuals of the patch's points within `bias_radius` estimates that bias at
// the point, and the target is the primitive shifted by it. The bias is soft-thresholded by
// `bias_threshold` standard errors, so that a true primitive (bias ≈ 0 ± noise/√K) stays exact.
// Points farther than `primitive_inlier_rms` robust scales from the corrected surface and
// feature points get no pull.
std::vector<double> primitive_pull(Context& ctx, const KdTree& tree, const std::vector<int>& seg,
                                   const std::vector<char>& feature, const std::vector<int>& offsets,
                                   const std::vector<Vec3>& pts,
                                   const std::vector<Vec3>& nrm, std::span<const Primitive> prims,
                                   const PatchTrust& t, double delta, const DenoiseParams& prm,
                                   std::vector<double>& target, std::vector<double>& bias_out,
                                   DenoiseResult::Diagnostics& diag) {
  const std::size_t m = pts.size(), np = prims.size();
  std::vector<double> pull(m, 0.0);
  target.assign(m, 0.0);
  bias_out.assign(m, 0.0);
  if (prm.primitive_weight <= 0 || np == 0) return pull;
  const double floor = 1e-4 * delta;
  std::vector<double> r(m, std::numeric_limits<double>::quiet_NaN());
  // Points with fewer than 3 filtered neighbours are not pulled (their local noise is unknown).
  parallel_for(ctx, m, [&](std::size_t i) {
    if (seg[i] >= 0 && std::size_t(seg[i]) < np && !feature[i] && offsets[i + 1] - offsets[i] >= 3)
      r[i] = signed_distance(prims[std::size_t(seg[i])], pts[i]);
  });
  std::vector<double> bias(m, 0.0), confidence(m, 1.0);
  std::vector<char> has_bias(m, 0);
  const double R = prm.bias_radius * delta, h2 = 2 * 0.25 * R * R;  // Gaussian weights, σ = R / 2
  parallel_for(ctx, m, [&](std::size_t i) {
    const int s = seg[i];
    // Untrusted patches too: the pipeline's projection judges patches by another scale and must
    // know where any primitive is off the points.
    if (R <= 0 || !std::isfinite(r[i])) return;
    std::vector<int> idx;
    std::vector<double> d2;
    // Selected and weighted by the distance in the tangent plane: a 3D ball (or 3D weights) holds
    // more of the neighbours on the point's own side of the surface, which biases the intercept
    // towards the point's own noise (its variance was 2x the stated standard error on a noisy
    // plane, so 15% of a true primitive's points read as biased instead of 4.6%).
    tree.radius(pts[i], 1.25 * R, idx, &d2);
    Vec3 t1 = nrm[i].unitOrthogonal(), t2 = nrm[i].cross(t1);
    // A polynomial of degree `bias_degree` in the tangent coordinates: degree 1 so that a one-sided
    // neighbourhood at a patch border still estimates the bias at the point, degree 2 so that a
    // residual field that curves within R (a plane over a free-form face) is not averaged flat.
    const int nb = prm.bias_degree >= 2 ? 6 : prm.bias_degree == 1 ? 3 : 1;
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(nb, nb), B = Eigen::MatrixXd::Zero(nb, nb);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(nb), u(nb);
    // The patch's neighbours within R in the tangent plane, with weight and tangent coordinates.
    struct Near {
      std::size_t j;
      double w, x, y;
    };
    std::vector<Near> near;
    for (std::size_t c = 0; c < idx.size(); ++c) {
      const std::size_t j = std::size_t(idx[c]);
      if (seg[j] != s || !std::isfinite(r[j])) continue;
      const Vec3 d = pts[j] - pts[i];
      const double dn = d.dot(nrm[i]), d2t = d2[c] - dn * dn;
      if (d2t > R * R) continue;
      near.push_back({j, std::exp(-d2t / h2), d.dot(t1) / R, d.dot(t2) / R});
    }
    const auto set_basis = [&](const Near& q) {
      u[0] = 1.0;
      if (nb >= 3) u[1] = q.x, u[2] = q.y;
      if (nb >= 6) u[3] = q.x * q.x, u[4] = q.x * q.y, u[5] = q.y * q.y;
    };
    double sw = 0, sw2 = 0, swr = 0;
    for (const Near& q : near) {
      set_basis(q);
      const double w = q.w;
      A.noalias() += w * u * u.transpose();
      B.noalias() += w * w * u * u.transpose();
      b += w * r[q.j] * u;
      sw += w, sw2 += w * w, swr += w * r[q.j];
    }
    const int K = int(near.size());
    if (K < 2 * nb + 4) return;
    has_bias[i] = 1;
    // The plain weighted mean when the polynomial is ill-conditioned. The standard error is the
    // weighted least squares one, σ √((A⁻¹ B A⁻¹)₀₀): at a border the extrapolated intercept is
    // several times noisier than a mean. σ is the patch's robust fit scale (the local noise
    // estimate runs ~30% low at 1% noise, which made pure noise look like bias).
    double sigma = t.rms[std::size_t(s)];
    Eigen::VectorXd coef = Eigen::VectorXd::Zero(nb);
    coef[0] = swr / sw;
    double se_factor = std::sqrt(sw2) / sw;
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(A);
    if (nb > 1 && ldlt.info() == Eigen::Success && ldlt.rcond() > 1e-4) {
      coef = ldlt.solve(b);
      const Eigen::MatrixXd Ainv = ldlt.solve(Eigen::MatrixXd::Identity(nb, nb));
      se_factor = std::sqrt(std::max(0.0, (Ainv * B * Ainv)(0, 0)));
    }
    if (prm.bias_local_sigma) {
      // The scatter of the residuals about the local fit: where a primitive only approximates the
      // surface, the patch's fit scale includes that approximation error and would hide the bias.
      double swe = 0;
      for (const Near& q : near) {
        set_basis(q);
        const double e = r[q.j] - u.dot(coef);
        swe += q.w * e * e;
      }
      sigma = std::sqrt(swe / sw * double(K) / double(K - nb));
    }
    const double a = coef[0], se = sigma * se_factor;
    const double shrink = std::max(0.0, std::abs(a) - prm.bias_threshold * se);
    bias[i] = std::copysign(shrink, a);
    // A significant bias means the primitive is not the surface here and the shifted target carries
    // the fit's own noise: weaken the pull, so that eq. (3.1)'s neighbourhood term shares the work.
    if (shrink > 0) confidence[i] = std::pow(prm.bias_threshold * se / std::abs(a), prm.bias_pull_exponent);
  });
  double bias_sum = 0;
  for (std::size_t i = 0; i < m; ++i) {
    const int s = seg[i];
    if (!std::isfinite(r[i])) continue;  // unassigned (s = -1), feature, or too few neighbours
    // With a local bias estimate, the corrected primitive is a local fit of the points, trusted
    // at least `bias_min_trust` whatever the patch's overall fit.
    const double trust = has_bias[i] ? std::max(t.trust[std::size_t(s)], prm.bias_min_trust) : t.trust[std::size_t(s)];
    if (trust <= 0) continue;
    const double resid = r[i] - bias[i];
    if (std::abs(resid) > prm.primitive_inlier_rms * t.rms[std::size_t(s)] + floor) continue;
    // Signed along n_i: flip when n_i points to the primitive's inside.
    const double flip = normal_at(prims[std::size_t(s)], pts[i]).dot(nrm[i]) < 0 ? -1.0 : 1.0;
    pull[i] = prm.primitive_weight * trust * confidence[i];
    target[i] = -resid * flip / delta;
    bias_sum += std::abs(bias[i]);
    ++diag.pulled;
  }
  diag.mean_abs_bias = diag.pulled ? bias_sum / double(diag.pulled) : 0.0;
  bias_out = std::move(bias);
  return pull;
}

}  // namespace primrecon::detail
