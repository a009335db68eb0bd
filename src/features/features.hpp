// Stage 3 (paper §2.5, second half): sharp feature curves on the intersections of neighbouring
// primitives, resampled at a spacing tied to δ, with corners where three patches meet.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/params.hpp"
#include "core/types.hpp"
#include "primitives/primitive.hpp"

#include <span>
#include <vector>

namespace primrecon {

struct FeatureParams {
  double min_angle_deg = 30.0;   // degrees, default 30: smallest primitive-normal angle across an edge (π/6)
  double max_angle_deg = 150.0;  // degrees, default 150: largest one (5π/6); beyond it the wedge is too thin
  double max_projection = 3.0;   // × δ, default 3: a point farther than this (+ 3 × the patches' RMS) from the
                                 // curve gives no feature point
  double spacing = 0.5;          // × δ, default 0.5: step between resampled points along a feature curve
  double max_gap = 4.0;          // × δ, default 4: gaps (+ 3 × the patches' RMS) bridged by marching
  double end_support = 1.0;      // × δ, default 1: curve ends are trimmed back to a projected point this close
  int min_support = 4;           // projected points, default 4: fewer on one curve piece = noise, dropped
  double pca_radius = 5.0;       // × δ, default 5: one-sided neighbourhood of the data dihedral test
  double min_data_angle_deg = 15.0;  // degrees, default 15: median one-sided PCA normal angle a real edge needs
  double max_rms_ratio = 4.0;    // default 4: a patch whose RMS fit error exceeds this × the median patch RMS
                                 // is a free-form approximation: its edges need the data angle ≥ min_angle_deg
  double corner_radius = 3.0;    // × δ, default 3: corner seeds closer than this merge; largest corner move
  // Data support (our addition): a curve sample is dropped when its support_k nearest input points
  // lie on average more than support_rms × the two patches' RMS fit error (at least support_min_noise × δ) on the
  // missing-material side of the primitives' corner (outside both at a convex edge, inside both at
  // a concave one): the GA absorbed a narrow band (chamfer, end cap) into the two patches and
  // their extended primitives meet off the part.
  double support_rms = 0.3;      // × patch RMS, default 0.3; 0 disables the test
  int support_k = 16;            // points, default 16
  double support_min_noise = 0.5;  // × δ, default 0.5: the RMS used by the test is at least this (clean input)
  int support_min_run = 8;       // samples, default 8 (4δ): shorter runs of unsupported samples are noise
                                 // along a real edge and stay
  int support_window = 3;        // samples, default 3: the score is averaged over this many samples on
                                 // either side along the curve
  // Third-patch cut (our addition, issue 6): where the GA did fit a chamfer or band as a patch c of its own but
  // gave its narrowest stretches to the two faces a and b it separates, a and b meet across c's surface, on the
  // missing-material side of it (outside c at a convex a-b edge, inside at a concave one). A curve sample whose
  // support_k nearest input points hold at least cut_min_points of a third patch c, and that lies farther than
  // cut_margin x δ on that side of c's primitive, is cut; runs of at least support_min_run cut samples are dropped
  // (at a true corner the a-b curve leaves c's side within the neighbourhood's reach, fewer samples).
  double cut_margin = 0.25;      // × δ, default 0.25 (0 = off; off up to session 11): hex_nut's mesh EF1 0.728 -> 0.794
  int cut_min_points = 3;        // points, default 3: of the support_k nearest, that make a patch "near"
  // Face-side test (our addition, issue 6, feat10): along a true edge each face lies on one side of the other face's
  // primitive (a face cannot continue through the solid). Where the GA left a few stray points of patch b inside
  // face a, or extended b's primitive past the end of its face, the a-b curve runs through the middle of a: a's
  // points near it lie on both sides of b's primitive. A curve sample is scored by, for each of its two patches,
  // the smaller of the fractions of that patch's nearby points (side_k nearest of the two patches, those within
  // 2 × noise of their own primitive) lying more than side_margin × noise on either side of the other primitive
  // (noise = the patches' RMS, at least support_min_noise × δ); the larger of the two scores, averaged over
  // support_window samples, above side_fraction drops the sample; runs of at least support_min_run are dropped.
  double side_fraction = 0.25;   // default 0.25 (0 = off; off up to session 11): largest two-sided fraction a true
                                 // edge shows; l_bracket's features.ply F1 0.893 -> 0.933 at 0.5% (0.2: 0.941, but
                                 // hex_nut, flange, pipe_tee lose samples of true edges)
  int side_k = 96;               // points, default 96 (≈ 5.5δ): nearest points of the two patches the face-side test
                                 // uses; with 32 (≈ 3δ, below 2σ at 0.5%) the two sides are not told from the noise
  double side_margin = 1.0;      // × noise, default 1: distance beyond the other primitive that counts as a side
  // Data extension (our addition, issue 6, feat10): the marcher stops where no projected point of the pair is within
  // max_gap, but the GA may have labelled only part of a face near its edge (pipe_tee's branch-end annulus: 334 of
  // ~1900 points), so the curve stops too. With extend_min_side > 0 the marcher goes on while the extend_k nearest
  // input points of the next sample (any label) hold at least extend_min_side points within 2 × noise of one
  // primitive only, for each of the two, and at most a quarter near neither (noise as in the face-side test).
  int extend_min_side = 0;       // points, default 0 = off
  int extend_k = 96;             // points, default 96: nearest input points the data extension looks at
  double min_crossing_angle_deg = 30.0;  // degrees, default 30 = min_angle_deg (0 = off; off up to session 11): curve
                                         // samples where the two primitives themselves cross at a smaller angle are
                                         // dropped (primitives of a tangent junction, a fillet and its plane, still
                                         // cross near it); with the face-side test l_bracket's mesh EF1 0.746 -> 0.770
  // Fillet test (our addition, issue 7): a pair of patches whose data fills their primitives' corner along the
  // whole curve is a fillet (a blend the GA split between its two neighbours), not an edge: the median of the data
  // support score over the pair's curve samples (before the support test) is noise-biased negative on a real edge
  // (-0.1 to -0.5 x RMS at 0.5% noise) and near 0 across a fillet; pairs with fewer samples or a smaller data
  // dihedral angle are not judged (the bias fades with the angle and the median is noisy on short curves), nor
  // are pairs on nearly clean input (the bias is the noise's: a real edge's score is then about 0 as well).
  int fillet_min_samples = 128;       // curve samples, default 128 (64δ; 0 = off; off up to session 11): fewer = kept
  double fillet_score = -0.03;        // × the larger patch RMS, default -0.03: a larger median score = fillet
  double fillet_min_noise = 0.4;      // × δ, default 0.4: pairs whose larger patch RMS is smaller are kept
  double fillet_min_angle_deg = 45.0; // degrees, default 45: pairs whose data angle is smaller are kept
  double delta = 0.0;            // length, default 0 = computed: average spacing δ (spatial/kdtree.hpp)

  void visit(ParamVisitor& v);
};

// Stage 3's inputs as plain data (views; nothing is copied).
struct FeatureInput {
  std::span<const Vec3> points;
  std::span<const Vec3> normals;        // primitive normals from stage 2, consistently oriented
  std::span<const int> segment;         // per point, -1 = none
  std::span<const Primitive> primitives;  // per segment id
  std::span<const double> segment_rms;  // per segment id: RMS fit error (length); may be empty
  std::span<const Edge> edges;          // the point graph (stage 1), pairs of point ids
};

// Feature points are new points, not input points. Each lies on two primitives and so has two
// normals (normal_a on segment_a's primitive, normal_b on segment_b's), oriented like the input
// normals of those patches; `normal` is their bisector, the single normal a point set carries.
// A corner lies on three primitives (segment_c >= 0, curve = -1).
struct FeatureResult {
  std::vector<Vec3> positions;
  std::vector<Vec3> normal;
  std::vector<Vec3> normal_a, normal_b;
  std::vector<int> segment_a, segment_b, segment_c;
  std::vector<int> curve;           // curve id, -1 for corners
  std::vector<int> corners;         // indices of the corner points
  CurveNetwork curves;              // vertices = positions; edge label "curve"

  struct Diagnostics {
    double delta = 0;
    std::size_t candidate_edges = 0;   // patch-crossing edges with the normal angle in range
    std::size_t pairs = 0;             // neighbouring patch pairs with candidates
    std::size_t pairs_rejected = 0;    // false features (data dihedral / fitting quality)
    std::size_t projected = 0;         // side points that reached an intersection curve
    std::size_t curve_count = 0;
    std::size_t corner_count = 0;
    std::size_t unsupported_samples = 0;  // curve samples dropped by the data support test
    std::size_t cut_samples = 0;          // curve samples dropped by the third-patch cut
    std::size_t side_samples = 0;         // curve samples dropped by the face-side test
    std::size_t extended_samples = 0;     // curve samples marched beyond the projected points on the data
    std::size_t fillet_samples = 0;       // curve samples dropped by the fillet test
  } diagnostics;

  std::size_t size() const { return positions.size(); }
};

// Keeps the feature points i with keep[i] != 0 (keep.size() == f.size()), with the curve edges
// between kept points and the kept corners, renumbered. Returns the number removed.
std::size_t keep_features(FeatureResult& f, const std::vector<char>& keep);

// Throws InputError on inconsistent array lengths or segment ids without a primitive.
/// Throws UsageError for a parameter out of range; detect_features calls it, run_pipeline calls it up front.
void validate(const FeatureParams& params);

FeatureResult detect_features(Context& ctx, const FeatureInput& in, const FeatureParams& params = {});

// The input cloud with the feature points appended: is_feature = 1 for them (0 for the rest),
// "segment" = segment_a, normals = bisectors; other labels -1 and scalars 0 on the new points.
PointCloud augment_with_features(const PointCloud& cloud, const FeatureResult& features);

}  // namespace primrecon
