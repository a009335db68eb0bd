// Weights of the restricted power diagram reconstruction (paper §2.7, equation 3.2), and the
// alternatives the benchmark compares them with.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/params.hpp"
#include "core/types.hpp"

#include <string>
#include <vector>

namespace primrecon {

struct PowerWeightParams {
  // "adaptive" (equation 3.2), "rfeps" (fixed: feature r², others (r/3)²) or "none" (RVD).
  // Default "adaptive".
  std::string scheme = "adaptive";
  // ω of the paper's Table 4: scales every weight. Unitless, default 1.
  double omega = 1.0;
  // Neighbours whose normals give the maximum angle of equation (3.2). Default 8.
  int k = 8;
  // Radius r of the RFEPS-style scheme, in multiples of the spacing δ. Default 2.
  double rfeps_radius = 2.0;

  void visit(ParamVisitor& v) {
    v.field("scheme", scheme, "power weights: adaptive (eq. 3.2), rfeps (fixed r², (r/3)²) or none (RVD)");
    v.field("omega", omega, "scale ω of every weight (unitless)");
    v.field("k", k, "neighbours for the maximum normal angle of eq. 3.2");
    v.field("rfeps_radius", rfeps_radius, "radius r of the rfeps scheme, in multiples of the spacing δ");
  }
};

// Power weights w_i (squared length: the power distance is |x - p_i|² - w_i).
// Equation (3.2) gives w in units of δ, which cannot be added to a squared distance; we read it
// as w_i = ω δ² a_i with a_i = max_{j∈kNN(i)} angle(n_i, n_j)/π for ordinary points and a_i = 1 for
// feature points (docs/method.md, stage 5). Returns an empty vector for scheme "none".
std::vector<double> power_weights(Context& ctx, const std::vector<Vec3>& points, const std::vector<Vec3>& normals,
                                  const std::vector<int>& is_feature, double spacing, const PowerWeightParams& params);

}  // namespace primrecon
