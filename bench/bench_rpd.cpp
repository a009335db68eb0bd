// Restricted Voronoi diagram + dual on a fine torus mesh (about two triangles per seed, like a
// Poisson surface) with seeds sampled near it: wall time per step, CPU time, peak RSS, dual topology.
// Usage: bench_rpd [sizes...] [--threads N] [--weights] [--mesh FILE] [--sheet-angle DEG] [--max-hole N]
//                  [--all-pieces] (keep every piece of a split cell, not only the seed's)
//   default sizes 10000 50000 100000 1000000; with --mesh, seeds are sampled area-uniformly on that
//   mesh (no noise) and the mesh itself is the surface (a real CAD part with sharp edges).
// SPDX-License-Identifier: GPL-3.0-or-later
#include "core/memory.hpp"
#include "core/mesh_topology.hpp"
#include "core/surface_sampling.hpp"
#include "io/io.hpp"
#include "core/random.hpp"
#include "rpd/restricted_power_diagram.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

using namespace primrecon;

namespace {

constexpr double kR = 1.0, kr = 0.35, kPi = 3.14159265358979323846;

Vec3 torus_point(double u, double v, double offset = 0.0) {
  const double rr = kr + offset;
  return {(kR + rr * std::cos(v)) * std::cos(u), (kR + rr * std::cos(v)) * std::sin(u), rr * std::sin(v)};
}

// nu x nv grid, nu/nv ~ R/r so triangles are near-isotropic; 2 nu nv triangles, outward.
TriangleMesh torus_mesh(std::size_t triangles) {
  const double ratio = kR / kr;
  const int nv = std::max(8, int(std::sqrt(double(triangles) / (2.0 * ratio))));
  const int nu = std::max(8, int(double(triangles) / (2.0 * nv)));
  TriangleMesh m;
  for (int a = 0; a < nu; ++a)
    for (int b = 0; b < nv; ++b) m.vertices.push_back(torus_point(2 * kPi * a / nu, 2 * kPi * b / nv));
  auto id = [&](int a, int b) { return (a % nu) * nv + (b % nv); };
  for (int a = 0; a < nu; ++a)
    for (int b = 0; b < nv; ++b) {
      m.faces.push_back({id(a, b), id(a + 1, b), id(a + 1, b + 1)});
      m.faces.push_back({id(a, b), id(a + 1, b + 1), id(a, b + 1)});
    }
  return m;
}

std::vector<Vec3> torus_seeds(std::size_t n, std::uint64_t seed) {
  Rng rng = make_rng(seed);
  const double area = 4 * kPi * kPi * kR * kr;
  const double spacing = std::sqrt(area / double(n));
  std::vector<Vec3> s;
  s.reserve(n);
  while (s.size() < n) {
    const double u = 2 * kPi * uniform01(rng), v = 2 * kPi * uniform01(rng);
    if (uniform01(rng) * (kR + kr) > kR + kr * std::cos(v)) continue;  // area-uniform
    s.push_back(torus_point(u, v, 0.1 * spacing * standard_normal(rng)));
  }
  return s;
}

// User + system CPU seconds of the whole process: on a loaded shared machine wall time says more
// about the neighbours than about us.
double cpu_seconds() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return double(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) + 1e-6 * double(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::size_t> sizes;
  int threads = 0;
  bool weighted = false;
  std::string mesh_path;
  RpdParams params;
  params.keep_cells = std::getenv("BENCH_RPD_DEBUG") != nullptr;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg == "--threads" && a + 1 < argc) {
      threads = std::atoi(argv[++a]);
    } else if (arg == "--mesh" && a + 1 < argc) {
      mesh_path = argv[++a];
    } else if (arg == "--sheet-angle" && a + 1 < argc) {
      params.sheet_angle = std::atof(argv[++a]);
    } else if (arg == "--max-hole" && a + 1 < argc) {
      params.max_hole_edges = std::atoi(argv[++a]);
    } else if (arg == "--all-pieces") {
      params.seed_component_only = false;
    } else if (arg == "--weights") {
      weighted = true;
    } else if (arg.find_first_not_of("0123456789") == std::string::npos && std::atoll(arg.c_str()) > 0) {
      sizes.push_back(std::size_t(std::atoll(arg.c_str())));
    } else {
      std::fprintf(stderr,
                   "usage: bench_rpd [SEEDS...] [--threads N] [--mesh FILE] [--sheet-angle DEG] [--max-hole N] "
                   "[--all-pieces] [--weights]\n(default seeds: 10000 50000 100000 1000000)\n");
      return arg == "--help" || arg == "-h" ? 0 : 2;
    }
  }
  if (sizes.empty()) sizes = {10000, 50000, 100000, 1000000};
  Context ctx;
  ctx.set_threads(threads);
  TriangleMesh part;
  if (!mesh_path.empty()) {
    part = io::read_mesh(mesh_path);
    std::printf("# bench_rpd: %s (%zu faces), seeds sampled on it, threads=%d%s\n", mesh_path.c_str(), part.faces.size(),
                ctx.threads(), weighted ? ", random weights in [0, spacing^2]" : "");
  } else {
    std::printf("# bench_rpd: torus R=1 r=0.35, surface = 2x seeds triangles, seeds with 0.1 spacing normal noise,"
                " threads=%d%s\n", ctx.threads(), weighted ? ", random weights in [0, spacing^2]" : "");
  }
  std::printf("%9s %9s %8s %8s %8s %8s %8s %9s %8s %8s %6s %6s %6s %6s %7s\n", "seeds", "faces", "proj_s", "cells_s",
              "repair_s", "total_s", "cpu_s", "peakMB", "raw", "dual", "nmrem", "holes", "added", "left", "closed");
  for (std::size_t n : sizes) {
    const TriangleMesh surface = mesh_path.empty() ? torus_mesh(2 * n) : part;
    const std::vector<Vec3> seeds = mesh_path.empty() ? torus_seeds(n, 42) : sample_surface(part, n, 42);
    std::vector<double> w;
    if (weighted) {
      const double sp2 = surface_area(surface) / double(n);
      Rng rng = make_rng(7);
      for (std::size_t i = 0; i < n; ++i) w.push_back(uniform01(rng) * sp2);
    }
    const double cpu0 = cpu_seconds();
    const auto t0 = std::chrono::steady_clock::now();
    const RpdResult res = restricted_power_diagram(ctx, surface, seeds, w, params);
    const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double cpu = cpu_seconds() - cpu0;
    const MeshTopology topo = mesh_topology(res.dual);
    const RpdDiagnostics& d = res.diagnostics;
    std::printf("%9zu %9zu %8.3f %8.3f %8.3f %8.3f %8.3f %9.0f %8zu %8zu %6zu %6zu %6zu %6zu %7s\n", n,
                surface.faces.size(), d.seconds_projection, d.seconds_cells, d.seconds_repair, total, cpu, peak_resident_memory_mb(),
                d.dual_raw, res.dual.faces.size(), d.nonmanifold_removed + d.nonmanifold_vertex_removed,
                d.holes_filled, d.hole_triangles_added, d.holes_left, topo.closed_manifold() ? "yes" : "NO");
    std::printf("#   exact fallbacks %zu, ties %zu, refetches %zu, hidden %zu, isolated %zu, flips %zu, "
                "boundary %zu, nm edges %zu, nm vertices %zu, euler %ld, split cells %zu, dropped pieces %zu, pinched %zu, isolated inserted %zu\n",
                d.exact_fallbacks, d.perturbed_ties, d.neighbour_refetches, res.hidden_seeds.size(), d.isolated_seeds,
                d.orientation_flips, topo.boundary_edges, topo.non_manifold_edges, topo.non_manifold_vertices,
                long(res.dual.vertices.size()) - long(topo.edges) + long(res.dual.faces.size()), d.split_cells,
                d.dropped_pieces, d.pinched_seeds_inserted, d.isolated_inserted);
    if (std::getenv("BENCH_RPD_DEBUG")) {
      std::vector<int> in_dual(n, 0), in_rdt(n, 0);
      for (const Triangle& t : res.dual.faces)
        for (int v : t) ++in_dual[std::size_t(v)];
      for (const Triangle& t : res.rdt)
        for (int v : t) ++in_rdt[std::size_t(v)];
      for (std::size_t i = 0; i < n; ++i) {
        if (in_dual[i]) continue;
        std::printf("#   isolated seed %zu at (%.6g %.6g %.6g): %d raw triangles:", i, seeds[i].x(), seeds[i].y(),
                    seeds[i].z(), in_rdt[i]);
        for (const Triangle& t : res.rdt)
          if (t[0] == int(i) || t[1] == int(i) || t[2] == int(i)) std::printf(" (%d %d %d)", t[0], t[1], t[2]);
        std::printf("\n");
        for (const RestrictedCell& c : res.cells) {
          if (c.seed != int(i)) continue;
          const Triangle& f = surface.faces[std::size_t(c.surface_face)];
          const Vec3 nf = (surface.vertices[std::size_t(f[1])] - surface.vertices[std::size_t(f[0])])
                              .cross(surface.vertices[std::size_t(f[2])] - surface.vertices[std::size_t(f[0])])
                              .normalized();
          std::printf("#     piece on face %d (normal %.3f %.3f %.3f), %zu vertices:", c.surface_face, nf.x(), nf.y(),
                      nf.z(), c.polygon.size());
          for (const Vec3& x : c.polygon) std::printf(" (%.5f %.5f %.5f)", x.x(), x.y(), x.z());
          std::printf("\n");
        }
        for (std::size_t j = 0; j < n; ++j)
          if (j != i && (seeds[j] - seeds[i]).norm() < 1e-9)
            std::printf("#     seed %zu is at distance %.3g\n", j, (seeds[j] - seeds[i]).norm());
      }
    }
    std::fflush(stdout);
  }
  return 0;
}
