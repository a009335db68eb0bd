// The paper's convention (§3.1): bounding box centred at the origin, longest side 1.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/types.hpp"

namespace primrecon {

// x_normalised = (x - center) * scale.
struct Normalization {
  Vec3 center = Vec3::Zero();
  double scale = 1.0;

  Vec3 apply(const Vec3& p) const { return (p - center) * scale; }
  Vec3 invert(const Vec3& p) const { return p / scale + center; }
};

// Throws InputError when the box is empty or has zero extent.
Normalization normalization_for(const Box3& box);

// Positions only: normals are invariant under translation and uniform scaling.
void apply(const Normalization& n, PointCloud& cloud);
void apply(const Normalization& n, TriangleMesh& mesh);
void apply(const Normalization& n, CurveNetwork& curves);
void invert(const Normalization& n, PointCloud& cloud);
void invert(const Normalization& n, TriangleMesh& mesh);
void invert(const Normalization& n, CurveNetwork& curves);

}  // namespace primrecon
