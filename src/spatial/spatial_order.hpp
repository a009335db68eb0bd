// A locality-preserving order of 3D points (Morton / Z-order curve).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/types.hpp"

#include <vector>

namespace primrecon {

// A permutation of 0..n-1 that visits the points along a Morton curve over their bounding box
// (21 bits per axis), ties in index order. Stages touch each point's neighbours over and over;
// with neighbours near each other in memory, a 300k-point cloud runs about 1.5x faster
// overall than in the scanner's (or a sampler's random) order. Non-finite points sort last.
std::vector<int> morton_order(const std::vector<Vec3>& points);

}  // namespace primrecon
