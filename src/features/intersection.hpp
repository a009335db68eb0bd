// Points on the intersection curve of two primitives and on the corner of three (paper §2.5):
// closed forms where they are simple, a Newton projection onto the implicit surfaces otherwise.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/types.hpp"
#include "primitives/primitive.hpp"

#include <optional>

namespace primrecon {

// Moves x onto {f_a = 0} ∩ {f_b = 0} (f = signed_distance). Closed forms for plane–plane (the
// closest point on the line) and for a plane perpendicular to the axis of a sphere/cylinder/cone
// (a circle: the closest point on it); otherwise Newton steps x ← x − J⁺f with J the 2×3 matrix of
// the two unit gradients, which converge to a nearby point of the curve. Empty when the surfaces do
// not meet near x (nearly tangent, or no convergence to |f| < tol within max_iter).
std::optional<Vec3> project_to_intersection(const Primitive& a, const Primitive& b, const Vec3& x,
                                            double tol = 1e-12, int max_iter = 50);

// Newton on three surfaces: the corner where the three primitives meet near x. Empty when the
// three gradients are nearly coplanar or Newton does not converge.
std::optional<Vec3> project_to_corner(const Primitive& a, const Primitive& b, const Primitive& c, const Vec3& x,
                                      double tol = 1e-12, int max_iter = 50);

// Unit tangent of the intersection curve at x (n_a × n_b); zero where the normals are parallel.
Vec3 intersection_tangent(const Primitive& a, const Primitive& b, const Vec3& x);

}  // namespace primrecon
