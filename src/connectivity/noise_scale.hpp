// The cloud's noise against the reach of the PCA neighbourhood, and the neighbourhood that
// follows from it. A denser scan of the same part has the same noise σ and a smaller spacing:
// at 50k points and 1% noise, or 300k points and 0.5%, the 48 nearest points reach only 2–3σ,
// their plane follows the noise, and stages 1 and 2 fall apart (box_hole at 1M: 227 segments for
// 7 faces). Growing k with (σ/R)², R the distance to the k-th neighbour, keeps the neighbourhood
// several σ wide. σ cannot be read from small neighbourhoods (once σ ≈ δ, ten neighbours form a
// blob whose thickness says nothing about σ), hence the 160-point fits.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/types.hpp"
#include "spatial/kdtree.hpp"

#include <vector>

namespace primrecon {

struct NoiseScale {
  double sigma = 0;  // noise: median RMS offset of 160-point neighbourhoods from their plane (or clipped fits)
  double reach = 0;  // R: median distance to the k-th nearest neighbour
  int k = 0;         // the PCA neighbourhood to use
  double sheet_ratio = 0;  // σ of the plain fits over σ of the clipped fits (0 when not both measured)
};

// σ, R, and the neighbourhood for a requested k: k while σ/R ≤ ratio, else k·(σ/(ratio·R))², at
// most max_k (never below k). Measured on at most 2000 evenly strided points; deterministic.
// `tree` is the kd-tree of `points` (the caller's, reused by the PCA). With `clipped`, each fit
// keeps only the points within 2.5 of its own noise estimate of its plane (started from the
// nearest eighth), so that a second sheet or face in the ball does not count as noise. With
// `sheets` > 0 (and not `clipped`) both are measured, and the clipped σ is used only where the
// plain one exceeds it more than `sheets` times: there a second sheet, not the noise, dominates
// the plain fits (pipe_tee at 0.5%: 2.4x; the creases of flange, screw and stepped_shaft: ≤ 1.25x,
// where the plain σ's larger k orients better: flange 4 wrong signs at k 66 against 32 at 53).
NoiseScale noise_scale(Context& ctx, const KdTree& tree, const std::vector<Vec3>& points, int k, double ratio,
                       int max_k, bool clipped = false, double sheets = 0);

}  // namespace primrecon
