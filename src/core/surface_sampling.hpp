// Area-uniform random points on a triangle mesh (no normals, no labels: synth's sample_by_area does
// that for ground truth). Deterministic for a given seed.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/types.hpp"

#include <cstdint>
#include <vector>

namespace primrecon {

// `n` points, each on a face picked with probability proportional to its area, uniform inside it.
std::vector<Vec3> sample_surface(const TriangleMesh& mesh, std::size_t n, std::uint64_t seed);

}  // namespace primrecon
