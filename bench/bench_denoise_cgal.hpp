// CGAL Point_set_processing_3 baselines for bench_denoise and bench_features (CGAL headers live
// only in bench_denoise_cgal.cpp: they compile slowly).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/types.hpp"

#include <vector>

namespace primrecon::bench {

std::vector<Vec3> cgal_jet_smooth(const std::vector<Vec3>& points, int k);
// `iterations` passes of bilateral_smooth_point_set (normals are updated between passes).
std::vector<Vec3> cgal_bilateral_smooth(const std::vector<Vec3>& points, const std::vector<Vec3>& normals, int k,
                                        double sharpness_deg, int iterations);
// The points that vcm_is_on_feature_edge flags (compute_vcm with the given radii).
std::vector<Vec3> cgal_vcm_feature_points(const std::vector<Vec3>& points, double offset_radius,
                                          double convolution_radius, double threshold);
// edge_aware_upsample_point_set to `total` points; returns input + inserted points, and their
// normals (input normals, then CGAL's normals of the inserted points) in `normals_out` if given.
std::vector<Vec3> cgal_ear_upsample(const std::vector<Vec3>& points, const std::vector<Vec3>& normals,
                                    double sharpness_deg, double edge_sensitivity, double neighbor_radius,
                                    std::size_t total, std::vector<Vec3>* normals_out = nullptr);

}  // namespace primrecon::bench
