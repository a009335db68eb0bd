// After T4's projection (our addition, issue 7): points stage 4 put on a local fit of a free-form
// face (the free-form fallback, denoise freeform_radius) are smoothed against their neighbours.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/types.hpp"
#include "pipeline/projection.hpp"
#include "primitives/primitive.hpp"

#include <span>
#include <vector>

namespace primrecon {

// Each point whose projection flag (project_onto_primitives' on_primitive) is 2 moves along its
// primitive's normal to the Gaussian-weighted (σ = radius / 2) mean of its non-feature neighbours'
// heights over that primitive (signed distance minus its own), over the neighbours within
// `radius` whose normals are within `max_angle_deg` of its own (the same side of a sharp edge),
// itself included; `passes` Jacobi passes. Heights over the primitive, not over the tangent plane:
// the curvature the primitive explains does not shrink (a bolt hole 5δ in radius lost a δ in six
// passes over the tangent plane). A point without a primitive (segment label outside
// `primitives`) uses its tangent plane. The other points stay, except, with `spread`, the non-feature
// points within `radius` of such a point. Returns the number of points moved. Needs labels
// "is_feature" and "segment"; deterministic for any thread count. With `max_shift` > 0 (a length)
// no point moves farther than that in all (0 = no bound).
std::size_t smooth_fitted_points(Context& ctx, PointCloud& points, const std::vector<char>& on_primitive,
                                 std::span<const Primitive> primitives, double radius, double max_angle_deg,
                                 int passes, bool spread = false, double max_shift = 0.0);

// With ProjectionParams' freeform_smooth_* settings, as reconstruct and `primrecon denoise` call it: the radius
// in units of δ (delta), the shift bound in units of the noise scale (noise_scale, length).
std::size_t smooth_fitted_points(Context& ctx, PointCloud& points, const std::vector<char>& on_primitive,
                                 std::span<const Primitive> primitives, const ProjectionParams& params, double delta,
                                 double noise_scale);

}  // namespace primrecon
