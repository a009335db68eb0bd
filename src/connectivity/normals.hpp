// Unoriented PCA normals and their consistent orientation (paper §2.4, stage T1).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/params.hpp"
#include "core/types.hpp"

#include <cstddef>
#include <string>
#include <vector>

namespace primrecon {

struct NormalParams {
  // PCA neighbourhood: the point and its k nearest neighbours (CGAL's convention; default 48: on
  // 50k points at 0.5% noise k = 16 / 32 / 48 leave 23 / 11 / 8 degrees of mean error on a box;
  // the offset weighting keeps sharp edges and thin walls crisp; see docs/method.md).
  int k = 48;
  // Noise-adaptive neighbourhood (noise_ratio default 0.28, unitless; 0 = off): where the cloud's
  // noise σ exceeds noise_ratio × R, R the distance to the k-th neighbour, k grows to
  // k·(σ / (noise_ratio·R))², at most max_k (default 96 neighbours), so that the neighbourhood
  // keeps spanning several σ (connectivity/noise_scale.hpp). At 50k points σ/R is 0.21–0.25 at
  // 0.5% noise, where k = 48 measured best, and 0.36–0.54 at 1%, where k = 96 beat 48 on most
  // parts; 128 broke the thin-walled flange and l_bracket (docs/method.md).
  double noise_ratio = 0.28;
  int max_k = 96;
  // σ for the noise-adaptive k from clipped plane fits (default false = plain 160-point fits): each
  // fit keeps the points within 2.5σ of its plane, so that a thin wall's second sheet or a
  // crease's other face is not counted as noise (pipe_tee at 0.5%: σ 2.5x the truth, k 96 instead
  // of 48, 269 wrong signs instead of 213). Off by default: the 14-part meshes at 0.5% did not
  // improve on the mean (docs/method.md).
  bool noise_clipped = false;
  // Where the plain fits' σ exceeds the clipped fits' σ more than noise_sheets times (default 1.5,
  // unitless; 0 = off), a second sheet inside the 160-point balls, not the noise, made it, and the
  // clipped σ sets k (pipe_tee at 0.5%: ratio 2.4, k 96 → 48, 269 → 213 wrong signs). Below it the
  // plain σ stays: creases inflate it by ≤ 1.25x, and their larger k measured better (flange).
  double noise_sheets = 1.5;
  // Offset weighting of the PCA refit: tolerance h = max(offset_tolerance × σ, 0.1 × distance to
  // the k-th neighbour), σ = the cloud's noise level (median 10-point fit residual); unitless
  // multiple of σ (default 12: under noise the refit then keeps the whole neighbourhood, which
  // orients better near sharp edges than 5; clean parts are governed by the 0.1 × reach term).
  double offset_tolerance = 12.0;
  // Tight refit for thin walls: a third candidate plane, fitted from the 10 nearest and refit
  // with width h_t = max(thin_tolerance × σ, 0.1 × reach) (unitless multiple of σ, default 3;
  // 0 = off), replaces the wide fit where its support at width h_t (total weight) exceeds
  // thin_gain (default 1.1, unitless) times the wide plane's support at that width: a wall
  // a few σ thick puts both sheets inside one neighbourhood, and the wide fit then tilts.
  double thin_tolerance = 3.0;
  double thin_gain = 1.1;
  // Normals at acute edges (wedge_angle, degrees, default 0 = off): where a point's PCA ball splits
  // into two half-planes meeting at a crease with an opening angle below wedge_angle, the point
  // takes the normal of the face it most likely lies on (two-plane fit, Gaussian likelihood with
  // the clipped-fit σ; connectivity/wedge.hpp). Where the less likely face keeps a posterior above
  // wedge_hedge (unitless, default 0 = never), it takes the two faces' blend instead, which is
  // within 90° of the outward normal of either face.
  double wedge_angle = 0.0;
  double wedge_hedge = 0.0;
  // Own-face planes at acute edges (edge_angle, degrees, default 0 = off; else in [90, 180)): where
  // the two best supported of the first-pass PCA planes in a ball around the point (radius max(1.5 ×
  // the k-th neighbour's distance, 8σ)) form an
  // edge whose normals (each turned away from the other face's points) are more than edge_angle
  // apart, the point takes the line of the face it most likely lies on (connectivity/edge_planes.hpp).
  // There a PCA ball over both faces gives roughly one face's line, a coin toss for the other
  // face's points; right-angled edges stay out of the rule.
  double edge_angle = 0.0;
  // Where the less likely face's posterior exceeds edge_hedge (unitless, default 0 = never, at most
  // 0.5), the point takes the two faces' blend, which lies within 90° of both outward normals.
  double edge_hedge = 0.0;
  // PCA neighbourhood by radius instead, in multiples of the average spacing δ (default 0 = use k).
  double radius = 0.0;
  // Orientation method (default "mst"): "mst" = minimum spanning tree over the kNN graph with the
  // mirrored-normal confidence as weight, plus the paper's visited-neighbour vote; "bfs" = the
  // paper's breadth-first propagation; "none" = leave the PCA signs.
  std::string orientation = "mst";
  // Visibility seeds (default true): an occupancy grid of the points (voxel 2δ), its exterior by
  // flood fill, and for each point whether +n or −n leads outside; every point that the grid
  // decides is a seed of the traversal with that sign (acute edges, where every sign rule based
  // on neighbouring normals flips the far face, are then decided by the grid). Points the grid
  // cannot decide (thin walls, open or leaking shells) are oriented by the traversal as before.
  bool visibility = true;
  // Neighbours per point of the orientation graph (default 12; the graph is made symmetric).
  int orient_k = 12;
  // Orientation-graph edges across a thin wall are dropped (sheet_elevation, unitless sine, default
  // 0.7; 0 = keep every edge): where two points' normal lines agree within 30° and each lies off the
  // other's tangent plane by at least sheet_elevation × their distance and sheet_offset × the noise
  // level σ (unitless multiple, default 4), they sit on opposite sides of a wall. Clean pipe_tee at
  // 5k points (wall 1.8δ): 1,889 → 81 wrong signs of 5,000; thin_plate at 10k 443 → 82; the 50k
  // parts at 0 / 0.5 / 1% noise no worse in any cell. Where a wall's rims are too thin to carry the
  // sign a whole sheet can still turn (a 2,000-point slab 1.7δ thick: 378 → 1,006; docs/method.md).
  double sheet_elevation = 0.7;
  double sheet_offset = 4.0;
  // Consistency passes after the traversal (default 3): every point re-decides its sign by the
  // sum of n_i·n_j over its whole PCA neighbourhood and flips when it is negative; stops early
  // when a pass flips nothing. 0 = off (the traversal's signs).
  int consistency_passes = 3;
  // Two-sheet rule of the consistency passes (default 0.25, unitless share; 0 = off): where both
  // the PCA neighbours whose normal agrees with n_i and those opposed carry at least this share of
  // the |n_i·n_j| weight, and each group lies on its normals' side (a thin wall or an acute edge,
  // oriented outward), the point takes the sign of its side of the mid-plane between the groups.
  double slab_share = 0.25;
  // Neighbourhoods across thin walls (default 2, unitless multiple of the distance to the k-th
  // neighbour; 0 = off): each consistency pass lets a point whose neighbourhood along its normal
  // splits into two parallel sheets with opposed sign majorities take its own sheet's sign.
  double wall_reach = 2.0;
  // Least distance between the two sheets' mean offsets for that rule, in multiples of the noise
  // level σ (default 2, unitless; a single noisy sheet splits into halves about 1.6σ apart).
  double wall_separation = 2.0;

  void visit(ParamVisitor& v);
};

struct NormalsDiagnostics {
  double spacing = 0;             // average spacing δ of the input, input units
  int k = 0;                      // the PCA neighbourhood used (k, or more under noise: noise_ratio)
  double noise_to_reach = 0;      // σ/R measured for the noise-adaptive k (0 when it is off)
  double noise_sigma = 0;         // that σ, input units (0 when it is off)
  double noise_sheet_ratio = 0;   // plain over clipped σ (0 unless noise_sheets measured both)
  std::size_t points = 0;
  std::size_t components = 0;     // connected components of the orientation graph (one seed each)
  std::size_t flipped = 0;        // normals whose PCA sign was flipped by the orientation
  std::size_t low_confidence = 0; // tree edges whose sign decision had confidence < 0.5
  std::size_t visibility_seeds = 0;  // points whose sign the occupancy grid decided
  std::size_t relaxed = 0;        // sign flips made by the consistency passes (`flipped` counts the traversal's)
  std::size_t wedge_points = 0;   // points whose normal the acute-edge rule set (wedge_angle)
  std::size_t wedge_blended = 0;  // of those, points given the two faces' blend (wedge_hedge)
  std::size_t edge_flagged = 0;   // points whose wider ball the acute-edge planes examined (edge_angle)
  std::size_t edge_points = 0;    // of those, points given their own face's line (or the blend)
  std::size_t edge_refit = 0;     // of the examined points, those whose two candidate planes were refit
  double edge_ball = 0;           // mean points per examined ball
  std::size_t edge_blended = 0;   // of those, points given the blend (edge_hedge)
  std::size_t wall_points = 0;    // points whose neighbourhood along the normal holds two sheets (wall_reach)
  std::size_t sheet_edges = 0;    // orientation-graph edges dropped as crossing a thin wall (sheet_elevation)
  double noise = 0;               // median rms offset of neighbours from the tangent plane, input units
  double pca_seconds = 0;
  double orient_seconds = 0;
};

struct NormalsResult {
  std::vector<Vec3> normals;      // unit, one per input point, in input order
  std::vector<double> planarity;  // λ_min / (λ0+λ1+λ2) of the PCA covariance (0 = flat)
  NormalsDiagnostics diagnostics;
};

// PCA normals, then orientation. Throws InputError for fewer than 3 points or non-finite
// coordinates, UsageError for invalid parameters.
NormalsResult estimate_normals(Context& ctx, const std::vector<Vec3>& points, const NormalParams& params);

// Unoriented PCA normals only (sign arbitrary but deterministic). `spacing` = δ, needed only
// when params.radius > 0.
std::vector<Vec3> pca_normals(Context& ctx, const std::vector<Vec3>& points, const NormalParams& params,
                              double spacing, std::vector<double>* planarity = nullptr);

// Orients `normals` in place (any initial signs) with params.orientation; fills the
// orientation fields of `diag`.
void orient_normals(Context& ctx, const std::vector<Vec3>& points, std::vector<Vec3>& normals,
                    const NormalParams& params, NormalsDiagnostics* diag = nullptr);

}  // namespace primrecon
