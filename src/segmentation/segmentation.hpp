// Stage 2 (paper §2.5): primitive detection by a genetic algorithm over segmentations of the
// point graph into planes, spheres, cylinders and cones. Energy, operators and departures from
// the paper: docs/method.md, "Stage 2".
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/params.hpp"
#include "core/types.hpp"
#include "primitives/primitive.hpp"
#include "segmentation/graph.hpp"

#include <vector>

namespace primrecon {

struct DetectionParams {
  // Distance noise σ (length); 0 = estimated from the data (robust PCA residual), floored at
  // 0.05 δ (default 0).
  double noise = 0.0;
  // Normal noise σ_a (degrees); 0 = estimated from the greedy initial segmentation (default 0).
  double normal_noise = 0.0;
  // A point's residual ρ = (d/σ)² + (θ/σ_a)² is truncated here; points beyond it do not belong to
  // the patch and cost as much as noise (dimensionless, default 9, i.e. "3 sigma").
  double truncation = 9.0;
  // The normal term (θ/σ_a)² of ρ is capped at this fraction of the truncation: stage-1 normals
  // are least reliable where patches meet (dimensionless, default 0.5).
  double normal_cap = 0.5;
  // Cost of one patch, in noise points (E_number) (default 12).
  double patch_cost = 12.0;
  // Patches smaller than this pay the missing points as noise (E_size) and are dissolved at the
  // end; 0 = max(12, N/5000) points (default 0).
  int min_size = 0;
  // Cost of one graph edge between two patches, in noise points (E_edge) (default 0.15).
  double edge_cost = 0.15;
  double w_error = 1.0;  // ω1, weight of E_error (default 1)
  double w_prior = 1.0;  // ω2, weight of E_number + E_size + E_edge (default 1)
  // The GA's Levenberg–Marquardt fits stop when a step lowers Σ d² by at most this fraction
  // (dimensionless, default 1e-8; FitParams::tolerance).
  double fit_tolerance = 1e-8;
  int population = 8;    // individuals (default 8)
  int offspring = 2;     // offspring per family and generation (default 2)
  int generations = 12;  // generation cap (default 12)
  int stagnation = 4;    // stop after this many generations without improvement of the best (default 4)
  double crossover = 0.3;  // probability that an offspring starts from a crossover (default 0.3)
  // Individuals initialised by the "average" scheme (graph Voronoi cells of farthest-point seeds)
  // instead of greedy primitive expansion (default 1).
  int average_individuals = 1;
  // Split (departure, docs/method.md): pieces of a patch whose signed distance to its primitive,
  // averaged over each point's graph neighbours in the patch, exceeds this on one side become
  // patches of their own, in the initialisation (kept when E_fit drops) and as a sixth mutation;
  // it recovers narrow bands a neighbour swallowed (σ units, default 1; 0 = off).
  double split_offset = 1.0;
  // Initialisation (departure, docs/method.md): a greedy seed whose two rings no plane explains
  // (mean ρ > T/3) is tried with the best-typed fit of those rings; without it, on clean input
  // (σ floored at 0.05 δ) the bolt holes of flange and the hole of l_bracket get no seed and stay
  // noise (default true).
  bool curved_seeds = true;
  // Type selection (departure, docs/method.md): a patch fitted best by a sphere whose points form
  // a ring band narrower than this, seen from the sphere's centre, takes the cone or cylinder
  // tangent to that sphere along the band when it fits at least as well before the complexity
  // penalty (chamfers, short rims) (degrees, default 30; 0 = off).
  double ring_band = 30.0;
  // After the generations (departure, docs/method.md): two non-plane patches that do not touch but
  // share a neighbour patch merge when one refitted primitive for both lowers E_fit and the gap
  // between them lies on it (a chamfer ring cut into pieces where it is narrowest) (default true).
  bool merge_separated = true;
  // After merge_separated (departure, docs/method.md): each group of non-plane patches linked by
  // merge_separated's test (no contact, a shared neighbour, a quick union fit that bridges the
  // gap) merges at once when one refitted primitive lowers E_fit judged on positions (ρ's normal
  // term left out) and raises the mean ρ by at most 0.5: hex_nut's chamfer cones, cut into six
  // corner pieces that pairwise merges leave apart (default true).
  bool merge_rings = true;
  // After merge_rings (departure, docs/method.md): a merge sweep, largest patches first, that
  // tries every adjacent patch instead of the mutation's four sharing the most edges, merging
  // where E_fit drops: two pieces of one face that meet along a short neck (l_bracket's L-shaped
  // side faces) are never among each other's four (default true).
  bool merge_all_neighbours = true;
  // After the generations (departure, docs/method.md): each patch's type chosen again on its final
  // points, kept when its Σρ drops (default true).
  bool retype = true;
  // After the generations (departure, docs/method.md): each sphere patch is refitted as a cylinder
  // and as a cone and takes the type of lowest Σρ over its members (positions and normals), whatever
  // fit_best's complexity margin says: flange's hub cylinder typed sphere at --seed 2 (default true
  // since the tenth session's 32-row matrix).
  bool retype_spheres = true;
  // Output (departure, docs/method.md): the GA fits patches on an even sample of 400 members; at
  // the end every larger patch is refitted (same type) on all its members, kept when Σρ drops, so
  // that the output primitive does not depend on which members the sample stride hit (default false).
  bool refit_all_points = false;
  // After the generations (departure, docs/method.md): graph rings on each side of the boundary
  // of two adjacent patches searched for a band off both primitives (a chamfer the two faces
  // shared), which becomes a patch when E_fit drops (default 0 = off: on screw, a part the
  // primitives only approximate, it adds five small patches and stage 5's EF1 drops 0.48 -> 0.37;
  // `primrecon segment` and bench_segmentation set 4).
  int band_rings = 0;
  // After the generations (departure, docs/method.md "Narrow faces"): a patch whose points two
  // primitives explain better than one by more than a patch's prior, the new boundary's edges not
  // charged, is split in two when the primitives meet along that boundary at a mean angle of at
  // least this (a crease, not an arbitrary cut): stepped_shaft's shoulder plane and chamfer fitted
  // as one wide cone. The split grows from a band of crease_rings graph rings along the border with
  // a neighbour (degrees, default 15; 0 = off. With crease_coaxial off, free splits: at 20 the 20k
  // segmentation gains, mIoU 0.774 -> 0.783 at 0.5 %, but stepped_shaft's 50k mesh loses EF1
  // 0.383 -> 0.337, its split faces mistyped; with crease_coaxial, docs/method.md "Coaxial crease
  // splits by default").
  double crease_split = 15.0;
  int crease_rings = 2;         // rings of the seed band of crease_split (default 2)
  bool crease_planes = false;   // crease_split also tries plane patches (default false)
  // A crease split's new boundary is not charged (E_edge); instead it must lower E_fit by this
  // many more patch costs (patches, default 0.5 since seg11: stepped_shaft's top chamfer and end
  // disc, one sphere at 20k, 0.5 %, split for 9.4 noise points; 20k mIoU 0.7902 -> 0.7987, the 50k
  // meshes' EF1 at 0.5 % 0.737 -> 0.739; docs/method.md "Crease margin").
  double crease_margin = 0.5;
  // crease_split fits both pieces about the axis of the split patch or of a cylinder or cone
  // neighbour instead of freely, wherever there is one (a turned part's chamfer is a cone about
  // its cylinder's axis, a shoulder or end disc a plane normal to it): the pieces are the two
  // sides of the profile's best two-line breakpoint, fitted on positions, and get their coaxial
  // primitives back after the last refits; where no such axis is, no split is tried (default true:
  // at 50k, 0.5 %, stepped_shaft's F1 / EF1 0.9885 / 0.429 -> 0.9967 / 0.511, the other 15 parts
  // identical; docs/method.md "Coaxial crease splits", "Coaxial crease splits by default").
  bool crease_coaxial = true;
  // Before the GA (departure, docs/method.md "Thin-wall rims"): where a probe segmentation has two
  // near-parallel planes less than rim_max_wall σ apart (a thin wall's two sheets), the points on
  // the outline of their common footprint take the outline's outward direction as their normal for
  // the segmentation: a rim a few σ tall gets the sheets' stage-1 normals, and ρ's normal term then
  // gives every rim point to a sheet (default true; true in `primrecon segment` since thin8, in
  // reconstruct since rim11, with rim_square: thin_plate 20k mIoU at 0.5 % 0.080 -> 0.272; 50k mesh
  // F1 / NC / EF1 0.9961 / 0.9643 / 0.710 -> 0.9959 / 0.9799 / 0.804, features F1 0.126 -> 0.908;
  // docs/method.md "Thin-wall rims", "Squared rims").
  bool rim_normals = true;
  double rim_max_wall = 6.0;        // largest sheet separation of a thin wall (σ units, default 6)
  int rim_neighbours = 48;          // neighbourhood in the wall's mid-plane (points, default 48)
  // Centroid offset of that neighbourhood that marks the outline, × its mean distance (default 0.4;
  // ~0.15 inside, 0.64 at a straight outline).
  double rim_outline_offset = 0.4;
  // With rim_normals, for the output (docs/method.md "Thin-wall rims", rim11): a segment made mostly
  // of one wall's outline points gets a primitive perpendicular to the sheets (a plane containing the
  // wall's normal, or a cylinder along it), fitted in the wall's mid-plane (default on).
  bool rim_square = true;
  // And the outline points in no rim segment join the nearest squared rim of their wall within 2σ
  // whose normal is within 30° of their outline direction (default on).
  bool rim_extend = true;
  // And each squared rim moves onto the footprint's edge, the maximum-likelihood offset of the wall's
  // points across it (two blurred sheets and the rim's line; default on).
  bool rim_edge = true;
  // With rim_normals, for the output (departure, docs/method.md "Wall sheets", orient14): each thin
  // wall's segments are replaced by its two sheets, fitted as a two-Gaussian mixture of the wall's
  // offsets, every point on the sheet it is likelier on with that sheet's outward normal: at 1 %
  // noise thin_plate's sheets are 1.7σ apart and stage 1 orients both one way (default on: 50k mesh
  // at 1 % F1 / NC 0.5765 / 0.5864 -> 0.9040 / 0.8937, crossing pairs 11,351 -> 10; at 0.5 %
  // 0.9959 / 0.9789 / EF1 0.810 -> 0.9965 / 0.9812 / 0.846; every other part of the 16 identical).
  bool wall_sheets = true;
  // After the last refits (departure, docs/method.md "Coaxial snap"): a cylinder or cone patch whose
  // axis is within this angle of a larger cylinder's or cone's, passing it within
  // coaxial_snap_offset × its points' mean distance from its axis, is refitted about that axis
  // (plane, cylinder or cone) with its boundaries settled on that fit, kept when E_fit drops:
  // hex_nut's chamfer cones, whose free fits tilt 2-4° off the bore's axis (degrees, default 0 = off;
  // `primrecon segment` and bench_segmentation set 10: 20k mIoU at 0.5 % 0.7869 -> 0.7890, with
  // final_sweeps 8 0.7902. Off in reconstruct: alone it lifts the 50k mesh at 0.5 % (hex_nut EF1
  // 0.794 -> 0.821, pipe_tee 0.885 -> 0.911), but with session 12's stage-3 tests it leaves
  // anchor_dense at 1 % open (82 boundary edges); docs/method.md "Coaxial snap").
  double coaxial_snap = 0.0;
  double coaxial_snap_offset = 0.5;  // (dimensionless, default 0.5)
  // The last boundary fine-tuning before the output, in sweeps (each moves a boundary by one graph
  // ring; it stops early when nothing moves) (default 2; `primrecon segment` and bench_segmentation
  // set 8).
  int final_sweeps = 2;
  // For the output (departure, docs/method.md "Profile corners"): adjacent patches about one axis
  // (a plane normal to a cylinder's or cone's axis, two coaxial cylinders or cones) whose profiles
  // meet at a corner along their boundary share the points within this many graph rings of it by
  // the Bayes rule on positions with each face's extent (the nearer of the two profile rays from the
  // corner), and a cut corner becomes a chamfer patch (stepped_shaft's bottom chamfer, which no
  // patch found: within 1.8σ of the end plane or the cylinder everywhere) (rings, default 0 = off).
  int profile_corners = 0;
  // profile_corners: also insert the chamfers of cut corners (default true).
  bool corner_chamfers = true;
  // profile_corners: also two planes meeting at a crease (>= crease_split), in the cross-section
  // normal to their crease line (default false).
  bool corner_planes = false;
  // profile_corners: also a sphere and a plane, or a cylinder or cone whose axis passes through the
  // sphere's centre (the sphere's profile an arc) (default false).
  bool corner_spheres = false;
  // Output: unassigned points within √truncation·σ of the primitive of an adjacent patch join the
  // nearest one, whatever their normal (stage-1 normals blend the faces along sharp edges)
  // (default false: the pipeline's later stages expect the energy's own noise points; `primrecon
  // segment` and bench_segmentation turn it on).
  bool assign_leftovers = false;
  // After the generations: merge adjacent patches whose union one refitted primitive explains
  // almost as well as each part's own (on each part, mean residual ρ up by at most 0.5), whatever
  // E_fit says (default false: on stepped_shaft it joins two wrong spheres and stage 5's mesh
  // opens; `primrecon segment` and bench_segmentation turn it on).
  bool merge_equivalent = false;

  void visit(ParamVisitor& v);
};

// Throws UsageError naming the first invalid field (callers run it before any work).
void validate(const DetectionParams& params);

struct SegmentationDiagnostics {
  double noise = 0;              // σ used (length)
  double normal_noise = 0;       // σ_a used (degrees)
  double spacing = 0;            // δ (length)
  int generations = 0;
  int crease_splits = 0;         // patches split by crease_split
  int rim_normals = 0;           // normals replaced by rim_normals
  int rims = 0;                  // rim patches inserted after the GA (rim_normals)
  int rims_squared = 0;          // rim segments refitted perpendicular to their wall (rim_square)
  int rims_extended = 0;         // outline points relabelled onto a squared rim (rim_extend)
  int rims_refined = 0;          // squared rims moved onto the footprint's edge (rim_edge)
  int wall_sheets = 0;           // walls whose segments became two fitted sheets (wall_sheets)
  int coaxial_snaps = 0;         // patches refitted about a larger one's axis (coaxial_snap)
  int corner_points = 0;         // points moved by profile_corners
  int corner_chamfers = 0;       // chamfer patches inserted by profile_corners
  std::vector<double> best_energy;  // best E_fit of the initial population, then per generation
  double initial_energy = 0;     // best of the initial population
  double final_energy = 0;
  double init_seconds = 0, ga_seconds = 0, total_seconds = 0;
};

struct SegmentationResult {
  std::vector<int> segment;                   // per point; -1 = unassigned (noise)
  std::vector<Primitive> primitives;          // per segment
  std::vector<int> segment_size;              // per segment: points
  std::vector<double> segment_rms;            // per segment: RMS distance of its points (length)
  // Per point: the normal of its primitive at its projection, flipped to agree with the input
  // normal; the input normal for unassigned points.
  std::vector<Vec3> normals;
  // Per segment (empty when no wall was resolved): a thin wall's fitted sheets (wall_sheets) are 1
  // where stage 1 had most of their signs right, 2 where the fit overruled them (then what was built
  // from stage 1's normals, the base surface, does not describe the sheets).
  std::vector<char> wall_sheet;
  SegmentationDiagnostics diagnostics;
};

// `normals` (stage 1, any orientation) are as many as `points`, as is `graph.size()`. Throws
// InputError for mismatched sizes or non-finite data, UsageError for invalid parameters.
SegmentationResult detect_primitives(Context& ctx, const std::vector<Vec3>& points,
                                     const std::vector<Vec3>& normals, const PointGraph& graph,
                                     const DetectionParams& params = {});

}  // namespace primrecon
