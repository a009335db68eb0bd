// SPDX-License-Identifier: GPL-3.0-or-later
#include "pipeline/untangle.hpp"

#include "core/errors.hpp"
#include "eval/mesh_validity.hpp"
#include "segmentation/graph.hpp"

#include <algorithm>
#include <limits>

namespace primrecon {

namespace {

using FacePairs = std::vector<std::pair<int, int>>;

// The intersecting pairs after some faces moved: the first check's pairs between faces that did
// not move, plus a check of the pairs with a moved face. A round then costs a fraction of a
// whole-mesh check.
Triangle sorted(Triangle t) {
  std::sort(t.begin(), t.end());
  return t;
}

// Drops the pairs with a face marked in `left_alone` (empty: none).
FacePairs without(FacePairs pairs, const std::vector<char>& left_alone) {
  if (left_alone.empty()) return pairs;
  const auto marked = [&](int f) { return std::size_t(f) < left_alone.size() && left_alone[std::size_t(f)] != 0; };
  pairs.erase(std::remove_if(pairs.begin(), pairs.end(), [&](const auto& p) { return marked(p.first) || marked(p.second); }),
              pairs.end());
  return pairs;
}

FacePairs recheck(Context& ctx, const TriangleMesh& mesh, const std::vector<char>& face_moved, const FacePairs& initial,
                  const std::vector<char>& left_alone) {
  FacePairs out = without(self_intersections(ctx, mesh, std::numeric_limits<std::size_t>::max(), face_moved).examples, left_alone);
  for (const auto& [a, b] : initial)
    if (!face_moved[std::size_t(a)] && !face_moved[std::size_t(b)]) out.emplace_back(a, b);
  std::sort(out.begin(), out.end());
  return out;
}

// Both leave the mesh at the positions with the fewest pairs, and `pairs` the pairs there without
// the left-alone ones (what a whole-mesh check would find; it is not run again).
void smooth(Context& ctx, TriangleMesh& mesh, const std::vector<char>& fixed, const UntangleParams& params,
            const FacePairs& initial, const std::vector<char>& left_alone, UntangleResult& res, FacePairs& pairs);
void snap(Context& ctx, TriangleMesh& mesh, const std::vector<char>& fixed, const std::vector<Vec3>& on_surface,
          const UntangleParams& params, const std::vector<char>& left_alone, UntangleResult& res, FacePairs& pairs);

}  // namespace

void validate(const UntangleParams& params) {
  if (!(params.step > 0 && params.step <= 1))
    throw UsageError("untangle: step must be in (0, 1], got " + std::to_string(params.step));
  if (params.max_rounds < 0) throw UsageError("untangle: max_rounds must be >= 0, got " + std::to_string(params.max_rounds));
  if (params.snap_rounds < 0) throw UsageError("untangle: snap_rounds must be >= 0, got " + std::to_string(params.snap_rounds));
  if (params.retriangulate_rings < 0)
    throw UsageError("untangle: retriangulate_rings must be >= 0, got " + std::to_string(params.retriangulate_rings));
  if (!(params.reorient_patch_radius >= 0 && params.reorient_patch_radius <= 100))
    throw UsageError("untangle: reorient_patch_radius must be in [0, 100] (x delta; 0 = off), got " +
                     std::to_string(params.reorient_patch_radius));
  if (!(params.flat_shell_thickness >= 0 && params.flat_shell_thickness < 1))
    throw UsageError("untangle: flat_shell_thickness must be in [0, 1), got " + std::to_string(params.flat_shell_thickness));
}

UntangleResult untangle_self_intersections(Context& ctx, TriangleMesh& mesh, const std::vector<char>& fixed,
                                           const UntangleParams& params, const std::vector<char>& left_alone,
                                           const std::vector<Vec3>& on_surface) {
  validate(params);
  if (!on_surface.empty() && on_surface.size() != mesh.vertices.size())
    throw InternalError("untangle: on_surface has " + std::to_string(on_surface.size()) + " entries for " +
                        std::to_string(mesh.vertices.size()) + " vertices");
  if (!left_alone.empty() && left_alone.size() != mesh.faces.size())
    throw InternalError("untangle: left_alone has " + std::to_string(left_alone.size()) + " entries for " +
                        std::to_string(mesh.faces.size()) + " faces");
  UntangleResult res;
  const std::vector<Triangle> original_faces = left_alone.empty() ? std::vector<Triangle>{} : mesh.faces;
  const FacePairs all = self_intersections(ctx, mesh, std::numeric_limits<std::size_t>::max()).examples;
  const FacePairs initial = without(all, left_alone);
  res.pairs_before = all.size();
  res.pairs_after = res.pairs_after_smoothing = initial.size();
  if (!initial.empty()) {
    FacePairs left = initial;
    if (params.max_rounds > 0) smooth(ctx, mesh, fixed, params, initial, left_alone, res, left);
    res.pairs_after_smoothing = res.pairs_after;
    if (res.pairs_after > 0 && params.snap_rounds > 0 && !on_surface.empty())
      snap(ctx, mesh, fixed, on_surface, params, left_alone, res, left);
    res.pairs_after_snapping = res.pairs_after;
    if (res.pairs_after > 0 && params.retriangulate_rings > 0) {
      res.retriangulated = retriangulate_crossings(ctx, mesh, left, params.retriangulate_rings);
      if (res.retriangulated.regions > 0 && all.size() == initial.size())
        res.pairs_after = self_intersections(ctx, mesh, 0).pairs;
    }
  }
  if (params.remove_inverted_shells && (res.pairs_after > 0 || all.size() != initial.size())) {
    res.inverted_shells = remove_inverted_shells(mesh, self_intersections(ctx, mesh, std::numeric_limits<std::size_t>::max()).examples,
                                                 params.flat_shell_thickness);
    if (res.inverted_shells.shells > 0 && all.size() == initial.size()) res.pairs_after = self_intersections(ctx, mesh, 0).pairs;
  }
  if (all.size() != initial.size()) {
    // Every pair is counted again as it is now; the retriangulation renumbers faces, so the marked
    // ones are recognised by their vertices.
    const FacePairs now = self_intersections(ctx, mesh, std::numeric_limits<std::size_t>::max()).examples;
    res.pairs_after = now.size();
    std::vector<Triangle> marked;
    for (std::size_t f = 0; f < left_alone.size(); ++f)
      if (left_alone[f]) marked.push_back(sorted(original_faces[f]));
    std::sort(marked.begin(), marked.end());
    const auto is_marked = [&](int f) { return std::binary_search(marked.begin(), marked.end(), sorted(mesh.faces[std::size_t(f)])); };
    for (const auto& [a, b] : now) res.pairs_left_alone += is_marked(a) || is_marked(b);
  }
  return res;
}

namespace {

// The vertices of the faces in `pairs`, fixed ones only when widening, and then their 1-ring too.
std::vector<char> vertices_to_move(const TriangleMesh& mesh, const PointGraph& ring, const FacePairs& pairs,
                                   const std::vector<char>& fixed, bool widen) {
  std::vector<char> pick(mesh.vertices.size(), 0);
  for (const auto& [a, b] : pairs)
    for (int f : {a, b})
      for (int v : mesh.faces[std::size_t(f)])
        if (widen || fixed.empty() || !fixed[std::size_t(v)]) pick[std::size_t(v)] = 1;
  if (widen) {
    const std::vector<char> core = pick;
    for (std::size_t v = 0; v < core.size(); ++v)
      if (core[v])
        for (int u : ring.neighbors(v)) pick[std::size_t(u)] = 1;
  }
  return pick;
}

// Rounds of Jacobi smoothing of the intersecting faces' vertices; keeps the best positions.
void smooth(Context& ctx, TriangleMesh& mesh, const std::vector<char>& fixed, const UntangleParams& params,
            const FacePairs& initial, const std::vector<char>& left_alone, UntangleResult& res, FacePairs& best_pairs) {
  const PointGraph ring = graph_from_mesh(mesh);
  const std::size_t nv = mesh.vertices.size();
  const std::vector<Vec3> original = mesh.vertices;
  std::vector<Vec3> best = original;
  bool widen = false;  // after a round without progress: fixed vertices and the 1-ring move too
  std::size_t last = initial.size();
  FacePairs pairs = initial;
  std::vector<char> face_moved(mesh.faces.size(), 0);
  for (int round = 0; round < params.max_rounds && !pairs.empty(); ++round) {
    const std::vector<char> pick = vertices_to_move(mesh, ring, pairs, fixed, widen);
    std::vector<Vec3> next = mesh.vertices;  // Jacobi: the result does not depend on the order
    for (std::size_t v = 0; v < nv; ++v) {
      if (!pick[v] || ring.neighbors(v).empty()) continue;
      Vec3 mean = Vec3::Zero();
      for (int u : ring.neighbors(v)) mean += mesh.vertices[std::size_t(u)];
      mean /= double(ring.neighbors(v).size());
      next[v] += params.step * (mean - mesh.vertices[v]);
    }
    mesh.vertices = std::move(next);
    for (std::size_t f = 0; f < mesh.faces.size(); ++f)
      for (int v : mesh.faces[f]) face_moved[f] |= pick[std::size_t(v)];
    pairs = recheck(ctx, mesh, face_moved, initial, left_alone);
    res.rounds = round + 1;
    if (pairs.size() < res.pairs_after) res.pairs_after = pairs.size(), best = mesh.vertices, best_pairs = pairs;
    widen = pairs.size() >= last;
    last = pairs.size();
  }
  mesh.vertices = std::move(best);
  for (std::size_t v = 0; v < nv; ++v) res.vertices_moved += mesh.vertices[v] != original[v];
}

// Rounds that put the vertices of the faces still intersecting at their base-surface positions;
// as smooth(), fixed vertices and the 1-ring join after a round without progress. The positions
// with the fewest pairs, those on left-alone faces included, are kept: a snapped vertex can come
// to cross a fill that spans two sheets (thin_plate at 1%: 13,179 -> 16,775 pairs on it when only
// the others counted).
void snap(Context& ctx, TriangleMesh& mesh, const std::vector<char>& fixed, const std::vector<Vec3>& on_surface,
          const UntangleParams& params, const std::vector<char>& left_alone, UntangleResult& res, FacePairs& best_pairs) {
  const PointGraph ring = graph_from_mesh(mesh);
  const std::size_t nv = mesh.vertices.size();
  const std::vector<Vec3> start = mesh.vertices;
  std::vector<Vec3> best = start;
  const FacePairs initial = self_intersections(ctx, mesh, std::numeric_limits<std::size_t>::max()).examples;
  FacePairs pairs = initial;
  best_pairs = without(initial, left_alone);
  std::size_t best_total = initial.size(), best_count = best_pairs.size(), last = initial.size();
  bool widen = false;
  std::vector<char> face_moved(mesh.faces.size(), 0);
  for (int round = 0; round < params.snap_rounds; ++round) {
    const FacePairs own = without(pairs, left_alone);
    if (own.empty()) break;
    const std::vector<char> pick = vertices_to_move(mesh, ring, own, fixed, widen);
    for (std::size_t v = 0; v < nv; ++v)
      if (pick[v]) mesh.vertices[v] = on_surface[v];
    for (std::size_t f = 0; f < mesh.faces.size(); ++f)
      for (int v : mesh.faces[f]) face_moved[f] |= pick[std::size_t(v)];
    pairs = recheck(ctx, mesh, face_moved, initial, {});
    if (pairs.size() < best_total) {
      best_total = pairs.size();
      best_pairs = without(pairs, left_alone);
      best_count = best_pairs.size();
      best = mesh.vertices;
    }
    widen = pairs.size() >= last;
    last = pairs.size();
  }
  mesh.vertices = std::move(best);
  for (std::size_t v = 0; v < nv; ++v) res.vertices_snapped += mesh.vertices[v] != start[v];
  res.pairs_after = best_count;  // as the smoothing counts: without the left-alone pairs
}

}  // namespace

}  // namespace primrecon
