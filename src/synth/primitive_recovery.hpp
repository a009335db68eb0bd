// Exact primitive parameters from points and unit normals sampled on an analytic surface.
// OCC (through gmsh) names a face's surface type but not its parameters; these closed-form
// least-squares solutions recover them to rounding error when the samples are exact.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "primitives/primitive.hpp"

#include <vector>

namespace primrecon::synth {

// At least 6 samples spread over the surface (a 2D grid in parameter space). The normals' sign
// does not matter. Returns the primitive and sets `residual` to the largest |signed distance|
// of the samples; the caller decides whether that is exact enough.
Primitive recover_primitive(PrimitiveType type, const std::vector<Vec3>& points, const std::vector<Vec3>& normals,
                            double* residual);

}  // namespace primrecon::synth
