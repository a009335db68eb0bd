// Internal to the segmentation module: the problem the GA solves, one chromosome (a labelling of
// the graph with a fitted primitive per patch), its energy E_fit, and the operators on it.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/random.hpp"
#include "primitives/fit.hpp"
#include "segmentation/graph.hpp"
#include "segmentation/segmentation.hpp"

#include <functional>
#include <algorithm>
#include <limits>
#include <span>
#include <vector>

namespace primrecon::seg {

struct Problem {
  Problem(const std::vector<Vec3>& p, const std::vector<Vec3>& n, const PointGraph& g) : points(p), normals(n), graph(g) {}
  const std::vector<Vec3>& points;
  const std::vector<Vec3>& normals;
  const PointGraph& graph;
  double sigma = 1;        // distance noise (length)
  double sigma_a = 0.1;    // normal noise (radians)
  double truncation = 9;   // T
  double normal_cap = 0.5;  // the normal term of ρ is capped at normal_cap · T
  double patch_cost = 12, edge_cost = 0.15, w_error = 1, w_prior = 1;
  int min_size = 12;
  // Final merge of equivalent patches: on each part, the union's primitive may raise the mean ρ
  // by at most this much.
  double equivalence_slack = 0.5;
  // split_misfit: neighbourhood-averaged signed distance (σ units) beyond which points are off
  // their patch's primitive; 0 = no splits.
  double split_offset = 1.0;
  // greedy_expansion: a seed neighbourhood no plane explains is tried with its best-typed fit.
  bool curved_seeds = true;
  // split_creases: smallest mean angle (radians) between the two primitives' normals along the
  // split's boundary; 0 = no crease splits. crease_planes: planes are candidates too.
  double crease = 0;
  bool crease_planes = false;
  double crease_margin = 1;  // split_creases: extra patch priors a split must save
  bool crease_coaxial = false;  // split_creases: also fit the pieces about a neighbour's axis
  FitParams fit;
  std::vector<double> flatness;  // per point: local PCA residual (length), for seed order

  std::size_t size() const { return points.size(); }

  // Truncated residual of point i on primitive p: (d/σ)² + (θ/σ_a)², θ the unsigned normal angle
  // (θ² ≈ 2(1 − |cos θ|), exact to O(θ⁴) and free of acos).
  double rho(int i, const PreparedPrimitive& p) const {
    const Vec3& x = points[std::size_t(i)];
    Vec3 m;
    const double d = p.distance(x, &m) / sigma;
    const double c = std::abs(normals[std::size_t(i)].dot(m));
    // The normal term is capped at T/2: stage-1 normals are least reliable exactly where patches
    // meet, so a bad normal alone must not turn a point on the surface into noise.
    const double a = std::min(2.0 * (1.0 - c) / (sigma_a * sigma_a), normal_cap * truncation);
    return std::min(d * d + a, truncation);
  }
  // E_size contribution of a patch of n points (noise-point units).
  double size_term(std::size_t n) const { return n < std::size_t(min_size) ? double(std::size_t(min_size) - n) : 0.0; }
};

struct Patch {
  PreparedPrimitive prim{Primitive{}};
  std::vector<int> members;
  double cost = 0;              // Σ ρ over members
  std::size_t fitted_size = 0;  // member count at the last full type selection
  bool dirty = true;            // needs a refit
  bool cost_valid = false;      // `cost` matches the current primitive and members
  bool fixed = false;           // refresh() keeps the primitive (snap_coaxial's trials only)
};

struct Chromosome {
  std::vector<int> label;       // per point, -1 = noise
  std::vector<Patch> patches;   // indexed by label
  double energy = std::numeric_limits<double>::infinity();
  std::size_t noise = 0, cut_edges = 0;

  void set(int point, int l) {
    int& cur = label[std::size_t(point)];
    if (cur == l) return;
    if (cur >= 0) patches[std::size_t(cur)].dirty = true, patches[std::size_t(cur)].cost_valid = false;
    if (l >= 0) patches[std::size_t(l)].dirty = true, patches[std::size_t(l)].cost_valid = false;
    cur = l;
  }
};

// Robust fit of a point set: fit_best (or the same type refined from `previous` when given), then,
// when some points are beyond the truncation, once more on the inliers only.
Fit fit_patch(const Problem& pb, const std::vector<int>& members, const Primitive* previous = nullptr);

// Rebuilds member lists, refits dirty patches, dissolves patches too small to fit (< 3 points)
// into noise, drops empty ones (relabelling), and recomputes the energy.
void refresh(const Problem& pb, Chromosome& ch);
// E_fit for the cached patch costs (docs/method.md, "Stage 2").
double energy(const Problem& pb, const Chromosome& ch);

// Initialisation.
Chromosome greedy_expansion(const Problem& pb, const std::vector<int>& seed_order);
Chromosome average_initialisation(const Problem& pb, Rng& rng);
std::vector<int> seed_order(const Problem& pb, Rng* perturb);

// Mutation operators. Those on one patch (merge_adjacent, expand_patch, contract_patch) leave the
// refresh() to the caller, so patch indices stay valid; the others end with refresh().
// Greedy: only if E drops. The mutation tries the `max_candidates` neighbours sharing the most
// graph edges; a face split into two pieces that meet along a short neck (l_bracket's L-shaped
// side faces) is not among them for either piece, so the final sweep tries every neighbour.
bool merge_adjacent(const Problem& pb, Chromosome& ch, int patch, std::size_t max_candidates = 4);
void merge_sweep(const Problem& pb, Chromosome& ch);
// merge_adjacent over every neighbour of every patch, largest first; each merge is kept only when
// E_fit after the refit is lower.
bool merge_all_neighbours(const Problem& pb, Chromosome& ch);
// Splits off, as new patches, the connected pieces of a patch whose neighbourhood-averaged signed
// distance to its primitive exceeds pb.split_offset σ on one side: a surface the patch swallowed
// (a narrow band next to it, the other sheet of a thin plate). Leaves the refresh() to the caller.
bool split_misfit(const Problem& pb, Chromosome& ch, int patch);
// split_misfit on every patch, then boundaries, noise and merges settle; kept only when E_fit drops.
void split_sweep(const Problem& pb, Chromosome& ch);
// Merges adjacent patches whose union one primitive explains as well as each part is explained by
// its own (mean ρ of the union refit ≤ equivalence_ratio × the larger part's + slack), whatever
// E_fit says: large fragments of one surface, split where their fits exploit a local bias, cost
// more residual than a patch's prior when joined, so the energy alone keeps them apart.
void merge_equivalent(const Problem& pb, Chromosome& ch);
// Pairs (a, b), a < b, of adjacent patches with the number of graph edges they share, most shared
// first (ties in (a, b) order, so the order is deterministic).
std::vector<std::pair<std::pair<int, int>, int>> adjacent_pairs(const Problem& pb, const Chromosome& ch);
// The points of patches a and b within `rings` graph rings of their common boundary, in
// breadth-first order (the boundary points first: `boundary`, if given, receives how many).
// `depth` (one entry per point, -1 outside) receives each zone point's ring; the caller resets
// it to -1 on the zone afterwards.
std::vector<int> boundary_zone(const Problem& pb, const Chromosome& ch, int a, int b, int rings, std::vector<int>& depth,
                               std::size_t* boundary = nullptr);
// Merges two non-plane patches that do not touch but share a neighbour patch when one refitted
// primitive for both lowers E_fit and the gap between them lies on it: the pieces of a narrow band (a chamfer ring) that its wider
// neighbour cut apart where the band is narrowest, which no merge of adjacent patches can join.
bool merge_separated(const Problem& pb, Chromosome& ch);
// Whether patch c can be reached from patch a over the graph within `max_rings` rings through
// points `prim` explains (ρ < T): the gap between two pieces of one band lies on that band.
bool bridged(const Problem& pb, const Chromosome& ch, int a, int c, const PreparedPrimitive& prim, int max_rings = 24);
// Merges each group of non-plane patches that pairwise do not touch but share a neighbour and are
// bridged on one quick union fit (the pieces of a ring a wider face cut apart, merge_separated's
// candidates), all at once, when one refitted primitive explains their positions: E_fit with ρ's
// distance term alone drops. Pairs fail where the group passes: each piece's free fit bends to
// the stage-1 normals, which rotate across a narrow band, and two pieces do not fix the ring's axis.
bool merge_rings(const Problem& pb, Chromosome& ch);
// Per patch: the other patches it shares a graph edge with (sorted).
std::vector<std::vector<int>> patch_neighbours(const Problem& pb, const Chromosome& ch);
bool is_plane(const Chromosome& ch, int patch);
// Pairs (a < c) of patches that do not touch but share a neighbour in `adj` (patch_neighbours),
// kept by `keep`: the candidate pieces of one band a wider face cut apart.
std::vector<std::pair<int, int>> separated_pairs(const std::vector<std::vector<int>>& adj,
                                                 const std::function<bool(int, int)>& keep);
// The screen of such a pair before any full fit: a quick fit on an even 100-point sample of the
// union explains it (mean ρ ≤ T/2), is curved when `curved_only`, and bridges the gap (bridged()).
bool one_band(const Problem& pb, const Chromosome& ch, int a, int c, bool curved_only);
// Patch indices by decreasing size (ties by index).
std::vector<int> largest_first(const Chromosome& ch);
void dissolve_small(const Problem& pb, Chromosome& ch);
// Chooses each patch's type again on its current members (fit_patch without a previous
// primitive) and keeps the new primitive when it lowers the patch's Σρ: during the generations
// small changes only refine the type chosen when the patch was smaller.
bool retype(const Problem& pb, Chromosome& ch);
// Refits every patch larger than pb.fit.max_points on up to `max_points` of its members (0 = all),
// same type, warm-started; keeps the refit when Σρ over the members drops. Labels do not change.
bool refit_on_all_points(const Problem& pb, Chromosome& ch, int max_points);
// Each sphere patch is refitted as a cylinder and as a cone (the simpler first); the lowest Σρ
// over its members wins, whatever fit_best's complexity margin says.
bool retype_spheres(const Problem& pb, Chromosome& ch);
// For each pair of adjacent patches, the points within `rings` graph rings of their boundary that
// lie off their own primitive (neighbourhood-mean signed distance beyond pb.split_offset σ),
// connected across the boundary, become a patch of their own when E_fit drops after the
// boundaries settle: a chamfer band the two faces shared between them.
bool insert_bands(const Problem& pb, Chromosome& ch, int rings);
// Splits each patch (non-plane unless pb.crease_planes) whose two-primitive fit, grown from the
// band of `rings` graph rings along its border with one of its three most adjacent neighbours and
// settled by likelier-primitive assignment, lowers E_fit without charging the new boundary's
// edges, and whose two primitives meet at ≥ pb.crease along it: a narrow face merged into its
// neighbour across a crease (two passes; ends with refresh()). Returns the number of splits.
// With pb.crease_coaxial, a patch that is or borders a cylinder or cone is split only with both
// parts fitted about one of those axes (fit_coaxial, on the two sides of the profile's best
// two-line breakpoint, each >= a tenth of the patch); the two parts are appended to `pieces` and
// are not split again.
struct CoaxialPiece {
  Primitive primitive;       // fitted about the shared axis on the split's partition
  std::vector<int> members;  // its points at the split
};
int split_creases(const Problem& pb, Chromosome& ch, int rings, std::vector<CoaxialPiece>* pieces = nullptr);
// The plane normal to the axis, cylinder or cone about it (a line fitted to the members' profile,
// the simplest that is not clearly worse, on positions): a turned part's shoulders and chamfers.
Fit fit_coaxial(const Problem& pb, const std::vector<int>& members, const Vec3& origin, const Vec3& axis);
// After the last refits: the patches holding most of each split's two pieces take the pieces'
// coaxial primitives back (the boundary sweeps' free refits tilt a narrow band again) unless that
// costs more than a patch's prior each in Σ min((d/σ)², T), each point on the nearer of the two.
// Labels do not change. Returns the number of patches changed.
int keep_coaxial(const Problem& pb, Chromosome& ch, const std::vector<CoaxialPiece>& pieces);
// After the last refits: each cylinder or cone patch whose axis is within max_angle (radians) of
// a larger cylinder's or cone's, and whose axis passes that one's within max_offset × its members'
// mean distance from its own axis, is refitted about the larger one's axis (fit_coaxial: plane,
// cylinder or cone), its boundaries settled with that primitive held, refitted about the axis on
// its new members, twice more; kept when E_fit drops. A turned part's chamfer, a narrow band whose
// free fit tilts with the stage-1 normals that rotate across it (hex_nut: 2°, its apex 0.03 off the
// bore's axis), is coaxial with the part's bore or shaft. Returns the patches snapped.
int snap_coaxial(const Problem& pb, Chromosome& ch, double max_angle, double max_offset);
// For the output: for each pair of adjacent patches about one axis (the larger cylinder's or cone's;
// the other a plane normal to it or a cylinder or cone within max_angle of it) whose profiles are
// straight lines meeting at a corner where their boundary is, the points within `rings` graph rings
// of the boundary go to the nearer face with its extent (the polyline of the two profile rays from
// the corner, positions only: the Bayes rule at equal priors). With `chamfers`, a cut of the corner
// (the chamfer's two ends on the two rays, a σ/2 grid up to 12σ) becomes a patch of its own, a
// cone, plane or cylinder about the axis, when it lowers Σ min((d/σ)², T) over the zone by more
// than (1 + pb.crease_margin) patch priors, holds >= max(2m, 24) points and meets both faces at
// >= pb.crease. Primitives are kept (the chamfer's is the cut's line); costs are recomputed.
// Returns the points moved; `inserted` counts the chamfers.
// With `planes`, two planes meeting at >= pb.crease are such a pair too, in the cross-section
// normal to their crease line. With `spheres`, a sphere and a plane, cylinder or cone whose axis
// passes through its centre are such a pair, the sphere's profile an arc of its great circle.
// Points in `outline` (rim_normals' thin-wall outlines) keep their labels.
int settle_profile_corners(const Problem& pb, Chromosome& ch, int rings, double max_angle, bool chamfers, bool planes,
                           bool spheres, const std::vector<int>& outline, int* inserted);
void expand_patch(const Problem& pb, Chromosome& ch, int patch, int rings);
void contract_patch(const Problem& pb, Chromosome& ch, int patch);
void fine_tune_boundaries(const Problem& pb, Chromosome& ch, int sweeps);
void absorb_noise(const Problem& pb, Chromosome& ch);
// For the output only: every unassigned point within √T σ (distance alone, whatever its normal) of
// the primitive of an adjacent patch joins the nearest such patch, spreading over the graph; the
// primitives are not refitted.
void assign_leftovers(const Problem& pb, Chromosome& ch);
// thin_wall_rim_normals' settings (DetectionParams::rim_*).
struct RimParams {
  double max_angle_deg = 5;     // the two sheets' planes are this close to parallel (degrees)
  // Their separation, σ units: above this (pieces of one face, 0.6–1.1σ apart in the probes of
  // flange, l_bracket and pipe_tee at 0.5 %, are not a wall; thin_plate's sheets are 3.4σ apart).
  double min_wall = 2;
  double max_wall = 6;          // and below this
  // One plane patch holds both sheets when its members' mean distances on either side differ by
  // more than this (σ units; one noisy sheet: 1.6).
  double min_spread = 2.5;
  double max_central = 0.25;  // and fewer than this fraction of its members lie within σ/2 of it
  // Two planes: the smaller has at least this fraction of the larger's points, and at least
  // min_stacked of it projects within 2 spacings of the larger (the sheets lie on top of each other).
  double min_balance = 0.25;
  double min_stacked = 0.5;
  double spacing = 0;  // δ (length)
  double min_share = 0.2;  // each plane of a wall holds at least this fraction of all points
  int neighbours = 48;          // footprint neighbourhood (points)
  double outline_offset = 0.4;  // centroid offset marking the outline, × the mean neighbour distance
};
// Before the GA: for each pair of graph-adjacent, near-parallel plane patches of `probe` a thin
// wall apart (rp.min_wall–max_wall σ), and each plane patch that holds both sheets, the points whose neighbourhood in the wall's mid-plane
// is off-centre (the outline of the footprint: the rims) get the outward outline direction as
// their normal in `normals`. Returns those points (ascending).
// A thin wall found by thin_wall_rim_normals: the sheets' common normal, a point on the mid-plane,
// their separation (length).
struct ThinWall {
  Vec3 normal, mid;
  double h = 0;
};
// `walls` (if given) receives the walls, `wall_of` (if given) the wall of each returned point.
std::vector<int> thin_wall_rim_normals(Context& ctx, const Problem& pb, const Chromosome& probe, const RimParams& rp,
                                       std::vector<Vec3>& normals, std::vector<ThinWall>* walls = nullptr,
                                       std::vector<int>* wall_of = nullptr);
// For the output, after the last pass: a segment most of whose members are `outline` points of one
// wall is a rim, a face across the wall (its sides are perpendicular to the sheets). Its primitive
// is refitted in the wall's mid-plane: a line (a plane containing the wall's normal) or, where the
// primitive was curved and a circle fits the footprint better, a circle (a cylinder along the wall's
// normal). A rim 2–3 δ tall fitted freely tilts by up to 20° at 0.5 % noise (thin_plate, 50k).
// With `extend`, an outline point in no rim segment joins the nearest refitted rim of its wall
// within 2σ whose normal is within 30° of its outline direction (`outward`, indexed by point).
struct RimSquaring {
  int squared = 0;   // segments refitted
  int extended = 0;  // outline points relabelled onto a rim
  int refined = 0;   // rims moved onto the footprint's edge (refine_edge)
};
RimSquaring square_rims(std::span<const Vec3> points, std::span<const Vec3> outward, const std::vector<ThinWall>& walls,
                        const std::vector<int>& outline, const std::vector<int>& wall_of, double sigma, bool extend,
                        bool refine_edge, std::vector<int>& segment, std::vector<Primitive>& primitives);
// For the output, after square_rims (docs/method.md "Wall sheets"): each wall's segments (faces in
// its slab, normals within max_tilt of its normal, on its footprint) and the unassigned points on
// its footprint within 4 spreads of its mid-plane (outline points excepted) are replaced by two
// planes, the sheets of a two-Gaussian fit of their offsets; each point
// goes to the sheet its offset is likelier under and takes that sheet's outward normal (solid
// between the sheets). Returns the walls resolved; `segment` and `primitives` are renumbered, and
// `wall_sheet` (per segment) marks the sheets: 1 where `stage1` (the input normals) had at least
// min_stage1_agreement of the wall's points on their sheet's side, 2 elsewhere.
struct WallSheetParams {
  double max_tilt_deg = 30;     // a wall segment's normals within this of the wall's (degrees)
  double slab = 2.5;            // a wall segment's median offset from the mid-plane below slab × h
  double min_separation = 1.2;  // the fitted sheets at least this many fitted σ apart
  double min_share = 0.3;       // each sheet at least this share of the wall's points (a wall's two sides hold about as many)
  int min_points = 200;         // the wall's segments hold at least this many points
  double min_stage1_agreement = 0.8;  // wall_sheet 1 (stage 1 trusted) from this share on
};
int resolve_wall_sheets(std::span<const Vec3> points, const std::vector<ThinWall>& walls,
                        const std::vector<int>& outline, std::span<const Vec3> stage1, double spacing, const WallSheetParams& params,
                        std::vector<int>& segment, std::vector<Primitive>& primitives, std::vector<Vec3>& normals,
                        std::vector<char>& wall_sheet);
// After the GA: the `outline` points (thin_wall_rim_normals) are segmented on their own (greedy
// expansion on the graph they induce); its patches of >= max(2m, 24) points join `ch` as new
// patches, kept when E_fit drops after two boundary sweeps. Returns the patches added.
int insert_rims(const Problem& pb, Chromosome& ch, const std::vector<int>& outline);
// Crossover: `child` (a copy of one parent) takes `other`'s boundary between two adjacent patches.
void crossover(const Problem& pb, Chromosome& child, const Chromosome& other, Rng& rng);

}  // namespace primrecon::seg
