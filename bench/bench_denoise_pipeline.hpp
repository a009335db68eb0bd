// What bench_denoise and bench_features share: a part built in code, sampled with noise, its
// primitives refitted to the noisy points (standing in for stage 2), stages 3 and 4, and the metrics.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "../tests/test_features_shapes.hpp"
#include "denoise/denoise.hpp"
#include "features/features.hpp"

#include <chrono>
#include <ctime>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

namespace primrecon::bench {

namespace ts = primrecon::testshapes;

struct Prepared {
  ts::Shape shape;
  ts::Sampled data;
  std::vector<Primitive> prims;
  std::vector<double> rms;
  std::vector<Vec3> normals;  // primitive normals of the noisy points
  std::vector<Edge> edges;
  TriangleMesh base;  // stage 1's Poisson base surface (GT folders, real stages 1-2; else empty)
};

inline Prepared prepare(Context& ctx, const ts::Shape& s, std::size_t n, double noise, std::uint64_t seed = 1) {
  Prepared p{s, ts::sample(s, n, noise, seed), {}, {}, {}, {}, {}};
  p.prims = ts::refit_all(s, p.data, p.rms);
  p.normals = ts::primitive_normals(p.data, p.prims);
  p.edges = ts::knn_graph(ctx, p.data.points);
  return p;
}

inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct Ours {
  FeatureResult features;
  DenoiseResult denoised;
  std::vector<Vec3> points, normals;  // denoised input points only (feature points left out)
  std::vector<int> index;             // their input indices
  double t_features = 0, t_denoise = 0;
  double cpu_features = 0, cpu_denoise = 0;  // process CPU seconds (user + sys of all threads, std::clock)
};

// `after_features` (optional) edits stage 3's result before stage 4 sees it (the pipeline's drop of
// feature points off the base surface).
inline Ours run_ours(Context& ctx, const Prepared& p, const DenoiseParams& dp = {}, const FeatureParams& fp = {},
                     const std::function<void(FeatureResult&)>& after_features = nullptr) {
  Ours o;
  auto t0 = std::chrono::steady_clock::now();
  std::clock_t c0 = std::clock();
  o.features = detect_features(ctx, {p.data.points, p.normals, p.data.segment, p.prims, p.rms, p.edges}, fp);
  if (after_features) after_features(o.features);
  o.t_features = seconds_since(t0);
  o.cpu_features = double(std::clock() - c0) / CLOCKS_PER_SEC;
  std::vector<Vec3> pts = p.data.points, nrm = p.normals;
  std::vector<int> seg = p.data.segment, flag(pts.size(), 0);
  for (std::size_t i = 0; i < o.features.size(); ++i) {
    pts.push_back(o.features.positions[i]);
    nrm.push_back(o.features.normal[i]);
    seg.push_back(o.features.segment_a[i]);
    flag.push_back(1);
  }
  t0 = std::chrono::steady_clock::now();
  c0 = std::clock();
  o.denoised = denoise(ctx, {pts, nrm, seg, p.rms, {}, flag, p.prims}, dp);
  o.t_denoise = seconds_since(t0);
  o.cpu_denoise = double(std::clock() - c0) / CLOCKS_PER_SEC;
  for (std::size_t k = 0; k < o.denoised.index.size(); ++k)
    if (std::size_t(o.denoised.index[k]) < p.data.points.size()) {
      o.points.push_back(o.denoised.points[k]);
      o.normals.push_back(o.denoised.normals[k]);
      o.index.push_back(o.denoised.index[k]);
    }
  return o;
}

// Mean squared and max nearest distance from a to b.
inline void nearest_stats(const std::vector<Vec3>& a, const std::vector<Vec3>& b, double& mean_sq, double& max_d) {
  const KdTree tree(b);
  mean_sq = 0, max_d = 0;
  for (const Vec3& p : a) {
    double d2;
    tree.nearest(p, &d2);
    mean_sq += d2;
    max_d = std::max(max_d, std::sqrt(d2));
  }
  mean_sq /= double(std::max<std::size_t>(1, a.size()));
}

inline double fraction_within(const std::vector<Vec3>& a, const std::vector<Vec3>& b, double tau) {
  if (a.empty() || b.empty()) return 0;
  const KdTree tree(b);
  std::size_t ok = 0;
  for (const Vec3& p : a) {
    double d2;
    tree.nearest(p, &d2);
    ok += std::sqrt(d2) <= tau;
  }
  return double(ok) / double(a.size());
}

// Table 1 metrics of a denoised cloud: OCD (mean squared distance to the noise-free cloud), HD
// (symmetric Hausdorff to the true surface, sampled), precision (fraction within tau of the surface).
struct DenoiseMetrics {
  double ocd = 0, hd = 0, precision = 0;
};

inline DenoiseMetrics denoise_metrics(const Prepared& p, const ts::SurfaceDistance& surf,
                                      const std::vector<Vec3>& out, double tau = 0.005) {
  DenoiseMetrics m;
  double max1 = 0, max2 = 0, ms2 = 0;
  nearest_stats(out, p.data.clean, m.ocd, max1);
  std::size_t ok = 0;
  max1 = 0;
  for (const Vec3& q : out) {
    const double d = surf(q);
    ok += d < tau;
    max1 = std::max(max1, d);
  }
  nearest_stats(p.data.clean, out, ms2, max2);
  m.hd = std::max(max1, max2);
  m.precision = double(ok) / double(std::max<std::size_t>(1, out.size()));
  return m;
}

// Table 2 metrics of detected feature points against ground-truth sharp-edge samples.
struct FeatureMetrics {
  double ocd = 0, cd = 0, f1 = 0, precision = 0, recall = 0;
  std::size_t points = 0;
};

inline FeatureMetrics feature_metrics(const std::vector<Vec3>& det, const std::vector<Vec3>& gt, double tau = 0.005) {
  FeatureMetrics m;
  m.points = det.size();
  if (det.empty()) {
    m.ocd = m.cd = std::numeric_limits<double>::infinity();
    return m;
  }
  double mx, back;
  nearest_stats(det, gt, m.ocd, mx);
  nearest_stats(gt, det, back, mx);
  m.cd = m.ocd + back;
  m.precision = fraction_within(det, gt, tau);
  m.recall = fraction_within(gt, det, tau);
  m.f1 = m.precision + m.recall > 0 ? 2 * m.precision * m.recall / (m.precision + m.recall) : 0;
  return m;
}

}  // namespace primrecon::bench
