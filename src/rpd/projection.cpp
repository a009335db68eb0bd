// SPDX-License-Identifier: GPL-3.0-or-later
#include "rpd/projection.hpp"

#include "core/parallel.hpp"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <cmath>

namespace primrecon::rpd_detail {
namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Tri = K::Triangle_3;
using Primitive = CGAL::AABB_triangle_primitive<K, std::vector<Tri>::const_iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;

K::Point_3 point(const Vec3& p) { return {p.x(), p.y(), p.z()}; }
}  // namespace

std::vector<Vec3> closest_points(Context& ctx, const TriangleMesh& surface, const std::vector<Vec3>& queries,
                                 std::vector<double>& distance) {
  std::vector<Tri> tris;
  tris.reserve(surface.faces.size());
  for (const Triangle& f : surface.faces) {
    tris.emplace_back(point(surface.vertices[std::size_t(f[0])]), point(surface.vertices[std::size_t(f[1])]),
                      point(surface.vertices[std::size_t(f[2])]));
  }
  Tree tree(tris.begin(), tris.end());
  // Build everything before the parallel queries: the lazy construction is not meant for them.
  tree.build();
  tree.accelerate_distance_queries();

  std::vector<Vec3> out(queries.size());
  distance.assign(queries.size(), 0.0);
  ProgressScope progress(ctx, "rpd: projecting seeds", queries.size());
  parallel_for(ctx, queries.size(), [&](std::size_t i) {
    const K::Point_3 q = point(queries[i]);
    const K::Point_3 c = tree.closest_point(q);
    out[i] = Vec3(c.x(), c.y(), c.z());
    distance[i] = (out[i] - queries[i]).norm();
    progress.advance();
  }, 1024);
  return out;
}

}  // namespace primrecon::rpd_detail
