// Sharp-feature benchmark (paper Table 2 protocol: OCD, CD, F1 against 10k ground-truth samples on
// the sharp edges; tau = 0.005) of stage 3 against CGAL's VCM feature detection and edge-aware
// upsampling followed by VCM, on the parts built in code, at 0.2 / 0.5 / 1.0 % noise and on sparse inputs.
// Usage: bench_features [points=20000] [cgal=1] [sections=bs] [GT_DIR...]
//   sections: b = parts built in code, s = sparse inputs; each GT_DIR (a `primrecon synth` folder) adds
//   a table on its noisy copies with the real stages 1-2 and the feature metrics of `primrecon eval`
//   (BENCH_DENOISE_CACHE=DIR caches stages 1-2 and the CGAL outputs, see bench_denoise_files.hpp).
// SPDX-License-Identifier: GPL-3.0-or-later
#include "bench_denoise_cgal.hpp"
#include "bench_denoise_files.hpp"
#include "bench_denoise_pipeline.hpp"

#include <fmt/format.h>

#include <cstdlib>
#include <map>

using namespace primrecon;
using namespace primrecon::bench;

int main(int argc, char** argv) {
  const std::size_t n = argc > 1 ? std::size_t(std::atol(argv[1])) : 20000;
  const bool cgal = argc > 2 ? std::atoi(argv[2]) != 0 : true;
  const std::string sections = argc > 3 ? argv[3] : "bs";
  const std::vector<std::string> gt_dirs(argv + std::min(argc, 4), argv + argc);
  Context ctx;
  if (const char* t = std::getenv("BENCH_THREADS"); t && *t) ctx.set_threads(std::atoi(t));  // same output, fewer cores
  const auto shapes = sections.find('b') == std::string::npos ? std::vector<ts::Shape>{} : ts::all_shapes();
  std::map<std::string, std::map<double, bench::FeatureMetrics>> sum;
  const std::vector<std::string> methods{"CGAL VCM", "CGAL EAR + VCM", "ours (stage 3)"};
  if (!shapes.empty()) fmt::print("## Sharp features, {} points per part, tau = 0.005\n\n", n);
  if (!shapes.empty()) fmt::print("| part | noise | method | points | OCD x1e4 | CD x1e4 | precision | recall | F1 |\n|---|---|---|---|---|---|---|---|---|\n");
  for (const auto& s : shapes) {
    const auto gt = ts::sample_edges(s, 10000);
    for (double noise : {0.002, 0.005, 0.010}) {
      const Prepared p = prepare(ctx, s, n, noise);
      const double delta = average_spacing(ctx, p.data.points);
      std::map<std::string, std::vector<Vec3>> det;
      if (cgal) {
        // Radii in δ units; the threshold 0.16 is CGAL's documented example value.
        det[methods[0]] = cgal_vcm_feature_points(p.data.points, 6 * delta, 3 * delta, 0.16);
        const auto up = cgal_ear_upsample(p.data.points, p.normals, 25.0, 1.0, 3 * delta, 2 * n);
        det[methods[1]] = cgal_vcm_feature_points(up, 6 * delta, 3 * delta, 0.16);
      }
      det[methods[2]] = run_ours(ctx, p).features.positions;
      for (const auto& m : methods) {
        if (!det.count(m)) continue;
        const bench::FeatureMetrics f = feature_metrics(det[m], gt);
        fmt::print("| {} | {:.1f}% | {} | {} | {:.3f} | {:.3f} | {:.4f} | {:.4f} | {:.4f} |\n", s.name, 100 * noise, m,
                   f.points, 1e4 * f.ocd, 1e4 * f.cd, f.precision, f.recall, f.f1);
        auto& a = sum[m][noise];
        a.ocd += f.ocd / double(shapes.size());
        a.cd += f.cd / double(shapes.size());
        a.f1 += f.f1 / double(shapes.size());
      }
      std::fflush(stdout);
    }
  }
  if (!shapes.empty()) {
    fmt::print("\n## Table 2 layout: mean over the {} parts\n\n| method | noise | OCD x1e4 | CD x1e4 | F1 |\n|---|---|---|---|---|\n",
               shapes.size());
    for (const auto& m : methods)
      for (auto& [z, a] : sum[m]) fmt::print("| {} | {:.1f}% | {:.3f} | {:.3f} | {:.4f} |\n", m, 100 * z, 1e4 * a.ocd, 1e4 * a.cd, a.f1);
  }

  if (!gt_dirs.empty()) {
    // OCD = mean squared distance to the GT sharp-edge polylines, CD = CD_L2 of `primrecon eval`.
    fmt::print("\n## Sharp features on GT folders, real stages 1-2\n\n");
    fmt::print("| part | noise | method | points | OCD x1e4 | CD x1e4 | precision | recall | F1 |\n|---|---|---|---|---|---|---|---|---|\n");
    std::map<std::string, std::map<double, bench::FeatureMetrics>> fsum;
    std::size_t parts = 0;
    for (const std::string& dir : gt_dirs) {
      const auto rows = bench_gt_features(ctx, dir, methods, cgal);
      parts += !rows.empty();
      for (const auto& [m, by_noise] : rows)
        for (const auto& [z, f] : by_noise) {
          auto& a = fsum[m][z];
          a.ocd += f.ocd_sq, a.cd += f.cd_l2, a.f1 += f.f1.f1;
        }
    }
    fmt::print("\n## Table 2 layout: mean over the {} GT folders with sharp edges\n\n| method | noise | OCD x1e4 | CD x1e4 | F1 |\n|---|---|---|---|---|\n",
               parts);
    for (const auto& m : methods)
      for (auto& [z, a] : fsum[m])
        fmt::print("| {} | {:.1f}% | {:.3f} | {:.3f} | {:.4f} |\n", m, 100 * z, 1e4 * a.ocd / double(parts),
                   1e4 * a.cd / double(parts), a.f1 / double(parts));
  }
  if (sections.find('s') == std::string::npos) return 0;

  // Sparse inputs (paper §3.8, Fig. 18): continuity of the edges from few points.
  fmt::print("\n## Sparse inputs, 0.5% noise, ours\n\n| part | points | feature points | curves | recall (tau = 0.005) | F1 |\n|---|---|---|---|---|---|\n");
  for (const auto& s : shapes)
    for (std::size_t m : {10000, 2500, 1000}) {
      const Prepared p = prepare(ctx, s, m, 0.005);
      const Ours o = run_ours(ctx, p);
      const bench::FeatureMetrics f = feature_metrics(o.features.positions, ts::sample_edges(s, 10000));
      fmt::print("| {} | {} | {} | {} | {:.4f} | {:.4f} |\n", s.name, m, f.points, o.features.diagnostics.curve_count,
                 f.recall, f.f1);
    }
  return 0;
}
