// SPDX-License-Identifier: GPL-3.0-or-later
#include "denoise/local_fit.hpp"

#include "core/parallel.hpp"
#include "core/statistics.hpp"
#include "core/types.hpp"

#include <Eigen/Dense>

#include <algorithm>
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
  Vec3 normal = Vec3::UnitZ();     // the fit's normal there, on the side of the input normal
  double offset = 0, se = 0;
  double sigma = 0;                // scatter of the neighbours about the fit (the local noise)
  Vec3 n = Vec3::UnitZ(), t1 = Vec3::UnitX(), t2 = Vec3::UnitY();  // the fit's frame at the point
  Vec6 c = Vec6::Zero();           // height field coefficients, tangent coordinates / R
};

// Unit normal of the height field c (frame n, t1, t2, coordinates / R) at (x, y).
Vec3 fit_normal(const Vec6& c, const Vec3& n, const Vec3& t1, const Vec3& t2, double x, double y, double R) {
  const double hx = c[1] + 2 * c[3] * x + c[4] * y, hy = c[2] + c[4] * x + 2 * c[5] * y;
  return (n - (hx / R) * t1 - (hy / R) * t2).normalized();
}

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
  out.n = n, out.t1 = t1, out.t2 = t2;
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
      out.sigma = sigma;
    }
  }
  out.c = c;
  out.position = pts[i] + c[0] * n;
  out.normal = fit_normal(c, n, t1, t2, 0, 0, R);
  out.offset = signed_distance(prim, out.position);
  out.ok = out.position.allFinite() && std::isfinite(out.offset) && std::isfinite(out.se);
  return out;
}

// Point j on the fit made at point i (within a few δ of j): along i's fit normal onto i's height
// field at j's tangent coordinates. The offset and the noise scales are i's.
PointFit borrow_fit(const PointFit& f, const Vec3& pi, const Vec3& pj, const Primitive& prim, double R) {
  PointFit out = f;
  const Vec3 d = pj - pi;
  const double x = d.dot(f.t1) / R, y = d.dot(f.t2) / R;
  Vec6 u;
  u << 1.0, x, y, x * x, x * y, y * y;
  out.position = pj + (u.dot(f.c) - d.dot(f.n)) * f.n;
  out.normal = fit_normal(f.c, f.n, f.t1, f.t2, x, y, R);
  out.offset = signed_distance(prim, out.position);
  out.ok = f.ok && out.position.allFinite() && std::isfinite(out.offset);
  return out;
}

// freeform_radius × δ, capped at freeform_max_radius × the bounding-box diagonal.
double fit_radius(const std::vector<Vec3>& pts, double delta, const DenoiseParams& prm) {
  double R = prm.freeform_radius * delta;
  if (prm.freeform_max_radius > 0 && !pts.empty())
    R = std::min(R, prm.freeform_max_radius * bounding_box(pts).diagonal());
  return R;
}

// Per patch: the noise scale a local fit's scatter is compared with, the larger of the patch's
// RMS, the point-weighted median of the patches' RMS (a small patch keeps only the points closest
// to its primitive) and `floor` (clean input). Empty when no RMS is given.
std::vector<double> patch_noise_scale(std::span<const double> patch_rms, const std::vector<int>& seg, std::size_t np,
                                      double floor) {
  if (patch_rms.size() < np || np == 0) return {};
  std::vector<double> count(np, 0.0);
  for (int s : seg)
    if (s >= 0 && std::size_t(s) < np) count[std::size_t(s)] += 1;
  std::vector<std::size_t> order(np);
  for (std::size_t s = 0; s < np; ++s) order[s] = s;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return patch_rms[a] < patch_rms[b]; });
  double total = 0;
  for (double c : count) total += c;
  double median = 0, acc = 0;
  for (std::size_t s : order) {
    acc += count[s];
    if (acc >= 0.5 * total) {
      median = patch_rms[s];
      break;
    }
  }
  std::vector<double> out(np);
  for (std::size_t s = 0; s < np; ++s) out[s] = std::max({patch_rms[s], median, floor});
  return out;
}

}  // namespace

// Why a separate fit and not the primitive's bias (pull.cpp): the bias fit reads only the patch's
// own points, so where the GA cut one free-form face into several tangent patches it extrapolates
// at every border, and its shrunken, weakened correction left freeform at precision 0.915 against
// bilateral smoothing's 0.982. Across tangent borders the normal filter keeps the neighbourhood
// on one face, and at a sharp edge on one side of it.
//
// A true primitive has off points at more than the test's nominal rate (9-17% at 2 standard
// errors on box's planes at 0.5% noise: neighbouring fits share most of their points), and moving
// them onto their noisier fit roughens its face: on box that took the mesh's sharp-edge F1 from
// 0.98 to 0.74, and a 25% patch fraction still let whole true patches through (capsule, flange's
// bolt holes, cone_cylinder's cylinder at 34%). So which patches approximate is decided on
// offsets that matter: a point counts only if also `freeform_min_offset` × the local noise (the
// fit's own scatter) off. On the 16 parts at 0.5% the true primitives' offsets are 0.10-0.20 σ RMS
// with under 1.5% of their points beyond 0.5 σ (thin_plate's two sheets 3-6%), while freeform's
// primitives are off by 0.4-1.1 σ RMS with 13-80% beyond. Inside an approximating patch every point
// whose fit lies 2 standard errors off goes onto it.
//
// Points within `freeform_feature_margin` of stage 3's curves do not count for the decision (a
// one-sided fit, misoriented points of the other face: flange's bolt holes, a few δ tall, read
// 0.3-0.7 σ RMS) and are not moved, except next to the curves of approximating patches, which
// are likely §3.8's false features between primitives over one free-form face.
//
// Fitted on every 4th point only: each other point of an approximating patch takes the nearest
// fit of its patch and side (a few δ away, well inside R) evaluated at its own position: 4x fewer
// fits (freeform's stage 4 took 5.1 s CPU with a fit per point).
LocalFit local_quadric_fit(Context& ctx, const KdTree& tree, const std::vector<Vec3>& pts,
                           const std::vector<Vec3>& nrm, const std::vector<int>& seg,
                           const std::vector<char>& feature, std::span<const Primitive> prims, std::span<const double> patch_rms,
                           double delta, const DenoiseParams& prm) {
  const std::size_t m = pts.size(), np = prims.size();
  LocalFit out;
  out.off_primitive.assign(m, 0);
  out.position = pts;
  out.normal = nrm;
  out.offset.assign(m, 0.0);
  if (m == 0) return out;
  const double R = fit_radius(pts, delta, prm);
  if (!(R > 0)) return out;
  const double cos_max = std::cos(prm.max_normal_angle_deg * std::numbers::pi / 180.0);
  // Points within `margin` (× δ) of a feature point, of those features whose `keep(s)` holds for
  // their segment s.
  auto near_features = [&](auto&& keep, double margin) {
    std::vector<char> near(m, 0);
    if (!(margin > 0)) return near;
    std::vector<Vec3> fp;
    for (std::size_t i = 0; i < m; ++i)
      if (feature[i] && keep(seg[i])) fp.push_back(pts[i]);
    if (fp.empty()) return near;
    const KdTree ft(fp);
    const double margin2 = std::pow(margin * delta, 2);
    parallel_for(ctx, m, [&](std::size_t i) {
      double d2 = 0;
      near[i] = ft.nearest(pts[i], &d2) >= 0 && d2 < margin2;
    });
    return near;
  };
  std::vector<char> near_feature = near_features([](int) { return true; }, prm.freeform_feature_margin);
  auto eligible = [&](std::size_t i) {
    return !feature[i] && !near_feature[i] && seg[i] >= 0 && std::size_t(seg[i]) < np;
  };
  constexpr std::size_t stride = 4;
  std::vector<std::size_t> fitted_at;
  for (std::size_t i = 0; i < m; i += stride)
    if (eligible(i)) fitted_at.push_back(i);
  std::vector<PointFit> fit(fitted_at.size());
  const std::vector<double> noise = patch_noise_scale(patch_rms, seg, np, prm.freeform_min_offset_delta * delta);
  parallel_for(ctx, fitted_at.size(), [&](std::size_t k) {
    const std::size_t i = fitted_at[k];
    fit[k] = fit_point(tree, pts, nrm, feature, prims[std::size_t(seg[i])], i, R, cos_max);
  });
  if (prm.freeform_max_scatter > 0 && !noise.empty()) {
    // Two tests against K = freeform_max_scatter. A patch whose median fit scatters more than K ×
    // its noise scale has no usable fit: those that pass are the low tail of the same spread (two
    // sheets 1.5σ apart: the median fit 1.67 × the patch RMS). In the other patches a fit is
    // dropped when it scatters more than K × the larger of the noise scale and the patch's median
    // fit: the noise scale reads low at high noise (0.68-0.70 of the true σ at 1%, 0.86-0.89 at 0.5%,
    // while the fits read 0.89-0.95 at both), so against it alone the upper tail of good fits went too.
    std::vector<std::vector<double>> sigmas(np);
    for (std::size_t k = 0; k < fitted_at.size(); ++k)
      if (fit[k].ok) sigmas[std::size_t(seg[fitted_at[k]])].push_back(fit[k].sigma);
    std::vector<double> typical(np, 0.0);
    for (std::size_t s = 0; s < np; ++s)
      if (!sigmas[s].empty()) typical[s] = median(std::move(sigmas[s]));
    for (std::size_t k = 0; k < fitted_at.size(); ++k) {
      if (!fit[k].ok) continue;
      const auto s = std::size_t(seg[fitted_at[k]]);
      const bool patch_wide = typical[s] > prm.freeform_max_scatter * noise[s];
      const bool fit_wide = fit[k].sigma > prm.freeform_max_scatter * std::max(noise[s], typical[s]);
      if (patch_wide || fit_wide) fit[k].ok = false, ++out.rejected_scatter;
    }
  }
  auto is_off = [&](const PointFit& f) { return f.ok && std::abs(f.offset) > prm.freeform_threshold * f.se; };
  auto is_far_off = [&](const PointFit& f) {
    return is_off(f) && std::abs(f.offset) > std::max(prm.freeform_min_offset * f.sigma, prm.freeform_min_offset_delta * delta);
  };
  std::vector<double> n_fit(np, 0.0), n_off(np, 0.0);
  for (std::size_t k = 0; k < fitted_at.size(); ++k)
    if (fit[k].ok) {
      const auto s = std::size_t(seg[fitted_at[k]]);
      n_fit[s] += 1, n_off[s] += is_far_off(fit[k]);
    }
  std::vector<char> approximating(np, 0);
  for (std::size_t s = 0; s < np; ++s) {
    approximating[s] = n_fit[s] > 0 && n_off[s] >= prm.freeform_min_fraction * n_fit[s];
    out.patches += approximating[s];
  }
  // Where both sides of a feature curve are approximating patches the curve is likely one of §3.8's
  // false features between primitives over one free-form face (freeform: a third of the points off
  // were within 4δ of one): the margin keeps only the curves of patches that are not approximating.
  // Which points move is decided on the narrower freeform_move_margin: an approximating patch's points between
  // it and the decision margin lie where its primitive is farthest off the face it approximates (fandisk at
  // 0.5%: 316 of its 630 far points on a primitive were within 6δ of a curve, docs/method.md). Not in a band
  // (fewer than freeform_move_min_interior of its points outside the decision margin: thin_plate's rims, 2-3%,
  // decided on 1-3 fits): there every fit spans the band's width and the wide margin stays.
  const auto keep_margin = [&](int s) { return s < 0 || std::size_t(s) >= np || !approximating[std::size_t(s)]; };
  std::vector<double> n_points(np, 0.0), n_interior(np, 0.0);
  for (std::size_t i = 0; i < m; ++i)
    if (!feature[i] && seg[i] >= 0 && std::size_t(seg[i]) < np)
      n_points[std::size_t(seg[i])] += 1, n_interior[std::size_t(seg[i])] += !near_feature[i];
  const std::vector<char> near_wide = near_features(keep_margin, prm.freeform_feature_margin);
  const std::vector<char> near_narrow = prm.freeform_move_margin == prm.freeform_feature_margin
                                            ? near_wide
                                            : near_features(keep_margin, prm.freeform_move_margin);
  for (std::size_t i = 0; i < m; ++i) {
    const int s = seg[i];
    const bool band = s >= 0 && std::size_t(s) < np &&
                      n_interior[std::size_t(s)] < prm.freeform_move_min_interior * n_points[std::size_t(s)];
    near_feature[i] = band ? near_wide[i] : near_narrow[i];
  }
  // The fits usable by the other points: those of approximating patches.
  std::vector<Vec3> at;
  std::vector<std::size_t> at_fit;
  for (std::size_t k = 0; k < fitted_at.size(); ++k)
    if (fit[k].ok && approximating[std::size_t(seg[fitted_at[k]])]) at.push_back(pts[fitted_at[k]]), at_fit.push_back(k);
  out.fitted = at.size();
  if (at.empty()) return out;
  const KdTree at_tree(at);
  constexpr int candidates = 6;
  std::vector<PointFit> mine(m);
  parallel_for(ctx, m, [&](std::size_t i) {
    if (!eligible(i) || !approximating[std::size_t(seg[i])]) return;
    std::vector<int> idx;
    std::vector<double> d2;
    at_tree.knn(pts[i], candidates, idx, d2);
    for (int c : idx) {
      if (c < 0 || std::size_t(c) >= at_fit.size()) continue;
      const std::size_t k = at_fit[std::size_t(c)], j = fitted_at[k];
      if (seg[j] != seg[i] || nrm[j].dot(nrm[i]) < cos_max) continue;
      if (j == i) {
        mine[i] = fit[k];
      } else {
        mine[i] = borrow_fit(fit[k], pts[j], pts[i], prims[std::size_t(seg[i])], R);
      }
      break;
    }
  });
  for (std::size_t i = 0; i < m; ++i) {
    if (!is_off(mine[i])) continue;
    out.off_primitive[i] = 1;
    out.position[i] = mine[i].position;
    out.normal[i] = mine[i].normal;
    out.offset[i] = mine[i].offset;
  }
  return out;
}

}  // namespace primrecon::detail
