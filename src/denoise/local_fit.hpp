// Stage 4's free-form fallback (our addition, paper §3.8): where a patch's primitive only
// approximates the surface, the point goes onto a local quadric fit of the input points instead of
// onto the primitive. Internal to src/denoise.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "denoise/denoise.hpp"
#include "spatial/kdtree.hpp"

#include <span>
#include <vector>

namespace primrecon::detail {

struct LocalFit {
  std::vector<char> off_primitive;  // per point: the local fit lies significantly off its primitive
  std::vector<Vec3> position;       // per point: the local fit's surface point along the normal (valid if off)
  std::vector<Vec3> normal;         // per point: the local fit's unit normal there, like the input's (valid if off)
  std::vector<double> offset;       // per point: signed distance of that point from its primitive (valid if off)
  std::size_t fitted = 0;           // usable fits in approximating patches (made on every 4th point)
  std::size_t patches = 0;          // patches with at least freeform_min_fraction of their fitted points off
  std::size_t rejected_scatter = 0; // fits not used: scatter above freeform_max_scatter × the patch's noise
                                    // scale, or in a patch where most fits' is
};

// For each non-feature point of a patch: a weighted least-squares height field of degree 2 over
// its neighbours within `freeform_radius` × δ whose normals are within max_normal_angle_deg (one
// side of a sharp edge), in the tangent frame of its normal. The point is off its primitive when
// the fit at the point lies more than `freeform_threshold` standard errors (from the fit's own
// residual scatter) from the primitive. `pts`, `nrm` are the input of eq. (3.1).
LocalFit local_quadric_fit(Context& ctx, const KdTree& tree, const std::vector<Vec3>& pts,
                           const std::vector<Vec3>& nrm, const std::vector<int>& seg,
                           const std::vector<char>& feature, std::span<const Primitive> prims, std::span<const double> patch_rms,
                           double delta, const DenoiseParams& prm);

}  // namespace primrecon::detail
