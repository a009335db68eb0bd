// Denoising benchmark (paper Table 1 protocol: OCD, HD, precision at tau = 0.005 for noise 0.2 /
// 0.5 / 1.0 % of the diagonal) of stage 4 against the noisy input and CGAL's jet and bilateral
// smoothing, on the parts built in code; the xi ablation (Table 4); the time of stages 3 + 4.
// Usage: bench_denoise [points=20000] [timing_points=50000] [cgal=1] [sections=bat] [GT_DIR...]
//   sections: b = parts built in code, a = xi ablation, t = timing; each GT_DIR (a `primrecon synth`
//   folder, e.g. of data/meshes/fandisk.off) adds a table on its noisy copies with the real stages 1-2.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "bench_denoise_cgal.hpp"
#include "bench_denoise_files.hpp"
#include "bench_denoise_pipeline.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>
#include <map>

using namespace primrecon;
using namespace primrecon::bench;

int main(int argc, char** argv) {
  const std::size_t n = argc > 1 ? std::size_t(std::atol(argv[1])) : 20000;
  const std::size_t n_time = argc > 2 ? std::size_t(std::atol(argv[2])) : 50000;
  const bool cgal = argc > 3 ? std::atoi(argv[3]) != 0 : true;
  const std::string sections = argc > 4 ? argv[4] : "bat";
  std::vector<std::string> gt_dirs(argv + std::min(argc, 5), argv + argc);
  Context ctx;
  if (const char* t = std::getenv("BENCH_THREADS"); t && *t) ctx.set_threads(std::atoi(t));  // same output, fewer cores
  const std::vector<double> noises{0.002, 0.005, 0.010};
  std::vector<std::string> methods{"noisy input", "CGAL jet (k=18)", "CGAL bilateral (k=30, 25°, 3 it.)",
                                         "ours (stage 4)"};
  // method -> noise -> summed metrics over the parts
  std::map<std::string, std::map<double, DenoiseMetrics>> sum;
  const auto shapes = sections.find('b') == std::string::npos ? std::vector<ts::Shape>{} : ts::all_shapes();
  if (!shapes.empty()) fmt::print("## Denoising, {} points per part, tau = 0.005 (longest side 1)\n\n", n);
  if (!shapes.empty()) fmt::print("| part | noise | method | OCD x1e4 | HD x1e2 | precision |\n|---|---|---|---|---|---|\n");
  for (const auto& s : shapes) {
    const ts::SurfaceDistance surf(s);
    for (double noise : noises) {
      const Prepared p = prepare(ctx, s, n, noise);
      std::map<std::string, std::vector<Vec3>> outs;
      outs[methods[0]] = p.data.points;
      if (cgal) {
        outs[methods[1]] = cgal_jet_smooth(p.data.points, 18);
        outs[methods[2]] = cgal_bilateral_smooth(p.data.points, p.normals, 30, 25.0, 3);
      }
      outs[methods[3]] = run_ours(ctx, p).points;
      for (const auto& m : methods) {
        if (!outs.count(m)) continue;
        const DenoiseMetrics d = denoise_metrics(p, surf, outs[m]);
        fmt::print("| {} | {:.1f}% | {} | {:.3f} | {:.3f} | {:.4f} |\n", s.name, 100 * noise, m, 1e4 * d.ocd,
                   1e2 * d.hd, d.precision);
        auto& acc = sum[m][noise];
        acc.ocd += d.ocd / double(shapes.size());
        acc.hd += d.hd / double(shapes.size());
        acc.precision += d.precision / double(shapes.size());
      }
      std::fflush(stdout);
    }
  }
  const auto table1 = [&](std::map<std::string, std::map<double, DenoiseMetrics>>& mean, std::size_t parts,
                          const char* what) {
    fmt::print("\n## Table 1 layout: mean over the {} {}\n\n", parts, what);
    fmt::print("| method | OCD 0.2% | OCD 0.5% | OCD 1.0% | HD 0.2% | HD 0.5% | HD 1.0% | P 0.2% | P 0.5% | P 1.0% | P mean |\n");
    fmt::print("|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (const auto& m : methods) {
      if (!mean.count(m)) continue;
      fmt::print("| {} ", m);
      for (double z : noises) fmt::print("| {:.3f} ", 1e4 * mean[m][z].ocd);
      for (double z : noises) fmt::print("| {:.3f} ", 1e2 * mean[m][z].hd);
      double pm = 0;
      for (double z : noises) fmt::print("| {:.4f} ", mean[m][z].precision), pm += mean[m][z].precision / 3;
      fmt::print("| {:.4f} |\n", pm);
    }
  };
  if (!shapes.empty()) table1(sum, shapes.size(), "parts built in code (stage 2 = GT patches + refit)");

  if (!gt_dirs.empty()) {
    methods.push_back("ours + pipeline projection");
    // BENCH_DENOISE_PARAMS='{"primitive_weight": 2}' sets stage 4's parameters for these tables.
    DenoiseParams dp;
    if (const char* j = std::getenv("BENCH_DENOISE_PARAMS"); j && *j)
      params_from_json(nlohmann::json::parse(j), dp, "BENCH_DENOISE_PARAMS");
    std::map<std::string, std::map<double, DenoiseMetrics>> fsum;
    fmt::print("\n## Denoising on GT folders, real stages 1-2, OCD = mean squared distance to the GT mesh\n\n");
    fmt::print("| part | noise | method | OCD x1e4 | HD x1e2 | precision |\n|---|---|---|---|---|---|\n");
    for (const std::string& dir : gt_dirs)
      for (const auto& [m, by_noise] : bench_gt_folder(ctx, dir, methods, cgal, dp))
        for (const auto& [z, r] : by_noise) {
          auto& acc = fsum[m][z];
          acc.ocd += r.ocd_sq / double(gt_dirs.size());
          acc.hd += r.hd / double(gt_dirs.size());
          acc.precision += r.precision / double(gt_dirs.size());
        }
    table1(fsum, gt_dirs.size(), "GT folders (real stages 1-2)");
  }
  if (sections.find('a') == std::string::npos && sections.find('t') == std::string::npos) return 0;

  // xi ablation at 0.5% noise: positions and normals (NC = mean |n . n_true|).
  if (sections.find('a') != std::string::npos) fmt::print("\n## xi ablation, 0.5% noise, mean over the parts\n\n| xi | OCD x1e4 | HD x1e2 | precision | NC | mean normal error (deg) |\n|---|---|---|---|---|---|\n");
  const auto all = ts::all_shapes();
  for (double xi : sections.find('a') == std::string::npos ? std::vector<double>{} : std::vector<double>{1.0, 0.1, 0.01, 0.0001}) {
    DenoiseParams dp;
    dp.xi = xi;
    DenoiseMetrics acc;
    double nc = 0, err = 0;
    for (const auto& s : all) {
      const ts::SurfaceDistance surf(s);
      const Prepared p = prepare(ctx, s, n, 0.005);
      const Ours o = run_ours(ctx, p, dp);
      const DenoiseMetrics d = denoise_metrics(p, surf, o.points);
      acc.ocd += d.ocd / double(all.size());
      acc.hd += d.hd / double(all.size());
      acc.precision += d.precision / double(all.size());
      double c = 0, e = 0;
      for (std::size_t k = 0; k < o.points.size(); ++k) {
        const double dot = std::min(1.0, std::abs(o.normals[k].dot(p.data.normals[o.index[k]])));
        c += dot;
        e += std::acos(dot) * 180 / ts::kPi;
      }
      nc += c / double(o.points.size()) / double(all.size());
      err += e / double(o.points.size()) / double(all.size());
    }
    fmt::print("| {} | {:.3f} | {:.3f} | {:.4f} | {:.4f} | {:.2f} |\n", xi, 1e4 * acc.ocd, 1e2 * acc.hd, acc.precision,
               nc, err);
    std::fflush(stdout);
  }

  // Time of stages 3 + 4 (medians of 3 runs).
  if (sections.find('t') != std::string::npos) fmt::print("\n## Time of stages 3 + 4, {} points, {} threads (median of 3)\n\n| part | features (s) | denoise (s) | total wall (s) | total CPU (s) |\n|---|---|---|---|---|\n",
             n_time, ctx.arena().max_concurrency());
  for (const auto& s : sections.find('t') == std::string::npos ? std::vector<ts::Shape>{}
                                                                : std::vector<ts::Shape>{ts::box(), ts::cone_on_cylinder()}) {
    const Prepared p = prepare(ctx, s, n_time, 0.005);
    std::vector<double> tf, td, tt, tc;
    for (int r = 0; r < 3; ++r) {
      const Ours o = run_ours(ctx, p);
      tf.push_back(o.t_features), td.push_back(o.t_denoise), tt.push_back(o.t_features + o.t_denoise);
      tc.push_back(o.cpu_features + o.cpu_denoise);
    }
    for (auto* v : {&tf, &td, &tt, &tc}) std::sort(v->begin(), v->end());
    fmt::print("| {} | {:.2f} | {:.2f} | {:.2f} | {:.2f} |\n", s.name, tf[1], td[1], tt[1], tc[1]);
  }
  return 0;
}
