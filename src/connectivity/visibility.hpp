// Inside/outside test for normal orientation: an occupancy grid of the points, its exterior by
// flood fill from the grid's border, and per point which of ±n leads out (stage T1, departure
// from the paper; see docs/method.md, "Visibility votes").
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/types.hpp"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace primrecon {

struct VisibilityParams {
  // Voxel edge in multiples of the average spacing δ (default 2: about four points per voxel of
  // surface, so that with one voxel of dilation the shell of the samples is closed).
  double voxel = 2.0;
  // Dilation of the occupied voxels, in voxels (default 1; closes the gaps between samples).
  int dilation = 1;
  // Probe length along ±n, in multiples of σ (the noise level) on top of 4 voxels (default 6:
  // a probe starts up to ~3σ off the surface and must cross the shell's far half).
  double probe_sigma = 6.0;
  // Cap on the grid size, in voxels (default 2^26 = 64M bytes; the voxel grows beyond it).
  std::size_t max_voxels = std::size_t(1) << 26;
};

struct VisibilityVotes {
  // Per point: +1 = the exterior lies along +n and the interior along −n (n points outward),
  // −1 = the reverse, 0 = the grid cannot tell (both sides outside: a thin wall, a leaking shell,
  // an open surface; or no empty voxel within the probe).
  std::vector<std::int8_t> vote;
  std::size_t interior_voxels = 0;  // 0 = nothing is enclosed: every vote is 0
  double voxel = 0;                 // voxel edge, input units
};

// `spacing` = δ, `sigma` = noise level (both input units, sigma may be 0).
VisibilityVotes visibility_votes(Context& ctx, const std::vector<Vec3>& points, const std::vector<Vec3>& normals,
                                 double spacing, double sigma, const VisibilityParams& params = {});

}  // namespace primrecon
