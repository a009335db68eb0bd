// bench_denoise on ground-truth folders (`primrecon synth`): the real stages 1-2 on each noisy
// copy (segment_points, as `primrecon denoise` on raw points), then stages 3-4, against CGAL's jet
// and bilateral smoothing on the same points; point metrics against the GT mesh (eval module).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "bench_denoise_cgal.hpp"
#include "bench_denoise_pipeline.hpp"

#include "eval/point_metrics.hpp"
#include "io/io.hpp"
#include "pipeline/segment_points.hpp"

#include <fmt/format.h>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace primrecon::bench {

struct FileRow {
  double ocd_sq = 0, hd = 0, precision = 0;
};

// method -> noise -> metrics, one part.
inline std::map<std::string, std::map<double, FileRow>> bench_gt_folder(Context& ctx, const std::string& dir,
                                                                       const std::vector<std::string>& methods,
                                                                       bool cgal) {
  std::map<std::string, std::map<double, FileRow>> rows;
  const TriangleMesh gt = io::read_mesh(dir + "/mesh.ply");
  const std::string name = std::filesystem::path(dir).filename().string();
  for (const auto& [noise, file] : std::vector<std::pair<double, std::string>>{
           {0.002, "noisy_0.2.ply"}, {0.005, "noisy_0.5.ply"}, {0.010, "noisy_1.0.ply"}}) {
    PointCloud raw = io::read_point_cloud(dir + "/" + file);
    raw.normals.clear();  // ground truth: a method under test must not see it
    raw.labels.clear();
    const SegmentedPoints sp = segment_points(ctx, raw, {}, {});
    Prepared p;
    p.data.points = raw.positions;
    p.data.segment = sp.segment;
    p.prims = sp.primitives;
    p.rms = sp.segment_rms;
    p.normals = sp.normals;
    p.edges = sp.edges;
    std::map<std::string, std::vector<Vec3>> outs;
    outs[methods[0]] = raw.positions;
    if (cgal) {
      outs[methods[1]] = cgal_jet_smooth(raw.positions, 18);
      outs[methods[2]] = cgal_bilateral_smooth(raw.positions, p.normals, 30, 25.0, 3);
    }
    outs[methods[3]] = run_ours(ctx, p).points;
    PointMetricsParams mp;
    mp.samples = 20000;
    for (const auto& m : methods) {
      if (!outs.count(m)) continue;
      const PointCloudMetrics d = point_cloud_metrics(ctx, outs[m], gt, mp);
      rows[m][noise] = {d.ocd_sq, d.hausdorff, d.precision};
      fmt::print("| {} | {:.1f}% | {} | {:.3f} | {:.3f} | {:.4f} |\n", name, 100 * noise, m, 1e4 * d.ocd_sq,
                 1e2 * d.hausdorff, d.precision);
    }
    std::fflush(stdout);
  }
  return rows;
}

}  // namespace primrecon::bench
