// Least-squares fitting of the four primitive types to a patch of points with normals (paper §2.5):
// a robust closed-form first estimate from points and normals, then Levenberg–Marquardt on the
// geometric distances, and a type selection that prefers the simpler model.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/params.hpp"
#include "core/types.hpp"
#include "primitives/primitive.hpp"

#include <limits>
#include <vector>

namespace primrecon {

// The points of one patch: `points[indices[i]]` (all points when indices is null), with
// `normals` either empty or as long as `points`. Normal orientation does not matter.
struct FitData {
  const std::vector<Vec3>& points;
  const std::vector<Vec3>& normals;
  const std::vector<int>* indices = nullptr;

  std::size_t size() const { return indices ? indices->size() : points.size(); }
  int index(std::size_t i) const { return indices ? (*indices)[i] : int(i); }
  const Vec3& point(std::size_t i) const { return points[std::size_t(index(i))]; }
  bool has_normals() const { return !normals.empty(); }
  const Vec3& normal(std::size_t i) const { return normals[std::size_t(index(i))]; }
};

struct Fit {
  Primitive primitive;
  bool valid = false;  // false: too few points, degenerate configuration, or a degenerate primitive
  double rms = std::numeric_limits<double>::infinity();         // RMS geometric distance (length)
  double normal_rms = std::numeric_limits<double>::infinity();  // RMS angle between point and
                                                                // primitive normals (radians, unsigned)
  int iterations = 0;                                           // Levenberg–Marquardt iterations
};

struct FitParams {
  // Noise floor of the distance residual (length); 0 = 1e-3 × the patch's bbox diagonal. Below
  // it, RMS differences between models do not count (default 0).
  double noise = 0.0;
  // Angular noise floor of the normal residual (radians, default 0.05).
  double normal_noise = 0.05;
  // A more complex model (plane < sphere < cylinder < cone) must lower the penalised cost by this
  // fraction per extra complexity step to be chosen (dimensionless, default 0.15).
  double margin = 0.15;
  // Spheres, cylinders and cone apices farther than this many patch diagonals are degenerate
  // (a plane or a cylinder describes them) (default 20).
  double max_radius = 20.0;
  // Cones narrower than this half-angle are cylinders, wider than (90° − it) planes (degrees,
  // default 3).
  double min_cone_angle = 3.0;
  // A patch typed sphere that is a ring band this narrow as seen from the sphere's centre (the
  // spread of its polar angles about the band's axis, as the width of a uniform band) becomes the
  // cone or cylinder tangent to the sphere along the band, when that fits at least as well before
  // the complexity penalty: chamfers and short rims, not spherical zones (degrees, default 30;
  // 0 = off).
  double ring_band_deg = 30.0;
  int max_iterations = 40;   // Levenberg–Marquardt iteration cap (default 40)
  // Levenberg–Marquardt stops when an accepted step lowers Σ d² by at most this fraction
  // (dimensionless, default 1e-8).
  double tolerance = 1e-8;
  int max_points = 4000;     // larger patches are fitted on an even subsample (default 4000)

  void visit(ParamVisitor& v) {
    v.field("noise", noise, "distance noise floor for type selection (length; 0 = 1e-3 x patch diagonal)");
    v.field("normal_noise", normal_noise, "normal noise floor for type selection (radians)");
    v.field("margin", margin, "required cost reduction per complexity step to pick a more complex type");
    v.field("max_radius", max_radius, "radius / apex distance beyond which a primitive is degenerate (patch diagonals)");
    v.field("min_cone_angle", min_cone_angle, "cone half-angles below this are cylinders (degrees)");
    v.field("ring_band_deg", ring_band_deg,
            "sphere fits of ring bands narrower than this become their tangent cone or cylinder (degrees; 0 = off)");
    v.field("max_iterations", max_iterations, "Levenberg-Marquardt iteration cap");
    v.field("tolerance", tolerance, "Levenberg-Marquardt stops when a step lowers the squared distances by at most this fraction");
    v.field("max_points", max_points, "patches larger than this are fitted on an even subsample");
  }
};

Fit fit_plane(const FitData& data, const FitParams& params = {});
Fit fit_sphere(const FitData& data, const FitParams& params = {});
Fit fit_cylinder(const FitData& data, const FitParams& params = {});
Fit fit_cone(const FitData& data, const FitParams& params = {});
Fit fit_type(PrimitiveType type, const FitData& data, const FitParams& params = {});

// Fits all four types and keeps the simplest one that is not clearly worse (see fit.cpp, and
// docs/method.md "Stage 2"). Invalid only when even a plane cannot be fitted (< 3 points).
Fit fit_best(const FitData& data, const FitParams& params = {});

// Levenberg–Marquardt refinement of `initial` on the patch's geometric distances.
Fit refine_fit(const FitData& data, const Primitive& initial, const FitParams& params = {});

// RMS distance and RMS unsigned normal angle of the patch to a primitive (fills a Fit).
Fit evaluate_fit(const FitData& data, const Primitive& primitive);

// The cost fit_best compares: distance and normal residuals over their noise floors, times the
// complexity penalty (1 + margin)^rank.
double selection_cost(const Fit& fit, double noise, const FitParams& params);

}  // namespace primrecon
