// Where stage 3's F1 goes on a GT folder (issue 6): per true sharp curve, its recall and the GA
// patches along it (which pair, the angle of their primitives' normals there, whether that pair
// produced feature points); per feature patch pair, its precision and the true faces it covers.
// Usage: bench_features_diag GT_DIR... (BENCH_DENOISE_NOISE, BENCH_DENOISE_CACHE as bench_features;
// BENCH_FEATURE_PARAMS='{"support_rms": 0}' sets stage 3's parameters).
// SPDX-License-Identifier: GPL-3.0-or-later
#include "bench_denoise_files.hpp"

#include "core/params.hpp"
#include "spatial/kdtree.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>

using namespace primrecon;
using namespace primrecon::bench;

namespace {

template <class K>
std::vector<std::pair<K, int>> top(const std::map<K, int>& m, std::size_t n) {
  std::vector<std::pair<K, int>> v(m.begin(), m.end());
  std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  if (v.size() > n) v.resize(n);
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  Context ctx;
  if (const char* t = std::getenv("BENCH_THREADS"); t && *t) ctx.set_threads(std::atoi(t));
  const FeatureParams fp = bench_feature_params();
  for (int a = 1; a < argc; ++a) {
    const std::string dir = argv[a];
    const CurveNetwork edges = io::read_curves(dir + "/sharp_edges.ply");
    const PointCloud sharp = io::read_point_cloud(dir + "/sharp_points.ply");
    if (edges.edges.empty()) continue;
    const double unit = bounding_box(io::read_mesh(dir + "/mesh.ply").vertices).longest_side();
    const double tau = 0.005 * unit;
    const SegmentDistance sd(edges);
    const std::vector<int>& edge_curve = edges.edge_labels.at("curve");
    for (const auto& [noise, file] : gt_noise_files()) {
      const GtInput g = load_gt_input(ctx, dir, noise, file);
      const PointCloud labelled = io::read_point_cloud(dir + "/" + file);
      const std::vector<int>& patch = labelled.labels.at("patch");
      const auto& pts = g.p.data.points;
      const double delta = average_spacing(ctx, pts);
      const FeatureResult f = run_ours(ctx, g.p, {}, fp).features;
      const auto m = primrecon::feature_metrics(ctx, f.positions, edges, sharp.positions, unit);
      fmt::print("## {} {:.1f}%: {} feature points, P {:.4f} R {:.4f} F1 {:.4f}; delta {:.4g}, tau {:.4g}; samples "
                 "dropped: {} unsupported, {} cut by a third patch\n",
                 g.name, 100 * noise, f.size(), m.f1.precision, m.f1.recall, m.f1.f1, delta, tau,
                 f.diagnostics.unsupported_samples, f.diagnostics.cut_samples);
      // Recall per true curve.
      const KdTree ftree(f.positions.empty() ? std::vector<Vec3>{Vec3(1e9, 1e9, 1e9)} : f.positions);
      std::map<int, int> n_gt, n_hit;
      std::map<int, Vec3> mid;
      for (const Vec3& s : sharp.positions) {
        const int c = edge_curve[std::size_t(sd.closest(s).face)];
        double d2 = 0;
        ftree.nearest(s, &d2);
        ++n_gt[c];
        n_hit[c] += std::sqrt(d2) <= tau;
        if (!mid.count(c) || n_gt[c] == 5) mid[c] = s;
      }
      // Input points near each curve: true faces and GA patches.
      std::map<int, std::map<int, int>> faces, patches;
      const auto near = sd.closest_all(ctx, pts);
      for (std::size_t i = 0; i < pts.size(); ++i)
        if (near[i].distance <= 3 * delta) {
          const int c = edge_curve[std::size_t(near[i].face)];
          ++faces[c][patch[i]];
          ++patches[c][g.p.data.segment[i]];
        }
      // Feature points by pair, and by (curve, pair).
      std::map<std::pair<int, int>, int> pair_pts, pair_ok;
      std::map<int, std::map<std::pair<int, int>, int>> curve_pairs;
      const auto fnear = sd.closest_all(ctx, f.positions);
      for (std::size_t k = 0; k < f.size(); ++k) {
        const std::pair<int, int> pr{f.segment_a[k], f.segment_b[k]};
        ++pair_pts[pr];
        pair_ok[pr] += fnear[k].distance <= tau;
        if (fnear[k].distance <= 3 * delta) ++curve_pairs[edge_curve[std::size_t(fnear[k].face)]][pr];
      }
      auto type = [&](int s) { return s < 0 ? "-" : to_string(g.p.prims[std::size_t(s)].type); };
      fmt::print("| curve | GT samples | recall | true faces (pts) | GA patches within 3 delta (pts, type) | primitive "
                 "normal angle of top 2 (deg) | feature pairs near |\n|---|---|---|---|---|---|---|\n");
      for (const auto& [c, cnt] : n_gt) {
        const double rec = double(n_hit[c]) / cnt;
        std::string fs, ps, cp;
        for (const auto& [face, k] : top(faces[c], 3)) fs += fmt::format("{}:{} ", face, k);
        const auto tp = top(patches[c], 4);
        for (const auto& [s, k] : tp) ps += fmt::format("{}:{}({}) ", s, k, type(s));
        for (const auto& [pr, k] : top(curve_pairs[c], 3)) cp += fmt::format("{}-{}:{} ", pr.first, pr.second, k);
        std::string ang = "-";
        std::vector<int> segs;
        for (const auto& [s, k] : tp)
          if (s >= 0) segs.push_back(s);
        if (segs.size() >= 2) {
          const Vec3 x = mid[c];
          const Vec3 na = normal_at(g.p.prims[std::size_t(segs[0])], x), nb = normal_at(g.p.prims[std::size_t(segs[1])], x);
          ang = fmt::format("{:.1f}", std::acos(std::clamp(std::abs(na.dot(nb)), 0.0, 1.0)) * 180 / std::numbers::pi);
        }
        fmt::print("| {} | {} | {:.3f} | {}| {}| {} | {}|\n", c, cnt, rec, fs, ps, ang, cp);
      }
      // Precision per feature pair (true faces of each patch by majority).
      std::map<int, std::map<int, int>> seg_face;
      for (std::size_t i = 0; i < pts.size(); ++i)
        if (g.p.data.segment[i] >= 0) ++seg_face[g.p.data.segment[i]][patch[i]];
      auto face_of = [&](int s) {
        const auto t = top(seg_face[s], 2);
        std::string out;
        for (const auto& [face, k] : t) out += fmt::format("{}:{} ", face, k);
        return out;
      };
      fmt::print("\n| pair | types | feature points | within tau | true faces of a | true faces of b |\n|---|---|---|---|---|---|\n");
      for (const auto& [pr, k] : pair_pts)
        if (pair_ok[pr] < k)
          fmt::print("| {}-{} | {}-{} | {} | {} | {}| {}|\n", pr.first, pr.second, type(pr.first), type(pr.second), k,
                     pair_ok[pr], face_of(pr.first), face_of(pr.second));
      fmt::print("\n");
      std::fflush(stdout);
    }
  }
  return 0;
}
