// The last step of T4 (our addition to the paper): denoised points of well-fitted patches moved
// onto their primitives, and points that noise carried past a sharp edge pulled back onto it.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/params.hpp"
#include "core/types.hpp"
#include "features/features.hpp"
#include "segmentation/segmentation.hpp"

#include <span>

namespace primrecon {

// After equation (3.1), points of well-fitted patches are projected onto their primitive (the
// paper's §2.6 remark that this is the denoising of choice for parts made of the four types).
struct ProjectionParams {
  // Project a point when its patch's RMS fit error is at most this multiple of the median patch
  // RMS (dimensionless, default 2; 0 disables the projection).
  double max_rms_ratio = 2.0;
  // ... and the point lies within this many patch RMS of its primitive (default 3).
  double max_distance_rms = 3.0;
  // A point is projected onto the closest eligible primitive among its own patch and the patches
  // of its this many nearest points (default 12; 0 = only its own patch).
  int neighbours = 12;
  // A point still off every primitive whose neighbours are at least 3/4 on trusted patches is
  // snapped onto the closest of their primitives within this × δ (default 2; 0 = never).
  double snap_distance = 2.0;

  // Points of a patch that lie beyond a sharp edge with a neighbouring patch (outside the part at
  // a convex edge, inside at a concave one) by more than this × δ are moved onto the edge's
  // intersection curve (default 0.05; negative disables). Left where noise put them, they fold a
  // fin over the edge.
  double clip_tolerance = 0.05;

  // After the projection (run_pipeline only: it needs stage 1's Poisson base surface), a point
  // farther from that surface than this × the noise scale (the median robust patch scale,
  // ≈ σ) moves onto it, unless it lies within `base_feature_margin` × δ of a feature point
  // (default 1.0, surface8; 0 = off). The primitive then does not explain the point where the
  // smooth surface does: thin_plate's rims, which no patch covers, and points carried past an
  // unfound edge.
  double base_max_offset = 1.0;
  // That threshold is at least this × δ (default 0 = no floor, base9). The noise scale is a length
  // of the noise, not of the sampling: on clean or sparse input it is tiny next to δ, while the base
  // surface, whose resolution follows the point count, rounds edges and thin walls by a fraction of
  // δ; points the primitives put right then moved onto the rounded surface.
  double base_min_offset = 0.0;
  // Points this close to a feature point (× δ) keep their primitive: the smooth base surface
  // rounds the crease there (default 1.5).
  double base_feature_margin = 1.5;
  // Points the projection put onto a primitive keep it in that test when their projection flag is
  // at most this (0 = none; 1 = points on a primitive or an edge; 2 = also on a bias-shifted
  // primitive). Such a point is explained by its primitive; the base surface is then off by its own
  // rounding of a crease, found or not (default 1).
  int base_trust_primitives = 1;
  // ... unless the base surface's normal at their foot point is farther than this (degrees) from
  // the primitive's (default 30): the point went onto its primitive beyond the primitive's face
  // (thin_plate's rims: points of a 4σ-wide face that no patch covers lie within 3 RMS of the
  // sheets' planes). Where the base surface only wobbles about a primitive, following the noise at
  // its resolution, its normal stays within about 30° (box_hole: median 16°, 90% below 29°).
  double base_trust_max_angle = 30.0;
  // That base normal is the area-weighted mean over the faces within this × δ of the foot point
  // (default 1.5; 0 = the foot's face alone, whose normal marching cubes tilts by up to ~45°).
  double base_normal_radius = 1.5;
  // Points whose foot point on the base surface has a face within `base_turn_radius` × δ whose
  // normal turns by more than this (degrees) keep their place (default 0 = no test): the base surface
  // rounds a crease there.
  double base_max_turn = 0.0;
  double base_turn_radius = 2.0;  // × δ, default 2
  // Points with a point of another patch within this × δ whose (primitive) normal is at 30°-150° to
  // theirs keep their place (default 0 = no test): a crease between two primitives, which the base
  // surface rounds whether stage 3 found it or not.
  double base_crease_radius = 0.0;
  // Before stage 4 (run_pipeline only), stage 3's feature points whose mean distance to the base
  // surface over the feature points within `base_feature_radius` × δ exceeds this × the noise
  // scale are dropped (default 1.6, surface8; 0 = off): curves where two primitives meet off the part.
  double base_feature_max_offset = 1.6;
  double base_feature_radius = 2.0;  // × δ, default 2
  // The feature test's threshold is at least this × the local spacing (default 1.0; 1.5 × δ up to
  // session 12): the base surface rounds a true crease by an amount that grows with the spacing
  // (Poisson's depth follows the point count), while the noise-scale threshold does not. At 0.5%
  // noise 1.6 × the noise scale is ≈ 1δ, so 1.5δ let false curves 1–1.5δ off the part through.
  double base_feature_min_offset = 1.0;
  // The local spacing there: the mean spacing (6 nearest) of the input points nearest the feature
  // point, this many (default 16; 0 = δ everywhere), at least δ. On the non-uniform copies a δ floor
  // of 1.0 dropped the true creases of the sparse half (box EF1 0.996 -> 0.946).
  int base_feature_spacing_k = 16;
  // After the base-surface test (run_pipeline only), points stage 4 put on a local fit of a
  // free-form face (denoise freeform_radius; projection flag 2) move along their normal to the mean
  // height of their non-feature neighbours within this × δ on their side of any sharp edge
  // (Gaussian, σ = half the radius; default 2, free9; 0 = off): the fits of neighbouring points,
  // and the primitives next to them, differ by ~0.2 τ, which on the δ-spaced mesh makes false
  // sharp edges (fandisk at 0.5%: EF1 0.474 with the fallback off, 0.337 on, 0.490 on and smoothed).
  double freeform_smooth_radius = 2.0;
  int freeform_smooth_passes = 6;             // Jacobi passes of that smoothing (default 6)
  bool freeform_smooth_spread = true;         // default true: also the other non-feature points within
                                              // the radius of a fitted point (a step has two sides)
  double freeform_smooth_max_angle = 30.0;    // degrees (default 30, the sharp-feature angle): neighbours
                                              // whose normals differ more are across an edge
  double freeform_smooth_max_shift = 2.0;     // × the noise scale (median robust patch scale), default 2 (thin10,
                                              // on since thin11; 0 = no bound): no point moves farther in all its
                                              // passes. The steps it removes are ~0.2 noise scales; on clean
                                              // sparse input the radius (2δ) spans real shape the fits follow
                                              // and the passes flatten it (freeform 2,500 points: F1 0.944,
                                              // 0.986 bounded at 2)

  void visit(ParamVisitor& v) {
    v.field("max_rms_ratio", max_rms_ratio, "project patches whose RMS fit error is at most this x the median "
                                            "patch RMS onto their primitive (0 = never)");
    v.field("max_distance_rms", max_distance_rms, "only points within this many patch RMS of the primitive");
    v.field("neighbours", neighbours, "points go to the closest primitive among their own and the patches of this "
                                      "many nearest points (0 = own patch only)");
    v.field("snap_distance", snap_distance, "a stray point amid well-fitted patches snaps onto the closest of their "
                                            "primitives within this x delta (0 = never)");
    v.field("clip_tolerance", clip_tolerance, "points beyond a sharp edge by more than this x delta move onto the "
                                              "edge (negative = never)");
    v.field("base_max_offset", base_max_offset, "points farther than this x the noise scale from stage 1's Poisson "
                                                "surface, away from feature points, move onto it (0 = never)");
    v.field("base_min_offset", base_min_offset, "that threshold is at least this x delta (0 = no floor)");
    v.field("base_feature_margin", base_feature_margin, "points within this x delta of a feature point keep their "
                                                        "primitive in that test");
    v.field("base_trust_primitives", base_trust_primitives, "in that test, points the projection put onto a "
                                                            "primitive (1) or also a bias-shifted one (2) stay (0 = none)");
    v.field("base_trust_max_angle", base_trust_max_angle, "... unless the base surface's normal at their foot "
                                                          "differs from the primitive's by more (degrees)");
    v.field("base_normal_radius", base_normal_radius, "that base normal is the mean over the faces within this x "
                                                      "delta of the foot (0 = the foot's face)");
    v.field("base_max_turn", base_max_turn, "in that test, points where the base surface's normal turns by more "
                                            "than this (degrees) within base_turn_radius stay (0 = no test)");
    v.field("base_turn_radius", base_turn_radius, "neighbourhood of that turn test, x delta");
    v.field("base_crease_radius", base_crease_radius, "in that test, points within this x delta of a point of "
                                                      "another patch at a 30-150 degree angle stay (0 = no test)");
    v.field("base_feature_max_offset", base_feature_max_offset, "feature points farther than this x the noise scale "
                                                                "from stage 1's Poisson surface (mean over their "
                                                                "neighbours) are dropped (0 = never)");
    v.field("base_feature_radius", base_feature_radius, "neighbourhood of that mean, x delta");
    v.field("base_feature_min_offset", base_feature_min_offset,
            "that threshold is at least this x the local spacing (and x delta)");
    v.field("base_feature_spacing_k", base_feature_spacing_k,
            "input points whose mean spacing is that local spacing (points; 0 = delta everywhere)");
    v.field("freeform_smooth_radius", freeform_smooth_radius, "points on stage 4's local free-form fits move to the "
                                                              "mean height of their neighbours within this x delta "
                                                              "(0 = off)");
    v.field("freeform_smooth_passes", freeform_smooth_passes, "passes of that smoothing");
    v.field("freeform_smooth_spread", freeform_smooth_spread, "... and so do the other points within that radius "
                                                              "of such a point");
    v.field("freeform_smooth_max_angle", freeform_smooth_max_angle, "... over neighbours whose normals are within "
                                                                    "this of theirs (degrees)");
    v.field("freeform_smooth_max_shift", freeform_smooth_max_shift, "... moving no point farther than this x the "
                                                                    "noise scale (0 = no bound)");
  }
};

// The distance from stage 1's base surface beyond which move_onto_base_surface() moves a point:
// max(base_max_offset × noise_scale, base_min_offset × delta), or 0 (no move) when base_max_offset is 0.
double base_move_threshold(const ProjectionParams& params, double noise_scale, double delta);

struct ProjectionCounts {
  std::size_t moved = 0;       // points now on a primitive
  std::size_t relabelled = 0;  // of those, moved onto a neighbouring patch's primitive
  std::size_t clipped = 0;     // moved back onto a sharp edge they had crossed
  std::size_t shifted = 0;     // of those, onto their primitive shifted by its local bias
};

// Throws UsageError for a negative or non-finite field (every field is a multiple of δ, of the
// noise scale or of the patch RMS; clip_tolerance < 0 means never).
void validate(const ProjectionParams& params);

// Per patch, the scale the projection judges it by: min(stage-2 RMS, 1.4826 × median |residual|
// of the patch's points `positions`, the input before denoising). A few hundred points of a
// neighbouring face absorbed by the GA can triple a patch's RMS; the median ignores them.
std::vector<double> robust_patch_scale(const std::vector<Vec3>& positions, const SegmentationResult& seg);

// Per point, the type of its segment's primitive (-1 for a point in no segment or in a segment
// without a primitive): the "primitive_type" label project_onto_primitives expects.
std::vector<int> primitive_types(const std::vector<int>& segment, const std::vector<Primitive>& primitives);

// `points` carries labels "segment", "primitive_type" and "is_feature" (updated in place);
// `patch_scale` is one length per patch (robust_patch_scale); `features` are stage 3's feature
// points (the same frame); `delta` the average spacing. `bias` (one length per point, may be empty)
// is stage 4's local bias of each point's own primitive (DenoiseResult::bias): where it is nonzero
// the primitive only approximates the surface, and the point goes onto the primitive shifted by it
// along its normal (no relabelling, no vote). `on_primitive`, when given, is set to one flag per
// point: 1 where the point went onto a primitive (its own, a neighbour's, or an edge's intersection
// curve), 2 onto its bias-shifted primitive, 0 where it stayed where stage 4 put it.
ProjectionCounts project_onto_primitives(Context& ctx, PointCloud& points, const SegmentationResult& seg,
                                         const std::vector<double>& patch_scale, const FeatureResult& features,
                                         double delta, const ProjectionParams& params,
                                         std::span<const double> bias = {}, std::vector<char>* on_primitive = nullptr);

}  // namespace primrecon
