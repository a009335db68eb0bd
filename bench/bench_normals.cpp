// Normal orientation against exact ground truth on analytic parts, side by side with CGAL's
// mst_orient_normals. Prints one row per (part, noise, method): share of normals whose sign
// agrees with the truth, wrong signs, normals more than 120° from the truth, mean unsigned angle error, time.
//   bench_normals [points=50000] [methods=mst,bfs,hoppe,cgal,cgal_ourpca] [parts=all] [k=48] [orient_k=12] [consistency_passes=3] [offset_tolerance=12] [slab_share=0.25] [visibility=1] [thin_tolerance=3] [thin_gain=1.1] [wall_reach=2] [wall_separation=2] [noise_clipped=0] [wedge_angle=0] [wedge_hedge=0] [noise_sheets=1.5]
// With parts = gt:DIR1,DIR2,... the parts are `primrecon synth` folders instead: points.ply (noise 0),
// noisy_0.5.ply and noisy_1.0.ply (env BENCH_NORMALS_FILES=points.ply,noisy_0.2.ply,... picks others), whose
// normals are the exact ones (points = 0 there). Env BENCH_THREADS=N pins the thread count;
// BENCH_NORMALS_DUMP=DIR writes each run's normals to DIR/PART_NOISE1000_METHOD.txt.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "analytic_shapes.hpp"
#include "bench_normals_cgal.hpp"

#include "connectivity/normals.hpp"
#include "connectivity/visibility.hpp"
#include "io/io.hpp"
#include "spatial/kdtree.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <numbers>
#include <sstream>
#include <string>

using namespace primrecon;

namespace {

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');) out.push_back(item);
  return out;
}
bool has(const std::vector<std::string>& v, const std::string& x) {
  return v.empty() || std::find(v.begin(), v.end(), x) != v.end();
}

struct Score {
  double correct = 0, angle_deg = 0;
  std::size_t wrong = 0;      // normals whose sign disagrees with the truth
  std::size_t wrong120 = 0;   // normals more than 120° from the truth (bench_oracle's criterion: a
                              // normal of the other face at a right-angled edge is not counted)
};
Score score(const std::vector<Vec3>& n, const std::vector<Vec3>& truth) {
  std::size_t good = 0, far = 0;
  double angle = 0;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const double d = n[i].dot(truth[i]);
    good += d > 0;
    far += d < -0.5;
    angle += std::acos(std::min(1.0, std::abs(d)));
  }
  return {100.0 * double(good) / double(n.size()), angle / double(n.size()) * 180 / std::numbers::pi, n.size() - good,
          far};
}

}  // namespace

int main(int argc, char** argv) {
  const std::size_t n = argc > 1 ? std::size_t(std::atol(argv[1])) : 50000;
  const auto methods = argc > 2 ? split(argv[2]) : split("mst,bfs,hoppe,cgal,cgal_ourpca");
  const auto parts = argc > 3 && std::string(argv[3]) != "all" ? split(argv[3]) : std::vector<std::string>{};
  const int k = argc > 4 ? std::atoi(argv[4]) : NormalParams{}.k;
  const int orient_k = argc > 5 ? std::atoi(argv[5]) : NormalParams{}.orient_k;
  const int passes = argc > 6 ? std::atoi(argv[6]) : NormalParams{}.consistency_passes;
  const double tolerance = argc > 7 ? std::atof(argv[7]) : NormalParams{}.offset_tolerance;
  const double slab_share = argc > 8 ? std::atof(argv[8]) : NormalParams{}.slab_share;
  const bool visibility = argc > 9 ? std::atoi(argv[9]) != 0 : NormalParams{}.visibility;
  const double thin_tolerance = argc > 10 ? std::atof(argv[10]) : NormalParams{}.thin_tolerance;
  const double thin_gain = argc > 11 ? std::atof(argv[11]) : NormalParams{}.thin_gain;
  const double wall_reach = argc > 12 ? std::atof(argv[12]) : NormalParams{}.wall_reach;
  const double wall_separation = argc > 13 ? std::atof(argv[13]) : NormalParams{}.wall_separation;
  const bool noise_clipped = argc > 14 ? std::atoi(argv[14]) != 0 : NormalParams{}.noise_clipped;
  const double wedge_angle = argc > 15 ? std::atof(argv[15]) : NormalParams{}.wedge_angle;
  const double wedge_hedge = argc > 16 ? std::atof(argv[16]) : NormalParams{}.wedge_hedge;
  const double noise_sheets = argc > 17 ? std::atof(argv[17]) : NormalParams{}.noise_sheets;
  const double edge_angle = argc > 18 ? std::atof(argv[18]) : NormalParams{}.edge_angle;
  const double edge_hedge = argc > 19 ? std::atof(argv[19]) : NormalParams{}.edge_hedge;
  // Inputs read from each gt: folder (env BENCH_NORMALS_FILES, comma-separated; default the three
  // of the table; noisy_0.2.ply can be added).
  const auto noise_levels = std::getenv("BENCH_NORMALS_FILES") ? split(std::getenv("BENCH_NORMALS_FILES"))
                                                                : split("points.ply,noisy_0.5.ply,noisy_1.0.ply");
  Context ctx;
  if (const char* t = std::getenv("BENCH_THREADS"); t && *t) ctx.set_threads(std::atoi(t));  // same output, fewer cores
  std::printf("%zu points per part, PCA k=%d (CGAL: k for PCA and graph), orientation graph k=%d, noise sigma = "
              "fraction of the bbox diagonal\n", n, k, orient_k);
  std::printf("%-13s %6s %-12s %9s %7s %8s %9s %8s\n", "part", "noise", "method", "correct%", "wrong", "wrong120",
              "angle_deg", "time_s");
  auto run = [&](const std::string& name, double noise, const shapes::Sample& s) {
    for (const auto& m : methods) {
      const auto t0 = std::chrono::steady_clock::now();
      std::vector<Vec3> normals;
      std::string detail;
      if (m == "vis") {
        // Accuracy of the visibility votes alone, on our oriented normals.
        NormalParams p;
        auto r = estimate_normals(ctx, s.points, p);
        const double delta = average_spacing(ctx, s.points);
        const auto v = visibility_votes(ctx, s.points, r.normals, delta, r.diagnostics.noise);
        std::size_t sure = 0, bad = 0;
        for (std::size_t i = 0; i < v.vote.size(); ++i)
          if (v.vote[i] != 0) ++sure, bad += double(v.vote[i]) * r.normals[i].dot(s.normals[i]) < 0;
        std::printf("%-13s %5.1f%% %-12s decided %zu of %zu, wrong %zu, interior voxels %zu, voxel %.5f, noise %.5f\n",
                    name.c_str(), noise * 100, m.c_str(), sure, v.vote.size(), bad, v.interior_voxels, v.voxel,
                    r.diagnostics.noise);
        continue;
      }
      if (m == "cgal") {
        normals = bench::cgal_normals(s.points, nullptr, k);
      } else if (m == "cgal_ourpca") {
        NormalParams p;
        p.k = k;
        p.offset_tolerance = tolerance;
        const auto pca = pca_normals(ctx, s.points, p, 0);
        normals = bench::cgal_normals(s.points, &pca, k);
      } else {
        NormalParams p;
        p.k = k;
        p.orient_k = orient_k;
        p.consistency_passes = passes;
        p.offset_tolerance = tolerance;
        p.slab_share = slab_share;
        p.visibility = visibility;
        p.thin_tolerance = thin_tolerance;
        p.thin_gain = thin_gain;
        p.wall_reach = wall_reach;
        p.wall_separation = wall_separation;
        p.noise_clipped = noise_clipped;
        p.wedge_angle = wedge_angle;
        p.wedge_hedge = wedge_hedge;
        p.noise_sheets = noise_sheets;
        p.edge_angle = edge_angle;
        p.edge_hedge = edge_hedge;
        p.orientation = m;
        auto r = estimate_normals(ctx, s.points, p);
        normals = std::move(r.normals);
        detail = " k " + std::to_string(r.diagnostics.k) + " (sheets " + std::to_string(r.diagnostics.noise_sheet_ratio).substr(0, 4) + ")" + ", pca " + std::to_string(r.diagnostics.pca_seconds) + " s, orient " +
                 std::to_string(r.diagnostics.orient_seconds) + " s, relaxed " + std::to_string(r.diagnostics.relaxed) +
                 ", wall " + std::to_string(r.diagnostics.wall_points) + ", sheet edges " + std::to_string(r.diagnostics.sheet_edges) + ", wedge " + std::to_string(r.diagnostics.wedge_points) +
                 "/" + std::to_string(r.diagnostics.wedge_blended) +
                 ", edge " + std::to_string(r.diagnostics.edge_points) + "/" + std::to_string(r.diagnostics.edge_blended) + "/" + std::to_string(r.diagnostics.edge_refit) + "/" +
                 std::to_string(r.diagnostics.edge_flagged) + " ball " + std::to_string(int(r.diagnostics.edge_ball)) +
                 " sigma " + std::to_string(r.diagnostics.noise_sigma);
      }
      const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (const char* dump = std::getenv("BENCH_NORMALS_DUMP"); dump && *dump) {
        // One "nx ny nz" line per point, for diagnosis outside the bench.
        const std::string path = std::string(dump) + "/" + name + "_" + std::to_string(int(std::lround(noise * 1000))) +
                                 "_" + m + ".txt";
        if (std::FILE* f = std::fopen(path.c_str(), "w")) {
          for (const Vec3& v : normals) std::fprintf(f, "%.6f %.6f %.6f\n", v.x(), v.y(), v.z());
          std::fclose(f);
        }
      }
      const Score sc = score(normals, s.normals);
      std::printf("%-13s %5.1f%% %-12s %9.3f %7zu %8zu %9.2f %8.3f%s\n", name.c_str(), noise * 100, m.c_str(),
                  sc.correct, sc.wrong, sc.wrong120, sc.angle_deg, t, detail.c_str());
      std::fflush(stdout);
    }
  };
  if (argc > 3 && std::string(argv[3]).rfind("gt:", 0) == 0) {
    for (const auto& dir : split(std::string(argv[3]).substr(3))) {
      const std::string name = std::filesystem::path(dir).filename().string();
      for (const auto& [file, noise] :
           {std::pair{"points.ply", 0.0}, {"noisy_0.2.ply", 0.002}, {"noisy_0.5.ply", 0.005}, {"noisy_1.0.ply", 0.01}}) {
        if (!noise_levels.empty() && !has(noise_levels, file)) continue;
        const PointCloud c = io::read_point_cloud(dir + "/" + file);
        run(name, noise, shapes::Sample{c.positions, c.normals});
      }
    }
    return 0;
  }
  for (const auto& shape : shapes::builtin_shapes()) {
    if (!has(parts, shape.name)) continue;
    const double diag = shapes::bbox_diagonal(shapes::sample(shape.patches, 20000, 0, 1).points);
    for (double noise : {0.0, 0.005, 0.01}) run(shape.name, noise, shapes::sample(shape.patches, n, noise * diag, 42));
  }
  return 0;
}
