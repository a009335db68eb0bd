// SPDX-License-Identifier: GPL-3.0-or-later
#include "denoise/denoise.hpp"
#include "denoise/local_fit.hpp"
#include "denoise/pull.hpp"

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
  v.field("freeform_radius", freeform_radius, "radius of the local quadric fit that replaces a primitive the points "
                                              "lie off (x delta; 0 = off)");
  v.field("freeform_threshold", freeform_threshold, "a point whose local fit lies more than this many standard "
                                                    "errors off its primitive goes onto the fit ...");
  v.field("freeform_min_fraction", freeform_min_fraction, "... in patches with at least this fraction of their "
                                                          "points off ...");
  v.field("freeform_min_offset", freeform_min_offset, "... by at least this multiple of the local noise");
  v.field("freeform_min_offset_delta", freeform_min_offset_delta, "... and by at least this multiple of delta (a floor for clean input)");
  v.field("freeform_max_scatter", freeform_max_scatter, "a local fit whose scatter exceeds this multiple of the larger "
                                                        "of its patch's noise scale and median fit is not used, nor any "
                                                        "fit of a patch whose median fit exceeds this x its noise scale (0 = off)");
  v.field("freeform_max_radius", freeform_max_radius, "upper bound on the local fit's radius (x the bounding-box diagonal; 0 = none)");
  v.field("freeform_feature_margin", freeform_feature_margin, "points this close to a feature point do not count "
                                                              "for which patches are off their primitive (x delta)");
  v.field("freeform_move_margin", freeform_move_margin, "points this close to a feature point of a patch on its "
                                                        "primitive are not moved (x delta)");
  v.field("freeform_move_min_interior", freeform_move_min_interior, "a patch with fewer than this fraction of its "
                                                                    "points outside freeform_feature_margin keeps that "
                                                                    "margin for the move (a band)");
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
    tree.radius_unsorted(pts[i], prm.radius * delta, idx);
    std::sort(idx.begin(), idx.end());  // by index: the tree's order would depend on its build
    for (int j : idx)
      if (std::size_t(j) != i && nrm[i].dot(nrm[j]) >= cos_max) lists[i].push_back(j);
  });
  offsets.assign(m + 1, 0);
  for (std::size_t i = 0; i < m; ++i) offsets[i + 1] = offsets[i] + int(lists[i].size());
  nbr.clear();
  nbr.reserve(std::size_t(offsets[m]));
  for (auto& l : lists) nbr.insert(nbr.end(), l.begin(), l.end());
}

}  // namespace

void validate(const DenoiseParams& prm) {
  if (prm.radius <= 0 || prm.max_iterations < 0 || prm.xi < 0) throw UsageError("denoise: radius must be > 0, xi and max_iterations >= 0");
  if (!(prm.relabel_radius >= 0) || !(prm.bias_radius >= 0))
    throw UsageError("denoise: relabel_radius and bias_radius must be >= 0 (0 = off)");
  if (prm.bias_degree < 0 || prm.bias_degree > 2) throw UsageError("denoise: bias_degree must be 0, 1 or 2");
  if (!(prm.bias_min_trust >= 0 && prm.bias_min_trust <= 1)) throw UsageError("denoise: bias_min_trust must be in [0, 1]");
  if (!(prm.freeform_radius >= 0) || !(prm.freeform_threshold > 0))
    throw UsageError("denoise: freeform_radius must be >= 0 (0 = off) and freeform_threshold > 0");
  if (!(prm.freeform_min_fraction >= 0 && prm.freeform_min_fraction <= 1))
    throw UsageError("denoise: freeform_min_fraction must be in [0, 1]");
  if (!(prm.freeform_min_offset >= 0) || !(prm.freeform_feature_margin >= 0) || !(prm.freeform_min_offset_delta >= 0) ||
      !(prm.freeform_move_margin >= 0))
    throw UsageError("denoise: freeform_min_offset, freeform_min_offset_delta, freeform_feature_margin and "
                     "freeform_move_margin must be >= 0");
  if (!(prm.freeform_max_scatter >= 0))
    throw UsageError("denoise: freeform_max_scatter must be >= 0 (0 = off), got " + std::to_string(prm.freeform_max_scatter));
  if (!(prm.freeform_move_min_interior >= 0 && prm.freeform_move_min_interior <= 1))
    throw UsageError("denoise: freeform_move_min_interior must be in [0, 1], got " +
                     std::to_string(prm.freeform_move_min_interior));
  if (!(prm.freeform_max_radius >= 0))
    throw UsageError("denoise: freeform_max_radius must be >= 0 (0 = no cap), got " + std::to_string(prm.freeform_max_radius));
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
  if (!(delta > 0))
    throw InputError("denoise: the points' average spacing is 0: every point has exact duplicates among its "
                     "nearest neighbours (or all points coincide); remove the duplicate points and run again");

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
    const detail::PatchTrust trust = detail::patch_trust(seg, feature, pts, nrm, obj.offsets, obj.nbr, prims, delta, prm);
    res.diagnostics.mean_fit_ratio = trust.mean_ratio;
    res.diagnostics.relabelled = detail::relabel_to_closest_primitive(ctx, tree, pts, nrm, seg, feature, prims, trust, delta, prm);
    if (res.diagnostics.relabelled > 0) filtered_neighbourhoods(ctx, tree, pts, nrm, prm, delta, obj.offsets, obj.nbr);
    pull = detail::primitive_pull(ctx, tree, seg, feature, obj.offsets, pts, nrm, prims, trust, delta, prm, obj.target,
                          res.bias, res.diagnostics);
  }
  if (res.bias.empty()) res.bias.assign(m, 0.0);
  // Points whose local fit lies off their primitive are not pulled onto it; they end on the fit,
  // and their bias (the fit's offset) tells the pipeline's projection to leave them there.
  detail::LocalFit local;
  if (prm.freeform_radius > 0 && !in.primitives.empty() && !in.segment.empty()) {
    const auto prims = in.primitives.first(std::min(std::size_t(nseg), in.primitives.size()));
    local = detail::local_quadric_fit(ctx, tree, pts, nrm, seg, feature, prims, in.segment_rms, delta, prm);
    res.diagnostics.freeform_patches = local.patches;
    res.diagnostics.freeform_fits_rejected = local.rejected_scatter;
    for (std::size_t i = 0; i < m; ++i)
      if (local.off_primitive[i]) pull[i] = 0, res.bias[i] = local.offset[i], ++res.diagnostics.freeform_points;
  }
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
    if (!local.off_primitive.empty() && local.off_primitive[i]) {
      res.points[i] = local.position[i];
      res.displacement[i] = (local.position[i] - pts[i]).dot(nrm[i]);
    }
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
  // A point put on its local fit takes the fit's normal: the primitive's is off by the slope of
  // what it does not fit, and the denoised neighbourhood's is noisier.
  if (!local.off_primitive.empty())
    for (std::size_t i = 0; i < m; ++i)
      if (local.off_primitive[i] && local.normal[i].allFinite()) res.normals[i] = local.normal[i];
  progress.done();
  return res;
}

}  // namespace primrecon
