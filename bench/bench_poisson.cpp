// Screened Poisson time and memory on analytic parts, per depth and solver thread count; and
// the whole of stage 1 (normals -> Poisson -> RVD -> repaired dual) per step.
//   bench_poisson [points=50000] [depths=7,8,9] [threads=1,2] [parts=box,sphere,...|all] [stage1=1]
// Peak RSS (the high-water mark) only grows, so the runs go from small to large depth; the
// CPU/wall ratio shows whether the solver really uses the threads it was given.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "analytic_shapes.hpp"

#include "connectivity/connectivity.hpp"
#include "core/memory.hpp"
#include "poisson/screened_poisson.hpp"

#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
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

double cpu_seconds() {
  rusage r{};
  getrusage(RUSAGE_SELF, &r);
  return double(r.ru_utime.tv_sec + r.ru_stime.tv_sec) + 1e-6 * double(r.ru_utime.tv_usec + r.ru_stime.tv_usec);
}

}  // namespace

int main(int argc, char** argv) {
  const std::size_t n = argc > 1 ? std::size_t(std::atol(argv[1])) : 50000;
  const auto depths = split(argc > 2 ? argv[2] : "7,8,9");
  const auto threads = split(argc > 3 ? argv[3] : "1,2");
  const auto parts = split(argc > 4 && std::string(argv[4]) != "all" ? argv[4] : "box,cylinder,sphere,thin_plate,l_shape,torus");
  const bool stage1 = argc > 5 ? std::atoi(argv[5]) != 0 : true;
  Context ctx;
  std::printf("screened Poisson (Open3D 0.16), %zu points with exact normals\n", n);
  std::printf("%-11s %5s %7s %8s %8s %9s %8s %8s %s\n", "part", "depth", "threads", "wall_s", "cpu_s", "peak_MB",
              "faces", "closed", "components");
  for (const auto& shape : shapes::builtin_shapes()) {
    if (std::find(parts.begin(), parts.end(), shape.name) == parts.end()) continue;
    const auto s = shapes::sample(shape.patches, n, 0, 42);
    PointCloud cloud;
    cloud.positions = s.points;
    cloud.normals = s.normals;
    for (const auto& d : depths)
      for (const auto& t : threads) {
        PoissonParams p;
        p.depth = std::atoi(d.c_str());
        p.threads = std::atoi(t.c_str());
        const double c0 = cpu_seconds();
        const auto w0 = std::chrono::steady_clock::now();
        const PoissonResult r = screened_poisson(ctx, cloud, p);
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
        std::printf("%-11s %5d %7d %8.3f %8.3f %9.1f %8zu %8s %zu\n", shape.name.c_str(), p.depth, r.diagnostics.threads,
                    wall, cpu_seconds() - c0, peak_resident_memory_mb(), r.diagnostics.faces,
                    r.diagnostics.topology.closed_manifold() ? "yes" : "NO", r.diagnostics.topology.components);
        std::fflush(stdout);
      }
  }
  if (!stage1) return 0;
  std::printf("\nstage 1 end to end (build_connectivity, default parameters), %zu clean points\n", n);
  std::printf("%-11s %8s %8s %8s %8s %8s %9s %9s %7s %7s\n", "part", "normals", "poisson", "rvd", "total", "cpu_s",
              "correct%", "graph_ok", "bnd_e", "nm_e");
  for (const auto& shape : shapes::builtin_shapes()) {
    if (std::find(parts.begin(), parts.end(), shape.name) == parts.end()) continue;
    const auto s = shapes::sample(shape.patches, n, 0, 42);
    PointCloud cloud;
    cloud.positions = s.points;
    const double c0 = cpu_seconds();
    const ConnectivityResult r = build_connectivity(ctx, cloud, ConnectivityParams{});
    std::size_t good = 0;
    for (std::size_t i = 0; i < n; ++i) good += r.normals[i].dot(s.normals[i]) > 0;
    const auto& d = r.diagnostics;
    std::printf("%-11s %8.3f %8.3f %8.3f %8.3f %8.3f %9.3f %9s %7zu %7zu  (%zu points in no face, %zu components)\n",
                shape.name.c_str(), d.seconds_normals, d.seconds_poisson, d.seconds_rvd, d.seconds_total,
                cpu_seconds() - c0, 100.0 * double(good) / double(n), d.graph_topology.closed_manifold() ? "yes" : "NO",
                d.graph_topology.boundary_edges, d.graph_topology.non_manifold_edges, d.hidden_points,
                d.graph_topology.components);
    std::fflush(stdout);
  }
  return 0;
}
