// CGAL baselines for bench/run, on files, so that the suite drives them like the primrecon CLI:
//   baseline_cgal jet    IN OUT.ply [--k 18]
//       CGAL jet smoothing, then PCA normals of the smoothed points (our stage-1 estimator), each
//       signed like IN's normal of the same point; OUT = points + normals, for `primrecon poisson`.
//   baseline_cgal ear    IN OUT.ply [--factor 2] [--sharpness 25] [--edge-sensitivity 1] [--radius 3]
//       CGAL edge-aware upsampling to factor x the points (radius in multiples of the average
//       spacing δ); OUT = input + inserted points with normals, for `primrecon poisson`.
//   baseline_cgal ransac IN OUTDIR [--noise 0.005] [--min-points N] [--cluster F]
//   baseline_cgal rg     IN OUTDIR [--noise 0.005] [--min-points N]
//       CGAL Efficient RANSAC (planes, spheres, cylinders, cones) / region growing (planes);
//       OUTDIR/points.ply (int properties segment, primitive_type) + OUTDIR/primitives.json, for
//       `primrecon eval --primitives`. --noise = σ as a fraction of the bbox diagonal; the settings
//       of bench_segmentation: ε = max(3σ, 0.4%) of the diagonal, cluster ε = F·3δ (F = 1), smallest
//       shape N = max(20, points/1000).
// IN must carry oriented normals (`primrecon normals` output). Global: --threads N (default 2).
// Prints one JSON line: {"method", "points_in", "points_out", "seconds"} (seconds of the CGAL step).
// Exit codes as the CLI: 2 usage, 3 bad input, 4 internal.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "bench_denoise_cgal.hpp"
#include "bench_segmentation_cgal.hpp"

#include "connectivity/normals.hpp"
#include "core/context.hpp"
#include "core/errors.hpp"
#include "io/io.hpp"
#include "pipeline/report.hpp"
#include "spatial/kdtree.hpp"

#include <fmt/format.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

using namespace primrecon;

namespace {

double since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

double number(const std::map<std::string, std::string>& opt, const std::string& key, double fallback) {
  auto it = opt.find(key);
  if (it == opt.end()) return fallback;
  try {
    std::size_t used = 0;
    const double v = std::stod(it->second, &used);
    if (used != it->second.size()) throw std::invalid_argument(key);
    return v;
  } catch (const std::exception&) {
    throw UsageError(fmt::format("{} expects a number, got '{}'", key, it->second));
  }
}

PointCloud read_oriented(const std::string& path) {
  PointCloud c = io::read_point_cloud(path);
  if (!c.has_normals()) throw InputError(fmt::format("{}: no normals (run `primrecon normals` first)", path));
  if (c.size() < 20) throw InputError(fmt::format("{}: {} points, too few", path, c.size()));
  return c;
}

void print_line(const std::string& method, std::size_t in, std::size_t out, double seconds) {
  std::printf("{\"method\": \"%s\", \"points_in\": %zu, \"points_out\": %zu, \"seconds\": %.4f}\n", method.c_str(), in,
              out, seconds);
}

int jet(Context& ctx, const std::string& in, const std::string& out, const std::map<std::string, std::string>& opt) {
  const PointCloud c = read_oriented(in);
  const int k = int(number(opt, "--k", 18));
  if (k < 6) throw UsageError("--k must be at least 6");
  const auto t0 = std::chrono::steady_clock::now();
  PointCloud r;
  r.positions = bench::cgal_jet_smooth(c.positions, k);
  const double jet_seconds = since(t0);
  // Normals of the smoothed points with our stage-1 PCA (same estimator as the Poisson baseline),
  // each signed like the input normal of the same point: jet smoothing moves points by a fraction of δ.
  const NormalParams np;
  r.normals = pca_normals(ctx, r.positions, np, average_spacing(ctx, r.positions));
  for (std::size_t i = 0; i < r.size(); ++i)
    if (r.normals[i].dot(c.normals[i]) < 0) r.normals[i] = -r.normals[i];
  io::write_point_cloud(out, r);
  print_line("jet", c.size(), r.size(), jet_seconds);
  return 0;
}

int ear(Context& ctx, const std::string& in, const std::string& out, const std::map<std::string, std::string>& opt) {
  const PointCloud c = read_oriented(in);
  const double factor = number(opt, "--factor", 2), sharpness = number(opt, "--sharpness", 25),
               sensitivity = number(opt, "--edge-sensitivity", 1), radius = number(opt, "--radius", 3);
  if (factor < 1 || factor > 16) throw UsageError("--factor must be in [1, 16]");
  if (radius <= 0) throw UsageError("--radius must be positive");
  const double delta = average_spacing(ctx, c.positions);
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<Vec3> normals;
  const std::vector<Vec3> pts = bench::cgal_ear_upsample(c.positions, c.normals, sharpness, sensitivity, radius * delta,
                                                         std::size_t(factor * double(c.size())), &normals);
  const double seconds = since(t0);
  PointCloud r;
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (normals[i].allFinite() && normals[i].squaredNorm() > 0.5) {  // CGAL leaves no normal on a failed insert
      r.positions.push_back(pts[i]);
      r.normals.push_back(normals[i]);
    }
  io::write_point_cloud(out, r);
  print_line("ear", c.size(), r.size(), seconds);
  return 0;
}

int segment(Context& ctx, const std::string& method, const std::string& in, const std::string& outdir,
            const std::map<std::string, std::string>& opt) {
  const PointCloud c = read_oriented(in);
  const double noise = number(opt, "--noise", 0.005);
  if (noise < 0 || noise > 0.1) throw UsageError("--noise must be in [0, 0.1] (fraction of the bbox diagonal)");
  const double diag = bounding_box(c.positions).diagonal();
  bench::BaselineSettings s;  // as bench_segmentation
  s.epsilon = std::max(3 * noise * diag, 0.004 * diag);
  s.cluster_epsilon = 3 * average_spacing(ctx, c.positions);
  s.normal_degrees = noise > 0 ? 35 : 25;
  s.min_points = int(number(opt, "--min-points", std::max(20.0, double(c.size()) / 1000)));
  s.cluster_epsilon *= number(opt, "--cluster", 1.0);
  s.seed = ctx.seed;
  const bench::BaselineResult b = method == "ransac" ? bench::cgal_efficient_ransac(c.positions, c.normals, s)
                                                     : bench::cgal_region_growing_planes(c.positions, c.normals, s);
  PointCloud r;
  r.positions = c.positions;
  r.normals = c.normals;
  r.labels["segment"] = b.segment;
  std::vector<int> type(c.size(), -1), count(b.primitives.size(), 0);
  for (std::size_t i = 0; i < c.size(); ++i)
    if (b.segment[i] >= 0) {
      type[i] = int(b.primitives[std::size_t(b.segment[i])].type);
      ++count[std::size_t(b.segment[i])];
    }
  r.labels["primitive_type"] = type;
  std::filesystem::create_directories(outdir);
  io::write_point_cloud((std::filesystem::path(outdir) / "points.ply").string(), r);
  io::write_text((std::filesystem::path(outdir) / "primitives.json").string(),
                 primitives_json(b.primitives, count, {}).dump(1));
  print_line(method, c.size(), b.primitives.size(), b.seconds);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const char* usage =
      "usage: baseline_cgal {jet|ear} IN OUT.ply [options] | baseline_cgal {ransac|rg} IN OUTDIR [--noise S]\n"
      "       global options: --threads N (default 2), --seed S (default 1); see the head of bench/baseline_cgal.cpp\n";
  if (argc < 4) {
    std::fputs(usage, stderr);
    return 2;
  }
  const std::string method = argv[1], in = argv[2], out = argv[3];
  std::map<std::string, std::string> opt;
  for (int a = 4; a < argc; a += 2) {
    if (a + 1 >= argc || std::string(argv[a]).rfind("--", 0) != 0) {
      std::fprintf(stderr, "bad argument '%s'\n%s", argv[a], usage);
      return 2;
    }
    opt[argv[a]] = argv[a + 1];
  }
  try {
    static const std::vector<std::string> known{"--k",      "--factor", "--sharpness", "--edge-sensitivity",
                                                "--radius", "--noise",  "--threads",   "--seed", "--min-points", "--cluster"};
    for (const auto& [k, v] : opt)
      if (std::find(known.begin(), known.end(), k) == known.end()) throw UsageError("unknown option " + k);
    const int threads = int(number(opt, "--threads", 2));
    if (threads < 1) throw UsageError("--threads must be at least 1");
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
    Context ctx;
    ctx.set_threads(threads);
    ctx.seed = std::uint64_t(number(opt, "--seed", 1));
    ctx.on_log = [](LogLevel l, std::string_view m) {
      if (l >= LogLevel::warning) std::fprintf(stderr, "%.*s\n", int(m.size()), m.data());
    };
    if (method == "jet") return jet(ctx, in, out, opt);
    if (method == "ear") return ear(ctx, in, out, opt);
    if (method == "ransac" || method == "rg") return segment(ctx, method, in, out, opt);
    throw UsageError("unknown method " + method);
  } catch (const Error& e) {
    std::fprintf(stderr, "baseline_cgal: %s\n", e.what());
    return int(e.exit_code());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "baseline_cgal: internal error: %s\n", e.what());
    return 4;
  }
}
