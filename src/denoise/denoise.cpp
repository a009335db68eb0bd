// SPDX-License-Identifier: GPL-3.0-or-later
#include "denoise/denoise.hpp"

#include "core/errors.hpp"
#include "core/parallel.hpp"
#include "spatial/kdtree.hpp"

#include <Eigen/Eigenvalues>
#include <LBFGSB.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>
#include <numeric>

namespace primrecon {

void DenoiseParams::visit(ParamVisitor& v) {
  v.field("xi", xi, "fidelity weight xi of equation (3.1), delta-normalised (dimensionless)");
  v.field("radius", radius, "neighbourhood radius r (x delta)");
  v.field("max_normal_angle_deg", max_normal_angle_deg, "neighbours with normals farther apart are ignored (degrees)");
  v.field("max_displacement", max_displacement, "bound on the move along the normal (x delta)");
  v.field("max_displacement_rms", max_displacement_rms, "or this multiple of the patch RMS, if larger");
  v.field("max_iterations", max_iterations, "L-BFGS-B iterations");
  v.field("optimize_normals", optimize_normals, "re-estimate normals from the denoised neighbourhoods");
  v.field("max_normal_change_deg", max_normal_change_deg, "largest accepted normal change (degrees)");
  v.field("outlier_k", outlier_k, "neighbours of the outlier score");
  v.field("outlier_sigma", outlier_sigma, "outlier when score > mean + this x stddev ...");
  v.field("outlier_ratio", outlier_ratio, "... and > this x median score; 0 = keep every point");
  v.field("primitive_weight", primitive_weight, "weight of the pull towards the patch's primitive (0 = paper's eq. 3.1)");
  v.field("primitive_max_fit_ratio", primitive_max_fit_ratio,
          "no pull once a patch's RMS exceeds this multiple of its local noise");
  v.field("primitive_inlier_rms", primitive_inlier_rms, "points farther from their primitive than this x patch RMS are not pulled");
  v.field("relabel_radius", relabel_radius, "points take the closest trusted primitive among the patches within this "
                                            "radius (x delta; 0 = keep the input labels)");
  v.field("relabel_min_angle_deg", relabel_min_angle_deg, "only across borders whose primitives' normals differ by "
                                                          "at least this (degrees)");
  v.field("bias_radius", bias_radius, "radius of the local fit of a primitive's bias (x delta; 0 = no correction)");
  v.field("bias_degree", bias_degree, "degree of the local polynomial fit of the bias (0 = weighted mean, 1, 2)");
  v.field("bias_local_sigma", bias_local_sigma, "standard error of the bias from the local fit's residuals (else the patch's fit scale)");
  v.field("bias_min_trust", bias_min_trust, "pull weight of the bias-corrected primitive of a patch the fit test does not trust (0 = none)");
  v.field("bias_threshold", bias_threshold, "bias below this many standard errors is taken as noise");
  v.field("bias_pull_exponent", bias_pull_exponent, "a significant bias weakens the pull by (threshold x se / |bias|)^this");
  v.field("delta", delta, "average spacing (length); 0 = computed from the points");
}

namespace detail {

void DenoiseObjective::prepare() {
  const std::size_t m = p.size();
  in_offsets.assign(m + 1, 0);
  for (int j : nbr) ++in_offsets[std::size_t(j) + 1];
  for (std::size_t j = 0; j < m; ++j) in_offsets[j + 1] += in_offsets[j];
  in_owner.resize(nbr.size());
  std::vector<int> fill(in_offsets.begin(), in_offsets.end() - 1);
  for (std::size_t i = 0; i < m; ++i)
    for (int k = offsets[i]; k < offsets[i + 1]; ++k) in_owner[std::size_t(fill[std::size_t(nbr[k])]++)] = int(i);
  q.resize(m);
  v.resize(m);
  f.resize(m);
  gself.resize(m);
}

double DenoiseObjective::operator()(Context& ctx, const std::vector<double>& x, std::vector<double>& grad) {
  const std::size_t m = p.size();
  assert(in_offsets.size() == m + 1 && "DenoiseObjective::prepare() not called");
  parallel_for(ctx, m, [&](std::size_t i) { q[i] = p[i] + x[i] * n[i]; });
  parallel_for(ctx, m, [&](std::size_t i) {
    Vec3 vi = Vec3::Zero(), dsum = Vec3::Zero();
    double ssum = 0;
    for (int k = offsets[i]; k < offsets[i + 1]; ++k) {
      const Vec3 d = q[i] - q[nbr[k]];
      const double s = d.dot(n[i]);
      vi += s * d;
      dsum += d;
      ssum += s;
    }
    v[i] = vi;
    const double pull = lambda.empty() ? 0.0 : lambda[i], off = pull > 0 ? x[i] - target[i] : 0.0;
    f[i] = w[i] * vi.squaredNorm() + xi[i] * x[i] * x[i] + pull * off * off;
    gself[i] = 2 * w[i] * (ssum * vi.dot(n[i]) + vi.dot(dsum)) + 2 * xi[i] * x[i] + 2 * pull * off;
  });
  grad.resize(m);
  parallel_for(ctx, m, [&](std::size_t j) {
    double g = gself[j];
    for (int t = in_offsets[j]; t < in_offsets[j + 1]; ++t) {
      const int i = in_owner[t];
      const Vec3 d = q[i] - q[j];
      const double s = d.dot(n[i]);
      g -= 2 * w[i] * (n[j].dot(n[i]) * v[i].dot(d) + s * v[i].dot(n[j]));
    }
    grad[j] = g;
  });
  return std::accumulate(f.begin(), f.end(), 0.0);
}

}  // namespace detail

namespace {

// Smallest-eigenvalue eigenvector of M = Σ (p_i − p_j)(p_i − p_j)ᵀ over the filtered neighbourhood.
Vec3 flattest_direction(const std::vector<Vec3>& p, std::size_t i, const std::vector<int>& offsets,
                        const std::vector<int>& nbr) {
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  for (int k = offsets[i]; k < offsets[i + 1]; ++k) {
    const Vec3 d = p[i] - p[nbr[k]];
    M += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(M);
  return es.eigenvectors().col(0);
}

std::vector<int> find_outliers(Context& ctx, const DenoiseInput& in, const DenoiseParams& prm) {
  const std::size_t n = in.points.size();
  if (prm.outlier_ratio <= 0 || n < std::size_t(prm.outlier_k) + 2) return {};
  const KdTree tree(std::vector<Vec3>(in.points.begin(), in.points.end()));
  const KnnTable t = tree.knn_self(ctx, prm.outlier_k);
  std::vector<double> score(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    double s = 0;
    for (int c = 0; c < t.k; ++c) s += std::sqrt(t.row_sq_distance(i)[c]);
    score[i] = s / t.k;
  }
  double mean = 0, var = 0;
  for (double s : score) mean += s;
  mean /= double(n);
  for (double s : score) var += (s - mean) * (s - mean);
  const double sd = std::sqrt(var / double(n));
  std::vector<double> sorted = score;
  std::nth_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(n / 2), sorted.end());
  const double cut = std::max(mean + prm.outlier_sigma * sd, prm.outlier_ratio * sorted[n / 2]);
  std::vector<int> out;
  for (std::size_t i = 0; i < n; ++i)
    if (score[i] > cut && (in.is_feature.empty() || !in.is_feature[i])) out.push_back(int(i));
  return out;
}

// Filtered neighbourhoods (radius r, neighbours whose normals are within the angle), as a CSR.
void filtered_neighbourhoods(Context& ctx, const KdTree& tree, const std::vector<Vec3>& pts,
                             const std::vector<Vec3>& nrm, const DenoiseParams& prm, double delta,
                             std::vector<int>& offsets, std::vector<int>& nbr) {
  const std::size_t m = pts.size();
  const double cos_max = std::cos(prm.max_normal_angle_deg * std::numbers::pi / 180.0);
  std::vector<std::vector<int>> lists(m);
  parallel_for(ctx, m, [&](std::size_t i) {
    std::vector<int> idx;
    tree.radius(pts[i], prm.radius * delta, idx);
    std::sort(idx.begin(), idx.end());  // radius() orders by distance; ties would depend on the tree
    for (int j : idx)
      if (std::size_t(j) != i && nrm[i].dot(nrm[j]) >= cos_max) lists[i].push_back(j);
  });
  offsets.assign(m + 1, 0);
  for (std::size_t i = 0; i < m; ++i) offsets[i + 1] = offsets[i] + int(lists[i].size());
  nbr.clear();
  nbr.reserve(std::size_t(offsets[m]));
  for (auto& l : lists) nbr.insert(nbr.end(), l.begin(), l.end());
}

// Robust scale of a sample: 1.4826 × median |value| (reorders v).
double robust_scale(std::vector<double>& v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
  return 1.4826 * v[v.size() / 2];
}

// How far each patch's primitive is trusted, for the pull of our extended eq. (3.1).
struct PatchTrust {
  std::vector<double> trust;  // per segment, in [0, 1]
  std::vector<double> rms;    // per segment: robust fit scale (1.4826 × median |distance to the primitive|)
  std::vector<double> noise;  // per segment: robust local noise (offsets from the filtered neighbourhoods' means)
  double mean_ratio = 0;      // rms / noise averaged over the points of patches
};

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
    double sw = 0, sw2 = 0, swr = 0;
    int K = 0;
    for (std::size_t c = 0; c < idx.size(); ++c) {
      const std::size_t j = std::size_t(idx[c]);
      if (seg[j] != s || !std::isfinite(r[j])) continue;
      const Vec3 d = pts[j] - pts[i];
      const double dn = d.dot(nrm[i]), d2t = d2[c] - dn * dn;
      if (d2t > R * R) continue;
      const double w = std::exp(-d2t / h2);
      const double x = d.dot(t1) / R, y = d.dot(t2) / R;
      u[0] = 1.0;
      if (nb >= 3) u[1] = x, u[2] = y;
      if (nb >= 6) u[3] = x * x, u[4] = x * y, u[5] = y * y;
      A.noalias() += w * u * u.transpose();
      B.noalias() += w * w * u * u.transpose();
      b += w * r[j] * u;
      sw += w, sw2 += w * w, swr += w * r[j];
      ++K;
    }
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
      for (std::size_t c = 0; c < idx.size(); ++c) {
        const std::size_t j = std::size_t(idx[c]);
        if (seg[j] != s || !std::isfinite(r[j])) continue;
        const Vec3 d = pts[j] - pts[i];
        const double dn = d.dot(nrm[i]), d2t = d2[c] - dn * dn;
        if (d2t > R * R) continue;
        const double x = d.dot(t1) / R, y = d.dot(t2) / R;
        u[0] = 1.0;
        if (nb >= 3) u[1] = x, u[2] = y;
        if (nb >= 6) u[3] = x * x, u[4] = x * y, u[5] = y * y;
        const double e = r[j] - u.dot(coef);
        swe += std::exp(-d2t / h2) * e * e;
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
    // With a local bias estimate, the corrected primitive is a local fit of the points, trusted
    // at least `bias_min_trust` whatever the patch's overall fit.
    const double trust = has_bias[i] ? std::max(t.trust[std::size_t(s)], prm.bias_min_trust) : t.trust[std::size_t(s)];
    if (!std::isfinite(r[i]) || trust <= 0) continue;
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

}  // namespace

void validate(const DenoiseParams& prm) {
  if (prm.radius <= 0 || prm.max_iterations < 0 || prm.xi < 0) throw UsageError("denoise: radius must be > 0, xi and max_iterations >= 0");
  if (!(prm.relabel_radius >= 0) || !(prm.bias_radius >= 0))
    throw UsageError("denoise: relabel_radius and bias_radius must be >= 0 (0 = off)");
  if (prm.bias_degree < 0 || prm.bias_degree > 2) throw UsageError("denoise: bias_degree must be 0, 1 or 2");
  if (!(prm.bias_min_trust >= 0 && prm.bias_min_trust <= 1)) throw UsageError("denoise: bias_min_trust must be in [0, 1]");
}

DenoiseResult denoise(Context& ctx, const DenoiseInput& in, const DenoiseParams& prm) {
  const std::size_t n0 = in.points.size();
  if (in.normals.size() != n0) throw InputError("denoise: need one normal per point");
  if (!in.segment.empty() && in.segment.size() != n0) throw InputError("denoise: need one segment id per point");
  if (!in.is_feature.empty() && in.is_feature.size() != n0) throw InputError("denoise: need one feature flag per point");
  if (n0 < 3) throw InputError("denoise: need at least 3 points, got " + std::to_string(n0));
  for (std::size_t i = 0; i < n0; ++i)
    if (!in.points[i].allFinite() || !in.normals[i].allFinite())
      throw InputError("denoise: point " + std::to_string(i) + " has a non-finite coordinate or normal");
  validate(prm);
  ProgressScope progress(ctx, "denoise", 4);

  DenoiseResult res;
  res.removed = find_outliers(ctx, in, prm);
  res.diagnostics.outliers = res.removed.size();
  std::vector<bool> keep(n0, true);
  for (int i : res.removed) keep[i] = false;
  for (std::size_t i = 0; i < n0; ++i)
    if (keep[i]) res.index.push_back(int(i));
  const std::size_t m = res.index.size();
  std::vector<Vec3> pts(m), nrm(m);
  for (std::size_t k = 0; k < m; ++k) pts[k] = in.points[res.index[k]], nrm[k] = in.normals[res.index[k]].normalized();
  progress.advance();

  const double delta = prm.delta > 0 ? prm.delta : average_spacing(ctx, pts);
  res.diagnostics.delta = delta;
  if (!(delta > 0)) throw InputError("denoise: all points coincide");

  // Filtered neighbourhoods (radius r, normals within the angle), as a CSR.
  const KdTree tree(pts);
  detail::DenoiseObjective obj;
  filtered_neighbourhoods(ctx, tree, pts, nrm, prm, delta, obj.offsets, obj.nbr);
  progress.advance();

  std::vector<int> seg(m, -1);
  std::vector<char> feature(m, 0);
  for (std::size_t k = 0; k < m; ++k) {
    if (!in.segment.empty()) seg[k] = in.segment[res.index[k]];
    if (!in.is_feature.empty()) feature[k] = in.is_feature[res.index[k]] != 0;
  }
  int nseg = 0;
  for (int s : seg) nseg = std::max(nseg, s + 1);
  std::vector<double> pull(m, 0.0);
  obj.target.assign(m, 0.0);
  if (prm.primitive_weight > 0 && !in.primitives.empty() && !in.segment.empty()) {
    const auto prims = in.primitives.first(std::min(std::size_t(nseg), in.primitives.size()));
    const PatchTrust trust = patch_trust(seg, feature, pts, nrm, obj.offsets, obj.nbr, prims, delta, prm);
    res.diagnostics.mean_fit_ratio = trust.mean_ratio;
    res.diagnostics.relabelled = relabel_to_closest_primitive(ctx, tree, pts, nrm, seg, feature, prims, trust, delta, prm);
    if (res.diagnostics.relabelled > 0) filtered_neighbourhoods(ctx, tree, pts, nrm, prm, delta, obj.offsets, obj.nbr);
    pull = primitive_pull(ctx, tree, seg, feature, obj.offsets, pts, nrm, prims, trust, delta, prm, obj.target,
                          res.bias, res.diagnostics);
  }
  if (res.bias.empty()) res.bias.assign(m, 0.0);
  res.diagnostics.mean_neighbours = double(obj.nbr.size()) / double(m);

  // Per-patch fitting quality: ξ_i = ξ · (global mean squared error) / (patch mean squared error).
  const auto seg_of = [&](std::size_t k) { return seg[k]; };
  std::vector<double> mse(nseg, 0.0), count(nseg, 0.0);
  for (int s = 0; s < nseg; ++s) {
    if (s < int(in.segment_rms.size())) mse[s] = in.segment_rms[s] * in.segment_rms[s];
    if (s < int(in.segment_points.size())) count[s] = in.segment_points[s];
  }
  if (in.segment_points.empty())
    for (std::size_t k = 0; k < m; ++k)
      if (seg_of(k) >= 0) count[seg_of(k)] += 1;
  double total_err = 0, total_pts = 0;
  for (int s = 0; s < nseg; ++s)
    if (mse[s] > 0) total_err += mse[s] * count[s], total_pts += count[s];
  const double global_mse = total_pts > 0 ? total_err / total_pts : 0.0;

  const double r_norm = prm.radius;  // r / δ
  obj.p.resize(m);
  obj.n = nrm;
  obj.w.resize(m);
  obj.xi.resize(m);
  Eigen::VectorXd lb(m), ub(m);
  for (std::size_t i = 0; i < m; ++i) {
    obj.p[i] = pts[i] / delta;
    const double K = obj.offsets[i + 1] - obj.offsets[i];
    obj.w[i] = K > 0 ? 1.0 / (K * K * r_norm * r_norm) : 0.0;
    const int s = seg_of(i);
    double ratio = 1.0, rms = 0.0;
    if (s >= 0 && mse[s] > 0 && global_mse > 0) {
      ratio = std::clamp(global_mse / mse[s], 0.01, 100.0);
      rms = std::sqrt(mse[s]);
    }
    obj.xi[i] = prm.xi * ratio;
    const double bound = std::max(prm.max_displacement, prm.max_displacement_rms * rms / delta);
    const bool fixed = feature[i];
    lb[i] = fixed ? 0.0 : -bound;
    ub[i] = fixed ? 0.0 : bound;
    if (!fixed && pull[i] > 0) obj.target[i] = std::clamp(obj.target[i], -bound, bound);
  }
  obj.lambda = pull;
  res.pull = pull;
  obj.prepare();

  // Eq. (3.1) with L-BFGS-B; the best iterate is kept if the line search gives up.
  Eigen::VectorXd x = Eigen::VectorXd::Zero(Eigen::Index(m));
  Eigen::VectorXd best_x = x;
  double best_f = std::numeric_limits<double>::infinity();
  std::vector<double> xs(m), g(m);
  auto fun = [&](const Eigen::VectorXd& xv, Eigen::VectorXd& gv) {
    std::copy(xv.data(), xv.data() + m, xs.begin());
    const double f = obj(ctx, xs, g);
    std::copy(g.begin(), g.end(), gv.data());
    if (f < best_f) best_f = f, best_x = xv;
    ctx.report("denoise", 0.5);
    return f;
  };
  {
    Eigen::VectorXd g0(m);
    res.diagnostics.objective_before = fun(x, g0);
  }
  if (prm.max_iterations > 0 && m > 0) {
    LBFGSpp::LBFGSBParam<double> lp;
    lp.m = 8;
    lp.max_iterations = prm.max_iterations;
    lp.epsilon = 1e-7;
    lp.epsilon_rel = 1e-7;
    lp.past = 1;
    lp.delta = 1e-7;
    lp.max_linesearch = 40;
    LBFGSpp::LBFGSBSolver<double> solver(lp);
    double fx = 0;
    try {
      res.diagnostics.iterations = solver.minimize(fun, x, fx, lb, ub);
    } catch (const Cancelled&) {
      throw;
    } catch (const std::exception&) {
      // Line search failures near the optimum: the best iterate so far is the answer.
    }
  }
  res.diagnostics.objective_after = best_f;
  progress.advance();

  res.points.resize(m);
  res.displacement.resize(m);
  double sum_abs = 0;
  for (std::size_t i = 0; i < m; ++i) {
    res.displacement[i] = best_x[Eigen::Index(i)] * delta;
    res.points[i] = pts[i] + res.displacement[i] * nrm[i];
    sum_abs += std::abs(res.displacement[i]);
  }
  res.diagnostics.mean_abs_displacement = m ? sum_abs / double(m) : 0.0;

  // Second stage: min ‖M_i n_i‖² over unit n_i is the flattest direction of the denoised
  // neighbourhood, oriented like the input normal and trusted only near it.
  res.normals = nrm;
  if (prm.optimize_normals) {
    const double cos_change = std::cos(prm.max_normal_change_deg * std::numbers::pi / 180.0);
    std::vector<char> updated(m, 0);
    parallel_for(ctx, m, [&](std::size_t i) {
      if (!in.is_feature.empty() && in.is_feature[res.index[i]]) return;
      if (obj.offsets[i + 1] - obj.offsets[i] < 3) return;
      Vec3 e = flattest_direction(res.points, i, obj.offsets, obj.nbr);
      if (e.dot(nrm[i]) < 0) e = -e;
      if (e.dot(nrm[i]) >= cos_change) res.normals[i] = e, updated[i] = 1;
    });
    res.diagnostics.normals_updated = std::size_t(std::count(updated.begin(), updated.end(), 1));
  }
  progress.done();
  return res;
}

}  // namespace primrecon
