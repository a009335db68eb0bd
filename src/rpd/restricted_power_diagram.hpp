// The restricted power diagram (RPD) of weighted seeds on a triangle mesh, and its dual, the
// restricted Delaunay triangulation (RDT), repaired into a closed, oriented 2-manifold. With no
// weights it is the restricted Voronoi diagram (RVD) of stage 1; stage 5 passes the weights of
// the paper's equation (3.2).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/params.hpp"
#include "core/types.hpp"

#include <cstddef>
#include <string>
#include <vector>

namespace primrecon {

struct RpdParams {
  // Nearest seeds fetched per seed as candidate bisectors (default 20). Only a speed knob: a
  // security-radius test fetches more whenever these cannot prove the cell complete, so the
  // result does not depend on it.
  int neighbours = 20;
  // Project the seeds onto the surface (closest point) before computing the cells (default
  // true, as in the paper's §2.7). The dual keeps the seeds' original positions as vertices.
  bool project_seeds = true;
  // Sheet separation (default 120 degrees; 180 turns it off): a seed takes no part in the
  // diagram on surface triangles whose normal makes a larger angle with the normal at the seed's
  // projection. Without it the cells of seeds on one sheet of a thin wall spill onto the other
  // sheet and the dual connects the two; 120 keeps every convex sharp edge down to 60 degrees.
  double sheet_angle = 120.0;
  // Keep only the connected component of each restricted cell that holds its seed (default
  // true, as geogram does): on coarse or sharply curved surfaces a cell can fall apart into
  // pieces that are not discs, and their triangles make the dual non-manifold. The dropped
  // pieces' area is left to the neighbouring cells' triangles and the hole filling.
  bool seed_component_only = true;
  // Keep the clipped cell polygons in RpdResult::cells, for export or inspection (default false;
  // costs memory proportional to the number of cell pieces).
  bool keep_cells = false;
  // Repair the dual into a closed 2-manifold (default true). When false, `dual` holds the raw
  // restricted Delaunay triangles, deduplicated and sorted.
  bool repair = true;
  // Largest hole, in boundary edges, that the repair fills (default 32 edges). Larger holes are
  // left open and counted in RpdDiagnostics::holes_left.
  int max_hole_edges = 32;
  // Face-connected pieces of the dual with fewer faces than this are removed and their seeds
  // inserted into the rest (default 16 faces; 0 keeps every piece). No closed surface of a sampled
  // part is that small: such a piece is a sliver the other repairs left, and the hole filler
  // would close it into a pillow (a face and its reverse).
  int min_component_faces = 16;
  // A hole that ear clipping cannot close (every diagonal already an edge, a pinched loop, or a
  // rim face turned the wrong way) is retried after removing the faces round it, one more ring per
  // try, up to this many rings (default 3; 0 = off). The removed faces' inner vertices leave the
  // dual and are inserted again like isolated seeds.
  int regrow_rings = 3;
  // Last resort for holes longer than max_hole_edges, up to this many boundary edges (default
  // 1024; 0 leaves them open): the loop is triangulated in the plane of its Newell normal when it
  // projects to a simple polygon there (a height field: its triangles cannot cross one another),
  // else by the same ear clipping. A closed part's output must be closed; thin_plate and freeform
  // at 1% noise each had one such hole (84 and 33 edges). Counted in holes_filled_large.
  int max_large_hole_edges = 1024;
  // When every fill of such a long hole crosses other faces, and regrowing cannot close it either,
  // keep the first fill anyway (default true; false leaves the hole open). The output is then
  // closed but self-intersecting there; the pipeline's untangling smooths or cuts the crossings
  // out and counts what it cannot. Counted in holes_closed_crossing. Also the last resort for any
  // other hole the repair would leave open (the small-hole path's, and a boundary that cannot be
  // traced into one oriented loop): regrown with each fill checked for crossings, the first crossing
  // fill kept (anchor_dense at 1 % with the coaxial snap: an 82-edge boundary round a reversed face;
  // holes_regrown_crossing, holes_untraced).
  bool close_crossing_holes = true;

  void visit(ParamVisitor& v) {
    v.field("neighbours", neighbours, "candidate neighbour seeds per seed (count; more fetched when needed)");
    v.field("project_seeds", project_seeds, "project seeds onto the surface before building cells");
    v.field("sheet_angle", sheet_angle, "max angle between a seed's surface normal and a triangle it competes on (degrees; 180 = off)");
    v.field("seed_component_only", seed_component_only, "keep only the connected piece of each cell that holds its seed");
    v.field("keep_cells", keep_cells, "keep the restricted cell polygons in the result");
    v.field("repair", repair, "repair the dual into a closed, oriented 2-manifold");
    v.field("max_hole_edges", max_hole_edges, "largest hole filled by the repair (boundary edges)");
    v.field("regrow_rings", regrow_rings, "rings of faces removed round a hole ear clipping cannot close, before retrying (0 = off)");
    v.field("max_large_hole_edges", max_large_hole_edges, "holes longer than max_hole_edges, up to this many edges, are filled in their best plane (0 = left open)");
    v.field("close_crossing_holes", close_crossing_holes, "keep a hole's fill that crosses other faces rather than leave the hole open (long holes; regrown loops of any other)");
    v.field("min_component_faces", min_component_faces, "smaller pieces of the dual are removed, their seeds inserted into the rest (faces)");
  }
};

// The part of one seed's power cell inside one surface triangle: a convex polygon in that
// triangle's plane, counter-clockwise seen from the side the triangle's normal points to.
struct RestrictedCell {
  int seed = -1;
  int surface_face = -1;
  std::vector<Vec3> polygon;
};

struct RpdDiagnostics {
  std::size_t seeds = 0;
  std::size_t surface_faces = 0;
  std::size_t seeds_projected = 0;          // seeds farther than 1e-12 x bbox diagonal from the surface
  double max_projection_distance = 0.0;     // largest seed-to-surface distance, in input length units
  std::size_t cell_pieces = 0;              // (seed, surface triangle) pairs with a non-empty polygon
  std::size_t neighbour_refetches = 0;      // cells whose candidate list had to be enlarged
  std::size_t degenerate_faces = 0;         // surface triangles of zero area, skipped
  std::size_t uncovered_faces = 0;          // surface triangles on which no seed competes (sheet test)
  std::size_t exact_fallbacks = 0;          // predicate evaluations the floating-point filter could not decide
  std::size_t perturbed_ties = 0;           // exact ties decided by the symbolic perturbation

  std::size_t split_cells = 0;               // seeds whose restricted cell has several connected components
  std::size_t dropped_pieces = 0;            // cell pieces outside their seed's component, dropped
  std::size_t dual_dropped = 0;              // restricted Delaunay triangles of dropped pieces

  std::size_t dual_raw = 0;                 // restricted Delaunay triangles found (before any repair)
  std::size_t dual_duplicates = 0;          // triangles on the same three seeds found twice, dropped
  std::size_t pinched_seeds_inserted = 0;    // two-neighbour cells: seed inserted on the dual edge of its neighbours
  std::size_t nonmanifold_removed = 0;      // triangles removed at edges with more than two faces
  std::size_t nonmanifold_vertex_removed = 0;  // triangles removed to split non-manifold vertices
  std::size_t holes_filled = 0;
  std::size_t hole_triangles_added = 0;
  std::size_t holes_left = 0;               // boundary loops too large (or impossible) to fill
  std::size_t holes_too_large = 0;          // of holes_left: longer than RpdParams::max_hole_edges
  std::size_t holes_regrown = 0;            // of holes_filled: closed after removing up to 3 rings of faces round them
  std::size_t hole_faces_removed = 0;       // faces those regrown holes took out
  std::size_t holes_filled_large = 0;       // of holes_filled: longer than max_hole_edges (last resort)
  std::size_t holes_closed_crossing = 0;    // of holes_filled: fills kept although they cross other faces
  std::size_t holes_regrown_crossing = 0;   // of those: a regrown loop's fill, the last resort for any hole
  std::size_t holes_untraced = 0;           // of holes_regrown: boundaries not traced into one oriented loop
  std::size_t orientation_flips = 0;        // triangles re-oriented to agree with their component
  std::size_t small_component_faces_removed = 0;  // faces of pieces below RpdParams::min_component_faces
  std::size_t isolated_inserted = 0;         // seeds with a cell but in no repaired triangle, split into the nearest one
  std::size_t isolated_seeds = 0;           // seeds in no triangle of the final dual (includes hidden ones)

  double seconds_projection = 0.0;
  double seconds_cells = 0.0;
  double seconds_repair = 0.0;
};

struct RpdResult {
  // Vertices = the seeds as given (not projected), faces = the (repaired) restricted Delaunay
  // triangulation, oriented like the surface's faces (outward for an outward-oriented surface).
  TriangleMesh dual;
  // Non-empty pieces of the restricted cells, sorted by (seed, surface_face); only when
  // RpdParams::keep_cells. With seed_component_only, the dropped pieces are not listed.
  std::vector<RestrictedCell> cells;
  // The restricted Delaunay triangles as found, before repair (duplicates and those of dropped
  // cell pieces removed, sorted), each
  // with its witness: the point of surface face rdt_face[t] where the three cells meet, at equal
  // power distance from the three (projected) seeds.
  std::vector<Triangle> rdt;
  std::vector<Vec3> rdt_witness;
  std::vector<int> rdt_face;
  // Seeds whose power cell misses the surface (hidden by heavier neighbours, or duplicates of a
  // lower-indexed seed), in increasing order.
  std::vector<int> hidden_seeds;
  // The triangles of RpdParams::close_crossing_holes' fills (seed indices, as added by the repair;
  // the isolated-seed insertion may have split some since), so that later steps can leave them be.
  std::vector<Triangle> crossing_fill;
  // Where each seed sits on the surface, as the cells saw it (the seeds themselves without
  // RpdParams::project_seeds): a position for a vertex that must leave a crossing (the untangling).
  std::vector<Vec3> seed_on_surface;
  RpdDiagnostics diagnostics;
};

// Throws UsageError for an out-of-range parameter (so a pipeline can check before any work).
void validate(const RpdParams& params);

// Power distance |x - p|^2 - w_p. `weights` is empty (RVD: all weights 0) or one weight per seed,
// in squared length units. Ties (four cells through one point, cocircular seeds) are broken by a
// symbolic perturbation of the weights, w_i - eps * i, decided with exact arithmetic, so every
// restricted Delaunay triangle is decided once and consistently.
// Throws InputError for an empty surface, no seeds, non-finite coordinates or weights, or a
// weight count that differs from the seed count; Cancelled through the Context's progress.
RpdResult restricted_power_diagram(Context& ctx, const TriangleMesh& surface, const std::vector<Vec3>& seeds,
                                   const std::vector<double>& weights, const RpdParams& params);

// Shorthand for the equal-weight case (stage 1).
inline RpdResult restricted_voronoi_diagram(Context& ctx, const TriangleMesh& surface,
                                            const std::vector<Vec3>& seeds, const RpdParams& params) {
  return restricted_power_diagram(ctx, surface, seeds, {}, params);
}

// Writes the cell polygons as an OBJ file (one `f` per piece, `g seed_<i>` groups), atomically
// (temporary file renamed on success). Throws InputError when the file cannot be written.
void write_cells_obj(const std::string& path, const std::vector<RestrictedCell>& cells);

// Area of every seed's restricted cell (sum over its pieces); seeds without a cell get 0.
std::vector<double> cell_areas(const std::vector<RestrictedCell>& cells, std::size_t seed_count);

}  // namespace primrecon
