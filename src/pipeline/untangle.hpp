// Removing self-intersections from stage 5's mesh by local smoothing. The dual mesh is built on
// the denoised points, not on the surface they were projected to, so where noise left two
// neighbouring points in each other's way a face can pierce its neighbour (a fold or a fin, a
// fraction of δ deep). Moving the vertices of intersecting faces towards their 1-ring mean
// removes most of them without changing the connectivity.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/params.hpp"
#include "core/types.hpp"
#include "pipeline/retriangulate.hpp"
#include "pipeline/shells.hpp"

#include <vector>

namespace primrecon {

struct UntangleParams {
  // Rounds of check-and-smooth (default 8; 0 disables the step).
  int max_rounds = 8;
  // Each round moves a vertex this fraction of the way to its 1-ring mean (default 0.5; in (0, 1]).
  double step = 0.5;
  // Then the pairs still intersecting are cut out with up to this many rings of faces round them
  // and triangulated again, flat (retriangulate.hpp; default 3 rings; 0 = off).
  int retriangulate_rings = 3;
  // Between the two, rounds that move the vertices of the faces still intersecting onto their
  // points' positions on the base surface (the restricted power diagram's projected seeds), the
  // 1-ring too after a round without progress (default 0 = off; 4 tried). At 50k, 1%, 4 rounds
  // clear freeform's 19 pairs and stepped_shaft's 8, but thin_plate's 20,530 only fall to 18,220
  // while its F1 drops 0.547 -> 0.496 (the base surface is far from its two sheets): docs/method.md.
  int snap_rounds = 0;
  // First, in stage 5's first mesh (before the untangling): a closed piece with a crossing face
  // inside which the winding number is 2 or -1 (shells.hpp) is where the normals came out
  // reversed; its points' normals are turned round and stage 5 runs again (default true; only
  // meshes with such a piece change). anchor_dense at 1%: a bore's wall, 2,227 points, 4,454 faces
  // crossing themselves; F1 0.8026 -> 0.8183, NC 0.846 -> 0.855, crossing pairs 328 -> 2.
  bool reorient_inverted_shells = true;
  // With it, the reversal goes on over the rest of each patch it reached: points of the same
  // segment within this x delta of a turned point, their normals within 60 degrees of its old one,
  // are turned too, and reach on (shells.hpp, reverse_rest_of_patches; default 2 delta; 0 = off).
  // anchor_dense at 1% with the coaxial snap: the shell held 689 of the bore's ~2,700 reversed
  // points, and the half-turned wall took F1 0.8307 (no reorientation) to 0.7403: docs/method.md.
  double reorient_patch_radius = 2.0;
  // Last, when pairs still cross: remove such pieces (default true). On anchor_dense at 1% without
  // the reorientation: 328 -> 2 pairs, F1 0.8026 -> 0.7972, EF1 0.131 -> 0.145.
  bool remove_inverted_shells = true;
  // With them, a closed crossing piece (not the largest) whose mean thickness 3|V|/A is below this
  // fraction of sqrt(A) goes whatever its winding number (default 0.02: a disc 3% as thick as it is
  // wide; a sphere scores 0.28; 0 = off). anchor_dense at 1%: a 274-face piece inside the part,
  // 0.09 delta thick with a slightly negative volume (so it read as a cavity), held all 79 pairs
  // left; without it F1 0.8072 -> 0.8055, pairs 79 -> 0.
  double flat_shell_thickness = 0.02;

  void visit(ParamVisitor& v) {
    v.field("max_rounds", max_rounds, "rounds of smoothing the vertices of self-intersecting faces (0 = off)");
    v.field("snap_rounds", snap_rounds, "rounds moving the vertices of faces still intersecting onto the base surface (0 = off)");
    v.field("step", step, "fraction of the way to the 1-ring mean a vertex moves per round");
    v.field("retriangulate_rings", retriangulate_rings, "rings of faces cut out round a pair smoothing leaves, triangulated again (0 = off)");
    v.field("reorient_inverted_shells", reorient_inverted_shells, "in stage 5's first mesh, turn round the normals of the points of closed pieces with a crossing face inside which the winding number is 2 or -1, and run stage 5 again");
    v.field("reorient_patch_radius", reorient_patch_radius, "with reorient_inverted_shells, also turn round the rest of each patch a reversal reached: same-segment points within this x delta whose normals agree with a turned point's old one (0 = off)");
    v.field("remove_inverted_shells", remove_inverted_shells, "remove closed pieces with a crossing face inside which the winding number is 2 or -1, when pairs are left");
    v.field("flat_shell_thickness", flat_shell_thickness, "with remove_inverted_shells, also remove closed crossing pieces thinner (3|V|/A) than this fraction of sqrt(area) (0 = off)");
  }
};

// Throws UsageError for parameters out of range (run_pipeline checks them before any work).
void validate(const UntangleParams& params);

struct UntangleResult {
  std::size_t pairs_before = 0, pairs_after = 0;  // intersecting face pairs
  std::size_t vertices_moved = 0;
  int rounds = 0;
  std::size_t pairs_after_smoothing = 0;
  std::size_t pairs_after_snapping = 0;
  std::size_t vertices_snapped = 0;   // put on the base surface (after the smoothing moved vertices_moved)
  std::size_t pairs_left_alone = 0;    // of pairs_after: pairs with a `left_alone` face, never smoothed
  RetriangulateResult retriangulated;  // the fallback after smoothing
  InvertedShells inverted_shells;      // removed last (remove_inverted_shells); pairs_after counts without them
};

// Smooths the vertices of self-intersecting faces, non-`fixed` ones first; the fixed ones (feature
// points, on their curves) and the 1-ring join in when a round makes no progress. Keeps the
// positions with the fewest intersecting pairs, so it never makes the count worse. Then the pairs
// left are retriangulated (retriangulate_crossings): that changes the connectivity locally and
// leaves the discs' inner vertices in no face (the caller drops them: drop_unused_vertices).
// Pairs with a face marked in `left_alone` (per face, or empty) are neither smoothed nor cut out,
// only counted: a hole fill that spans two sheets crosses the other sheet however its vertices
// move, and smoothing it drags the sheets along (thin_plate at 1%: F1 0.62 → 0.54).
// `on_surface` (per vertex, or empty: no snapping) is each vertex's position on the base surface.
// Last, with pairs left, inverted shells that cross are removed (remove_inverted_shells): their
// vertices, too, are left in no face.
UntangleResult untangle_self_intersections(Context& ctx, TriangleMesh& mesh, const std::vector<char>& fixed,
                                           const UntangleParams& params, const std::vector<char>& left_alone = {},
                                           const std::vector<Vec3>& on_surface = {});

}  // namespace primrecon
