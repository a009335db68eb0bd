// Per-point distances to one or more meshes (issue 6's diagnosis): for each point of POINTS, the
// distance to each MESH and the closest point there, written as raw little-endian doubles
// (point-major; per mesh: distance, x, y, z) to OUT,
// for a numpy script to read beside points.ply's labels.
//   bench_point_distances POINTS OUT MESH...
// SPDX-License-Identifier: GPL-3.0-or-later
#include "core/context.hpp"
#include "eval/surface_distance.hpp"
#include "io/io.hpp"

#include <fmt/format.h>

#include <fstream>
#include <string>
#include <vector>

using namespace primrecon;

int main(int argc, char** argv) {
  if (argc < 4) {
    fmt::print(stderr, "usage: bench_point_distances POINTS OUT MESH...\n");
    return 2;
  }
  Context ctx;
  const PointCloud points = io::read_point_cloud(argv[1]);
  std::vector<std::vector<ClosestPoint>> d;
  for (int a = 3; a < argc; ++a)
    d.push_back(SurfaceDistance(io::read_mesh(argv[a])).closest_all(ctx, points.positions));
  std::ofstream out(argv[2], std::ios::binary);
  for (std::size_t i = 0; i < points.size(); ++i)
    for (const auto& m : d) {
      out.write(reinterpret_cast<const char*>(&m[i].distance), sizeof(double));
      out.write(reinterpret_cast<const char*>(m[i].point.data()), 3 * sizeof(double));
    }
  return 0;
}
