// Stage 4's pull towards the primitives (our addition to eq. 3.1): how far each patch's primitive is
// trusted, relabelling across sharp borders, and the pull's per-point weights and targets with the
// primitive's local bias. Internal to src/denoise.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "denoise/denoise.hpp"
#include "spatial/kdtree.hpp"

#include <span>
#include <vector>

namespace primrecon::detail {

// How far each patch's primitive is trusted, for the pull of our extended eq. (3.1).
struct PatchTrust {
  std::vector<double> trust;  // per segment, in [0, 1]
  std::vector<double> rms;    // per segment: robust fit scale (1.4826 × median |distance to the primitive|)
  std::vector<double> noise;  // per segment: robust local noise (offsets from the filtered neighbourhoods' means)
  double mean_ratio = 0;      // rms / noise averaged over the points of patches
};

PatchTrust patch_trust(const std::vector<int>& seg, const std::vector<char>& feature, const std::vector<Vec3>& pts,
                       const std::vector<Vec3>& nrm, const std::vector<int>& offsets, const std::vector<int>& nbr,
                       std::span<const Primitive> prims, double delta, const DenoiseParams& prm);

// Returns how many points changed patch; `nrm` and `seg` are updated.
std::size_t relabel_to_closest_primitive(Context& ctx, const KdTree& tree, const std::vector<Vec3>& pts,
                                         std::vector<Vec3>& nrm, std::vector<int>& seg,
                                         const std::vector<char>& feature, std::span<const Primitive> prims,
                                         const PatchTrust& t, double delta, const DenoiseParams& prm);

// Per-point pull weight λ_i (returned), target x_i (`target`, in δ) and local bias (`bias_out`, length).
std::vector<double> primitive_pull(Context& ctx, const KdTree& tree, const std::vector<int>& seg,
                                   const std::vector<char>& feature, const std::vector<int>& offsets,
                                   const std::vector<Vec3>& pts,
                                   const std::vector<Vec3>& nrm, std::span<const Primitive> prims,
                                   const PatchTrust& t, double delta, const DenoiseParams& prm,
                                   std::vector<double>& target, std::vector<double>& bias_out,
                                   DenoiseResult::Diagnostics& diag);

}  // namespace primrecon::detail
