// CGAL baselines of stage 2 (CGAL headers only in bench_segmentation_cgal.cpp): Efficient RANSAC
// (planes, spheres, cylinders, cones) and region growing on points (planes).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/types.hpp"
#include "primitives/primitive.hpp"

#include <cstdint>
#include <vector>

namespace primrecon::bench {

struct BaselineSettings {
  double epsilon = 0.01;          // max point-to-shape distance (length)
  double cluster_epsilon = 0.02;  // RANSAC connectivity distance (length)
  double normal_degrees = 25;     // max normal deviation
  int min_points = 100;           // smallest shape
  int k = 12;                     // region growing neighbours
  std::uint64_t seed = 1;
};

struct BaselineResult {
  std::vector<int> segment;             // per point, -1 unassigned
  std::vector<Primitive> primitives;    // per segment
  double seconds = 0;
};

BaselineResult cgal_efficient_ransac(const std::vector<Vec3>& points, const std::vector<Vec3>& normals,
                                     const BaselineSettings& s);
BaselineResult cgal_region_growing_planes(const std::vector<Vec3>& points, const std::vector<Vec3>& normals,
                                          const BaselineSettings& s);

}  // namespace primrecon::bench
