// Stage 4 (paper §2.6): outlier removal, denoising by equation (3.1) — moving each point along its
// normal so that its filtered neighbourhood becomes flat, weighted by its patch's fitting quality —
// and the second stage that re-estimates the normals from the denoised points.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/params.hpp"
#include "core/types.hpp"
#include "primitives/primitive.hpp"

#include <span>
#include <vector>

namespace primrecon {

struct DenoiseParams {
  double xi = 0.01;               // dimensionless, default 0.01: fidelity weight ξ of eq. (3.1) (δ-normalised)
  double radius = 2.0;            // × δ, default 2: neighbourhood radius r
  double max_normal_angle_deg = 30.0;  // degrees, default 30: neighbours whose normals differ more are ignored
  double max_displacement = 3.0;  // × δ, default 3: bound on |ε_i| ...
  double max_displacement_rms = 3.0;  // × patch RMS, default 3: ... or this, whichever is larger
  int max_iterations = 60;        // L-BFGS-B iterations, default 60
  bool optimize_normals = true;   // default true: second stage, normals from the denoised neighbourhoods
  double max_normal_change_deg = 30.0;  // degrees, default 30: a re-estimated normal farther from the input
                                        // normal than this is not trusted (kept as given)
  int outlier_k = 8;              // neighbours, default 8: outlier score = mean distance to them
  double outlier_sigma = 3.0;     // default 3: outlier when the score > mean + this × stddev of scores ...
  double outlier_ratio = 2.0;     // default 2: ... and > this × the median score; 0 disables outlier removal
  double primitive_weight = 1.0;  // dimensionless, default 1: weight λ of the pull of each point towards its
                                  // patch's primitive (our addition to eq. 3.1; 0 = the paper's objective)
  double primitive_max_fit_ratio = 3.0;  // default 3: the pull fades out linearly as a patch's RMS over its
                                         // local noise goes from (1 + this) / 2 to this (a primitive that only
                                         // approximates the surface fits worse than the noise explains; true
                                         // primitives read 1.0-1.4, the local estimate runs low at 1% noise)
  double primitive_inlier_rms = 3.0;     // × patch RMS, default 3: points farther from their primitive are
                                         // not pulled (likely mislabelled)
  double relabel_radius = 0.0;    // × δ, default 0 = off (2 recommended for `primrecon denoise`): a point may take
                                  // the primitive of a trusted patch within this radius across a sharp border,
                                  // the closest whose projection lies on the part (the GA's borders are only as
                                  // sharp as the noise). Off by default: the pipeline's projection already does
                                  // this, and on freeform the mesh lost 0.002 F1 with both
                                  // (docs/method.md, stage 4)
  double relabel_min_angle_deg = 30.0;  // degrees, default 30 (stage 3's feature threshold): only across borders
                                        // whose two primitives' normals differ this much at the point
  double bias_radius = 0.0;       // × δ, default 0 = off (6 recommended up to 0.5% noise): radius of the weighted linear fit of the residuals of a
                                  // patch's points around each point, the local bias of a primitive that only
                                  // approximates the surface; the pull targets the primitive shifted by it; 0 = off
  int bias_degree = 1;            // default 1: degree of the polynomial (in the tangent coordinates) fitted to
                                  // the residuals within bias_radius; its value at the point is the bias
                                  // (0 = weighted mean, 2 = quadratic, for residuals that curve within the radius)
  bool bias_local_sigma = false;  // default false: the bias's standard error uses the scatter of the residuals
                                  // about the local fit instead of the patch's fit scale (which includes the
                                  // approximation error of a primitive over a free-form face and hides it)
  double bias_min_trust = 0.0;    // in [0, 1], default 0: where the local bias is estimated (bias_radius), the
                                  // corrected primitive is pulled towards with at least this trust, even on a
                                  // patch whose overall fit is too poor for its primitive to be trusted
  double bias_threshold = 2.0;    // standard errors (patch noise / √K_eff), default 2: the bias is shrunk by
                                  // this much, so that true primitives (bias = noise) stay exact
  double bias_pull_exponent = 2.0;  // default 2: a significant bias b weakens the pull by the factor
                                    // (bias_threshold × se / |b|)^this (0 = full pull on the shifted primitive)
  double freeform_radius = 0.0;   // × δ, default 0 = off (10 recommended; on, fandisk's EF1 fell 0.41 -> 0.34 at
                                  // 0.5%, docs/method.md): radius of a local quadric fit of the input points
                                  // (neighbours with normals within max_normal_angle_deg); in a patch whose
                                  // primitive it finds off the points (below), a point whose fit lies
                                  // significantly off the primitive is not pulled and ends on the fit
  double freeform_threshold = 2.0;  // standard errors of the fit at the point, default 2: "significantly off"
  double freeform_min_fraction = 0.1;  // in [0, 1], default 0.1: a patch's primitive is off the points when at least
                                       // this fraction of its points are off by freeform_min_offset (true
                                       // primitives: under 1.5%, thin_plate's sheets 6%)
  double freeform_min_offset = 0.5;  // × the fit's local noise σ, default 0.5: how far off a point must be to count
                                     // for freeform_min_fraction (true primitives: 0.10-0.20 σ RMS)
  double freeform_min_offset_delta = 0.05;  // × δ, default 0.05: a floor under freeform_min_offset × σ. On clean
                                            // input σ is next to nothing, and without it every patch of clean flange
                                            // and anchor_dense at 10k points read as off its primitive (EF1 0.99 -> 0.90)
  double freeform_max_scatter = 1.6;  // × the patch's noise scale, default 1.6 (thin10, on since thin11; 0 = off):
                                      // a local fit is not used when its residual scatter exceeds this × the larger of
                                      // that scale and its patch's median fit scatter, nor is any fit of a patch whose
                                      // median fit exceeds this × that scale: it spans another surface (the other sheet
                                      // of a thin wall whose normals point the same way, a face beyond a small feature,
                                      // a curvature the radius is too large for on sparse input). Noise scale: the
                                      // largest of the patch's RMS, the median patch RMS and freeform_min_offset_delta
                                      // × δ. Per-patch median fits: typically 1.1 of that scale at 0.5% noise and 1.3
                                      // at 1% (up to 1.6 on good patches: the scale reads 0.68-0.70 of the true σ there,
                                      // 0.86-0.89 at 0.5%), thin_plate at 1% 1.97-2.62, clean 2,500-point stepped_shaft
                                      // 7-9 (docs/method.md)
  double freeform_max_radius = 0.0;  // × the bounding-box diagonal, default 0 = no cap: an upper bound on the fit
                                     // radius (10δ is 0.2 of the diagonal at 2,500 points; 0.08 did not help there)
  double freeform_feature_margin = 3.0;  // × δ, default 3: points this close to a feature point do not count for
                                         // which patches approximate (a one-sided fit, misoriented points)
  double freeform_move_margin = 0.0;     // × δ, default 0 (3 = freeform_feature_margin up to session 13; ff14):
                                         // points of an approximating patch this close to a feature point are not
                                         // moved, unless that feature's patch is itself approximating
  double freeform_move_min_interior = 0.1;  // fraction, default 0.1: a patch with fewer of its points outside
                                            // freeform_feature_margin is a band (a rim, a chamfer): its points keep
                                            // that wider margin for the move too
  double delta = 0.0;             // length, default 0 = computed: average spacing δ

  void visit(ParamVisitor& v);
};

// Stage 4's inputs as plain data (views).
struct DenoiseInput {
  std::span<const Vec3> points;
  std::span<const Vec3> normals;        // unit, consistently oriented (primitive normals from stage 2)
  std::span<const int> segment;         // per point, -1 = none; may be empty
  std::span<const double> segment_rms;  // per segment id: RMS fitting error E_p (length); may be empty
  std::span<const int> segment_points;  // per segment id: point count N_p; may be empty (counted from segment)
  std::span<const int> is_feature;      // per point, nonzero = feature point (kept in place); may be empty
  std::span<const Primitive> primitives;  // per segment id: stage 2's primitive; may be empty (no pull)
};

struct DenoiseResult {
  std::vector<Vec3> points;     // kept points, denoised, in input order
  std::vector<Vec3> normals;
  std::vector<int> index;       // input index of each kept point
  std::vector<int> removed;     // input indices of the outliers
  std::vector<double> displacement;  // ε_i of each kept point (length)
  std::vector<double> pull;          // λ_i of each kept point: weight of its pull towards its primitive (0 = none)
  std::vector<double> bias;          // per kept point: significant local bias of its primitive (length, along the
                                     // primitive's outward normal; 0 = none, all 0 when bias_radius is 0): the
                                     // pipeline projects the point onto the primitive shifted by it

  struct Diagnostics {
    double delta = 0;
    int iterations = 0;
    double objective_before = 0, objective_after = 0;
    double mean_abs_displacement = 0;  // length
    std::size_t normals_updated = 0;
    std::size_t outliers = 0;
    double mean_neighbours = 0;
    std::size_t pulled = 0;            // points with a pull towards their primitive
    std::size_t relabelled = 0;        // points moved to a neighbouring patch's primitive (relabel_radius)
    double mean_abs_bias = 0;          // length: mean |local bias| of the pulled points' primitives
    double mean_fit_ratio = 0;         // patch RMS / local noise, averaged over the points of patches
    std::size_t freeform_points = 0;   // points put on their local fit instead of their primitive (freeform_radius)
    std::size_t freeform_patches = 0;  // patches whose primitive is off the points (freeform_min_fraction)
    std::size_t freeform_fits_rejected = 0;  // local fits not used for their scatter (freeform_max_scatter)
  } diagnostics;
};

// Throws UsageError for parameters out of range (run_pipeline checks them before any work).
void validate(const DenoiseParams& params);

// Throws InputError on inconsistent lengths, non-finite input or fewer than 3 points; UsageError
// as validate().
DenoiseResult denoise(Context& ctx, const DenoiseInput& in, const DenoiseParams& params = {});

namespace detail {
// The δ-normalised objective of eq. (3.1) and its gradient over x = ε/δ, exposed for the
// finite-difference test. Positions are p/δ; nbr is a CSR (offsets of size n+1).
struct DenoiseObjective {
  std::vector<Vec3> p;             // positions / δ
  std::vector<Vec3> n;
  std::vector<int> offsets, nbr;
  std::vector<double> w;           // per-point weight of ‖M_i n_i‖²
  std::vector<double> xi;          // per-point ξ_i
  std::vector<double> lambda;      // per-point weight of the pull (x_i − target_i)²; may be empty
  std::vector<double> target;      // per-point x that puts the point on its primitive
  // Builds the transposed neighbourhoods the gradient gathers over; call once after filling nbr.
  void prepare();
  double operator()(Context& ctx, const std::vector<double>& x, std::vector<double>& grad);

 private:
  // Who lists j as a neighbour: the points i with j in their range of nbr. The
  // gradient then gathers per variable instead of scattering per edge, so no per-edge buffer
  // (hundreds of MB at 1M points) is rewritten on every evaluation.
  std::vector<int> in_offsets, in_owner;
  std::vector<Vec3> q, v;          // scratch: moved positions, Σ s·d per point
  std::vector<double> f, gself;    // scratch: per-point objective and own-term gradient
};
}  // namespace detail

}  // namespace primrecon
