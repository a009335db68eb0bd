// Sharp-feature benchmark (paper Table 2 protocol: OCD, CD, F1 against 10k ground-truth samples on
// the sharp edges; tau = 0.005) of stage 3 against CGAL's VCM feature detection and edge-aware
// upsampling followed by VCM, on the parts built in code, at 0.2 / 0.5 / 1.0 % noise and on sparse inputs.
// Usage: bench_features [points=20000] [cgal=1]
// SPDX-License-Identifier: GPL-3.0-or-later
#include "bench_denoise_cgal.hpp"
#include "bench_denoise_pipeline.hpp"

#include <fmt/format.h>

#include <cstdlib>
#include <map>

using namespace primrecon;
using namespace primrecon::bench;

int main(int argc, char** argv) {
  const std::size_t n = argc > 1 ? std::size_t(std::atol(argv[1])) : 20000;
  const bool cgal = argc > 2 ? std::atoi(argv[2]) != 0 : true;
  Context ctx;
  const auto shapes = ts::all_shapes();
  std::map<std::string, std::map<double, FeatureMetrics>> sum;
  const std::vector<std::string> methods{"CGAL VCM", "CGAL EAR + VCM", "ours (stage 3)"};
  fmt::print("## Sharp features, {} points per part, tau = 0.005\n\n", n);
  fmt::print("| part | noise | method | points | OCD x1e4 | CD x1e4 | precision | recall | F1 |\n|---|---|---|---|---|---|---|---|---|\n");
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
        const FeatureMetrics f = feature_metrics(det[m], gt);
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
  fmt::print("\n## Table 2 layout: mean over the {} parts\n\n| method | noise | OCD x1e4 | CD x1e4 | F1 |\n|---|---|---|---|---|\n",
             shapes.size());
  for (const auto& m : methods)
    for (auto& [z, a] : sum[m]) fmt::print("| {} | {:.1f}% | {:.3f} | {:.3f} | {:.4f} |\n", m, 100 * z, 1e4 * a.ocd, 1e4 * a.cd, a.f1);

  // Sparse inputs (paper §3.8, Fig. 18): continuity of the edges from few points.
  fmt::print("\n## Sparse inputs, 0.5% noise, ours\n\n| part | points | feature points | curves | recall (tau = 0.005) | F1 |\n|---|---|---|---|---|---|\n");
  for (const auto& s : shapes)
    for (std::size_t m : {10000, 2500, 1000}) {
      const Prepared p = prepare(ctx, s, m, 0.005);
      const Ours o = run_ours(ctx, p);
      const FeatureMetrics f = feature_metrics(o.features.positions, ts::sample_edges(s, 10000));
      fmt::print("| {} | {} | {} | {} | {:.4f} | {:.4f} |\n", s.name, m, f.points, o.features.diagnostics.curve_count,
                 f.recall, f.f1);
    }
  return 0;
}
