// bench_denoise and bench_features on ground-truth folders (`primrecon synth`): the real stages 1-2
// on each noisy copy (segment_points, as `primrecon denoise` on raw points), then stages 3-4, against
// CGAL's jet and bilateral smoothing (denoising) or VCM and edge-aware upsampling + VCM (features) on
// the same points; metrics of `primrecon eval` against the GT mesh and sharp edges.
//
// Environment BENCH_DENOISE_CACHE=DIR keeps each input's stage 1-2 result and each CGAL output in
// DIR, so that re-running after a change of stage 3 or 4 costs only stages 3-4 and the metrics
// (stage 1-2 at 50k points and the CGAL baselines are most of a run). Delete DIR after a change of
// stages 1-2 or of the baselines' settings.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "bench_denoise_cgal.hpp"
#include "bench_denoise_pipeline.hpp"

#include "eval/point_metrics.hpp"
#include "eval/surface_distance.hpp"
#include "core/params.hpp"
#include "io/io.hpp"
#include "core/statistics.hpp"
#include "pipeline/base_surface.hpp"
#include "pipeline/projection.hpp"
#include "pipeline/segment_points.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <string>
#include <type_traits>
#include <vector>

namespace primrecon::bench {

namespace cache {

inline std::string dir() {
  const char* d = std::getenv("BENCH_DENOISE_CACHE");
  return d && *d ? std::string(d) : std::string();
}

// Raw bytes of plain data (Vec3, Primitive, Edge, int, double: no pointers inside; Eigen's fixed
// vectors are not "trivially copyable" to the trait but are bitwise copyable). Same binary only.
template <class T>
void put(std::ofstream& f, const std::vector<T>& v) {
  static_assert(std::is_standard_layout_v<T>);
  const std::uint64_t n = v.size();
  f.write(reinterpret_cast<const char*>(&n), sizeof n);
  f.write(reinterpret_cast<const char*>(v.data()), std::streamsize(n * sizeof(T)));
}

template <class T>
bool get(std::ifstream& f, std::vector<T>& v) {
  std::uint64_t n = 0;
  if (!f.read(reinterpret_cast<char*>(&n), sizeof n) || n > (std::uint64_t(1) << 32)) return false;
  v.resize(n);
  return bool(f.read(reinterpret_cast<char*>(v.data()), std::streamsize(n * sizeof(T))));
}

// Loads `file` under the cache dir, or computes it with `make` and stores it (no cache dir: computes).
inline std::vector<Vec3> points(const std::string& file, const std::function<std::vector<Vec3>()>& make) {
  const std::string d = dir();
  std::vector<Vec3> v;
  if (!d.empty()) {
    std::ifstream f(d + "/" + file, std::ios::binary);
    if (f && get(f, v)) return v;
  }
  v = make();
  if (!d.empty()) {
    std::filesystem::create_directories(d);
    std::ofstream f(d + "/" + file + ".tmp", std::ios::binary);
    put(f, v);
    f.close();
    std::filesystem::rename(d + "/" + file + ".tmp", d + "/" + file);
  }
  return v;
}

inline SegmentedPoints segmented(Context& ctx, const std::string& file, const PointCloud& raw) {
  const std::string d = dir();
  SegmentedPoints sp;
  if (!d.empty()) {
    std::ifstream f(d + "/" + file, std::ios::binary);
    if (f && get(f, sp.normals) && get(f, sp.segment) && get(f, sp.primitives) && get(f, sp.segment_size) &&
        get(f, sp.segment_rms) && get(f, sp.edges) && get(f, sp.base_surface.vertices) &&
        get(f, sp.base_surface.faces) && sp.normals.size() == raw.size())
      return sp;
  }
  sp = segment_points(ctx, raw, {}, {});
  if (!d.empty()) {
    std::filesystem::create_directories(d);
    std::ofstream f(d + "/" + file + ".tmp", std::ios::binary);
    put(f, sp.normals), put(f, sp.segment), put(f, sp.primitives), put(f, sp.segment_size);
    put(f, sp.segment_rms), put(f, sp.edges), put(f, sp.base_surface.vertices), put(f, sp.base_surface.faces);
    f.close();
    std::filesystem::rename(d + "/" + file + ".tmp", d + "/" + file);
  }
  return sp;
}

}  // namespace cache

// One noisy copy of a GT folder after the real stages 1-2.
struct GtInput {
  std::string name, key;  // part name; cache key of this copy
  double noise = 0;
  Prepared p;
};

// BENCH_DENOISE_NOISE=0.5 (or "0.2,1.0") keeps only those noise levels (in %).
inline std::vector<std::pair<double, std::string>> gt_noise_files() {
  std::vector<std::pair<double, std::string>> f{{0.002, "noisy_0.2.ply"}, {0.005, "noisy_0.5.ply"}, {0.010, "noisy_1.0.ply"}};
  const char* only = std::getenv("BENCH_DENOISE_NOISE");
  if (!only || !*only) return f;
  const std::string keep = std::string(",") + only + ",";
  std::erase_if(f, [&](const auto& e) { return keep.find(fmt::format(",{:.1f},", 100 * e.first)) == std::string::npos; });
  return f;
}

inline GtInput load_gt_input(Context& ctx, const std::string& dir, double noise, const std::string& file) {
  GtInput g;
  const std::filesystem::path path(dir);
  g.name = path.filename().string();
  g.key = path.parent_path().filename().string() + "_" + g.name + "_" + file;
  g.noise = noise;
  PointCloud raw = io::read_point_cloud(dir + "/" + file);
  raw.normals.clear();  // ground truth: a method under test must not see it
  raw.labels.clear();
  const SegmentedPoints sp = cache::segmented(ctx, g.key + ".stage12", raw);
  g.p.data.points = raw.positions;
  g.p.data.segment = sp.segment;
  g.p.prims = sp.primitives;
  g.p.rms = sp.segment_rms;
  g.p.normals = sp.normals;
  g.p.edges = sp.edges;
  g.p.base = sp.base_surface;
  return g;
}

// BENCH_DENOISE_DIAG=1: where our denoised points are farther than tau from the GT mesh, by what
// stage 4 did with them (unassigned / in a patch but not pulled / pulled) and whether they lie
// within 3 delta of a GT sharp edge.
inline void print_far_points(Context& ctx, const GtInput& g, const Ours& o, const SurfaceDistance& surf,
                             const std::string& dir, double tau = 0.005) {
  const CurveNetwork edges = io::read_curves(dir + "/sharp_edges.ply");
  const double delta = average_spacing(ctx, g.p.data.points);
  std::vector<double> edge_d(o.points.size(), 1e9);
  if (!edges.edges.empty()) {
    const SegmentDistance sd(edges);
    const auto c = sd.closest_all(ctx, o.points);
    for (std::size_t k = 0; k < c.size(); ++k) edge_d[k] = c[k].distance;
  }
  const auto after = surf.closest_all(ctx, o.points);
  std::vector<Vec3> before_pts;
  for (int i : o.index) before_pts.push_back(g.p.data.points[std::size_t(i)]);
  const auto before = surf.closest_all(ctx, before_pts);
  // category x near-edge: points, far after, far before
  std::size_t cnt[3][2] = {}, far[3][2] = {}, farb[3][2] = {};
  std::map<std::size_t, std::size_t> d_pos;  // kept position -> denoise index
  std::size_t kk = 0;
  for (std::size_t k = 0; k < o.denoised.index.size(); ++k)
    if (std::size_t(o.denoised.index[k]) < g.p.data.points.size()) d_pos[kk++] = k;
  for (std::size_t k = 0; k < o.points.size(); ++k) {
    const int seg = g.p.data.segment[std::size_t(o.index[k])];
    const double lam = o.denoised.pull[d_pos[k]];
    const int c = seg < 0 ? 0 : lam > 0 ? 2 : 1;
    const int e = edge_d[k] < 3 * delta;
    ++cnt[c][e];
    far[c][e] += after[k].distance > tau;
    farb[c][e] += before[k].distance > tau;
  }
  const char* names[3] = {"unassigned", "patch, no pull", "pulled"};
  const double n = double(o.points.size());
  for (int c = 0; c < 3; ++c)
    for (int e = 0; e < 2; ++e)
      fmt::print("|   diag {} {:.1f}% | {}{} | points {:.4f} | far after {:.4f} | far before {:.4f} |\n", g.name,
                 100 * g.noise, names[c], e ? " (< 3 delta from an edge)" : "", double(cnt[c][e]) / n,
                 double(far[c][e]) / n, double(farb[c][e]) / n);
}

// The segmentation of a prepared input as the projection takes it.
inline SegmentationResult prepared_segmentation(const Prepared& p) {
  SegmentationResult seg;
  seg.segment = p.data.segment;
  seg.primitives = p.prims;
  seg.segment_rms = p.rms;
  seg.normals = p.normals;
  seg.segment_size.assign(p.prims.size(), 0);
  for (int s : p.data.segment)
    if (s >= 0) ++seg.segment_size[std::size_t(s)];
  return seg;
}

// The scale of the checks against stage 1's base surface, as run_pipeline and `primrecon denoise`.
inline BaseSurfaceScale prepared_base_scale(Context& ctx, const Prepared& p) {
  const std::vector<double> patch_scale = robust_patch_scale(p.data.points, prepared_segmentation(p));
  return {.noise_scale = patch_scale.empty() ? 0.0 : median(patch_scale), .delta = average_spacing(ctx, p.data.points)};
}

// Stage 4 as `primrecon denoise` runs it on raw points: stage 3's feature points off the base
// surface dropped first (pipeline/base_surface.hpp; nothing when p.base is empty).
inline Ours run_ours_pipeline(Context& ctx, const Prepared& p, const DenoiseParams& dp = {}) {
  const BaseSurfaceScale scale = prepared_base_scale(ctx, p);
  return run_ours(ctx, p, dp, {}, [&](FeatureResult& f) { drop_features_off_base(ctx, f, p.base, p.data.points, ProjectionParams{}, scale); });
}

// What the pipeline's T4 hands to stage 5 and `primrecon denoise` writes: our stage 4 (run by
// run_ours_pipeline), then its projection of the points of well-fitted patches onto their
// primitives and the move of surface points off stage 1's base surface onto it
// (src/pipeline/projection.*, base_surface.*, as in run_pipeline). Returns every point, feature
// points included, as `primrecon eval` scores the file.
inline std::vector<Vec3> with_pipeline_projection(Context& ctx, const Prepared& p, const Ours& o) {
  const SegmentationResult seg = prepared_segmentation(p);
  const std::size_t n = p.data.points.size();
  PointCloud pts;
  pts.positions = o.denoised.points;
  pts.normals = o.denoised.normals;
  auto& segment = pts.labels["segment"];
  auto& flag = pts.labels["is_feature"];
  auto& type = pts.labels["primitive_type"];
  for (int i : o.denoised.index) {
    const bool feat = std::size_t(i) >= n;
    const int s = feat ? o.features.segment_a[std::size_t(i) - n] : p.data.segment[std::size_t(i)];
    segment.push_back(s);
    flag.push_back(feat);
    type.push_back(s >= 0 ? int(p.prims[std::size_t(s)].type) : -1);
  }
  std::vector<char> on_primitive;
  const BaseSurfaceScale scale = prepared_base_scale(ctx, p);
  project_onto_primitives(ctx, pts, seg, robust_patch_scale(p.data.points, seg), o.features, scale.delta,
                          ProjectionParams{}, o.denoised.bias, &on_primitive);
  move_points_onto_base(ctx, pts, p.base, o.features.positions, on_primitive, ProjectionParams{}, scale);
  return pts.positions;
}

// BENCH_DENOISE_FAR=1: of what `primrecon denoise` writes (ours + projection), the points farther
// than tau from the GT mesh (the precision's misses), split into feature points and surface points,
// and the surface points' three patches with most misses.
inline void print_far_projected(Context& ctx, const GtInput& g, const Ours& o, const std::vector<Vec3>& written,
                                const TriangleMesh& gt, double tau = 0.005) {
  const SurfaceDistance surf(gt);
  const double unit = bounding_box(gt.vertices).longest_side();
  const auto c = surf.closest_all(ctx, written);
  const std::size_t n = g.p.data.points.size();
  std::size_t feat = 0, feat_far = 0, surf_far = 0, unassigned_far = 0;
  std::map<int, std::size_t> by_seg, seg_size;
  for (std::size_t k = 0; k < written.size() && k < o.denoised.index.size(); ++k) {
    const auto i = std::size_t(o.denoised.index[k]);
    const bool far = c[k].distance > tau * unit;
    if (i >= n) {
      ++feat, feat_far += far;
      continue;
    }
    const int s = g.p.data.segment[i];
    ++seg_size[s];
    if (!far) continue;
    ++surf_far;
    if (s < 0) ++unassigned_far;
    ++by_seg[s];
  }
  std::vector<std::pair<std::size_t, int>> worst;
  for (auto [s, k] : by_seg) worst.push_back({k, s});
  std::sort(worst.rbegin(), worst.rend());
  const double w = double(written.size());
  std::string top;
  for (std::size_t t = 0; t < std::min<std::size_t>(3, worst.size()); ++t) {
    const int s = worst[t].second;
    top += fmt::format(" seg {} ({}, {} pts): {:.4f};", s, s >= 0 ? to_string(g.p.prims[std::size_t(s)].type) : "none",
                       seg_size[s], double(worst[t].first) / w);
  }
  fmt::print("|   far {} {:.1f}% | written {} | feature points {} far {:.4f} | surface far {:.4f} (unassigned {:.4f}) |{}\n",
             g.name, 100 * g.noise, written.size(), feat, double(feat_far) / w, double(surf_far) / w,
             double(unassigned_far) / w, top);
}

struct FileRow {
  double ocd_sq = 0, hd = 0, precision = 0;
};

// Denoising: method -> noise -> metrics, one part. `methods`: noisy input, jet, bilateral, ours, and
// optionally ours + the pipeline's projection.
inline std::map<std::string, std::map<double, FileRow>> bench_gt_folder(Context& ctx, const std::string& dir,
                                                                       const std::vector<std::string>& methods,
                                                                       bool cgal, const DenoiseParams& dp = {}) {
  std::map<std::string, std::map<double, FileRow>> rows;
  const TriangleMesh gt = io::read_mesh(dir + "/mesh.ply");
  const SurfaceDistance surf(gt);
  for (const auto& [noise, file] : gt_noise_files()) {
    const GtInput g = load_gt_input(ctx, dir, noise, file);
    const auto& pts = g.p.data.points;
    std::map<std::string, std::vector<Vec3>> outs;
    outs[methods[0]] = pts;
    if (cgal) {
      outs[methods[1]] = cache::points(g.key + ".jet", [&] { return cgal_jet_smooth(pts, 18); });
      outs[methods[2]] = cache::points(g.key + ".bilateral",
                                       [&] { return cgal_bilateral_smooth(pts, g.p.normals, 30, 25.0, 3); });
    }
    const Ours o = run_ours(ctx, g.p, dp);
    outs[methods[3]] = o.points;
    if (methods.size() > 4) {
      const Ours op = run_ours_pipeline(ctx, g.p, dp);
      outs[methods[4]] = with_pipeline_projection(ctx, g.p, op);
      if (const char* d = std::getenv("BENCH_DENOISE_FAR"); d && *d == '1') print_far_projected(ctx, g, op, outs[methods[4]], gt);
    }
    if (const char* d = std::getenv("BENCH_DENOISE_DIAG"); d && *d == '1') print_far_points(ctx, g, o, surf, dir);
    PointMetricsParams mp;
    mp.samples = 20000;
    for (const auto& m : methods) {
      if (!outs.count(m)) continue;
      const PointCloudMetrics d = point_cloud_metrics(ctx, outs[m], gt, mp);
      rows[m][noise] = {d.ocd_sq, d.hausdorff, d.precision};
      fmt::print("| {} | {:.1f}% | {} | {:.3f} | {:.3f} | {:.4f} |\n", g.name, 100 * noise, m, 1e4 * d.ocd_sq,
                 1e2 * d.hausdorff, d.precision);
    }
    std::fflush(stdout);
  }
  return rows;
}

// BENCH_FEATURE_PARAMS='{"cut_margin": 0.25}' sets stage 3's parameters (default: FeatureParams{}).
inline FeatureParams bench_feature_params() {
  FeatureParams fp;
  if (const char* j = std::getenv("BENCH_FEATURE_PARAMS"); j && *j)
    params_from_json(nlohmann::json::parse(j), fp, "BENCH_FEATURE_PARAMS");
  return fp;
}

// Features: method -> noise -> metrics, one part; empty when the GT has no sharp edges.
// `methods`: VCM, EAR + VCM, ours (the settings of bench_features on the parts built in code).
inline std::map<std::string, std::map<double, primrecon::FeatureMetrics>> bench_gt_features(
    Context& ctx, const std::string& dir, const std::vector<std::string>& methods, bool cgal) {
  std::map<std::string, std::map<double, primrecon::FeatureMetrics>> rows;
  const CurveNetwork edges = io::read_curves(dir + "/sharp_edges.ply");
  const PointCloud sharp = io::read_point_cloud(dir + "/sharp_points.ply");
  if (edges.edges.empty() || sharp.empty()) {
    fmt::print("| {} | | no sharp edges in the ground truth | | | | | | |\n",
               std::filesystem::path(dir).filename().string());
    return rows;
  }
  const double unit = bounding_box(io::read_mesh(dir + "/mesh.ply").vertices).longest_side();
  for (const auto& [noise, file] : gt_noise_files()) {
    const GtInput g = load_gt_input(ctx, dir, noise, file);
    const auto& pts = g.p.data.points;
    const double delta = average_spacing(ctx, pts);
    std::map<std::string, std::vector<Vec3>> det;
    if (cgal) {
      det[methods[0]] = cache::points(g.key + ".vcm", [&] {
        return cgal_vcm_feature_points(pts, 6 * delta, 3 * delta, 0.16);
      });
      det[methods[1]] = cache::points(g.key + ".earvcm", [&] {
        const auto up = cgal_ear_upsample(pts, g.p.normals, 25.0, 1.0, 3 * delta, 2 * pts.size());
        return cgal_vcm_feature_points(up, 6 * delta, 3 * delta, 0.16);
      });
    }
    det[methods[2]] = run_ours(ctx, g.p, {}, bench_feature_params()).features.positions;
    for (const auto& m : methods) {
      if (!det.count(m)) continue;
      const primrecon::FeatureMetrics f = primrecon::feature_metrics(ctx, det[m], edges, sharp.positions, unit);
      rows[m][noise] = f;
      fmt::print("| {} | {:.1f}% | {} | {} | {:.3f} | {:.3f} | {:.4f} | {:.4f} | {:.4f} |\n", g.name, 100 * noise, m,
                 f.points, 1e4 * f.ocd_sq, 1e4 * f.cd_l2, f.f1.precision, f.f1.recall, f.f1.f1);
    }
    std::fflush(stdout);
  }
  return rows;
}

}  // namespace primrecon::bench
