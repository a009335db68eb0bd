// SPDX-License-Identifier: GPL-3.0-or-later
#include "eval/mesh_validity.hpp"

#include "core/errors.hpp"
#include "core/parallel.hpp"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <iterator>
#include <map>

#include <unordered_map>

namespace primrecon {

namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using Tri = K::Triangle_3;
using Iterator = std::vector<Tri>::const_iterator;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, CGAL::AABB_triangle_primitive<K, Iterator>>>;

// Canonical vertex id per vertex: the first vertex with exactly the same coordinates.
std::vector<int> weld_exact(const std::vector<Vec3>& v) {
  std::map<std::array<double, 3>, int> first;
  std::vector<int> id(v.size());
  for (std::size_t i = 0; i < v.size(); ++i)
    id[i] = first.emplace(std::array<double, 3>{v[i].x(), v[i].y(), v[i].z()}, int(i)).first->second;
  return id;
}

// Whether a and b meet anywhere beyond the corners they share (exact).
bool intersect_beyond_shared(const std::array<int, 3>& fa, const std::array<int, 3>& fb, const Tri& a, const Tri& b) {
  int shared = 0, ia[3], ib[3];  // ia[k]/ib[k]: positions of the k-th shared vertex in a/b
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (fa[i] == fb[j]) {
        ia[shared] = i;
        ib[shared] = j;
        ++shared;
      }
  if (shared == 0) return CGAL::do_intersect(a, b);
  if (shared == 3) return false;  // the same triangle twice: a duplicate face, counted elsewhere
  if (shared == 2) {
    // Two triangles on one edge overlap only if coplanar with the opposite corners on the same side.
    const Point& p = a[ia[0]];
    const Point& q = a[ia[1]];
    const Point& r = a[3 - ia[0] - ia[1]];
    const Point& s = b[3 - ib[0] - ib[1]];
    return CGAL::coplanar(p, q, r, s) && CGAL::coplanar_orientation(p, q, r, s) == CGAL::POSITIVE;
  }
  // One shared corner. If the other two corners of one triangle lie strictly on one side of the
  // other's plane, only the corner is common; these two orientation tests settle most such pairs
  // (untangle's rechecks on freeform, 0.5 %: 36 -> 23 ms).
  const auto one_side = [](const Tri& t, const Point& p, const Point& q) {
    const CGAL::Orientation o = CGAL::orientation(t[0], t[1], t[2], p);
    return o != CGAL::COPLANAR && o == CGAL::orientation(t[0], t[1], t[2], q);
  };
  if (one_side(a, b[(ib[0] + 1) % 3], b[(ib[0] + 2) % 3]) || one_side(b, a[(ia[0] + 1) % 3], a[(ia[0] + 2) % 3]))
    return false;
  // Otherwise any further contact reaches the opposite edge of one of the two.
  const K::Segment_3 opp_a(a[(ia[0] + 1) % 3], a[(ia[0] + 2) % 3]);
  const K::Segment_3 opp_b(b[(ib[0] + 1) % 3], b[(ib[0] + 2) % 3]);
  return CGAL::do_intersect(opp_a, b) || CGAL::do_intersect(opp_b, a);
}

}  // namespace

SelfIntersections self_intersections(Context& ctx, const TriangleMesh& mesh, std::size_t max_examples,
                                     const std::vector<char>& active_faces) {
  const int nv = int(mesh.vertices.size());
  if (!active_faces.empty() && active_faces.size() != mesh.faces.size())
    throw InternalError("self-intersections: one active flag per face expected");
  const std::vector<int> weld = weld_exact(mesh.vertices);
  std::vector<Tri> tris;
  std::vector<std::array<int, 3>> corners;  // welded ids
  std::vector<int> face_of;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Triangle& t = mesh.faces[f];
    for (int v : t)
      if (v < 0 || v >= nv) throw InputError("self-intersections: a face index is out of range");
    const std::array<int, 3> w{weld[t[0]], weld[t[1]], weld[t[2]]};
    if (w[0] == w[1] || w[1] == w[2] || w[0] == w[2]) continue;
    auto p = [&](int k) { const Vec3& x = mesh.vertices[t[k]]; return Point(x.x(), x.y(), x.z()); };
    Tri tri(p(0), p(1), p(2));
    if (tri.is_degenerate()) continue;
    tris.push_back(tri);
    corners.push_back(w);
    face_of.push_back(int(f));
  }
  const auto active = [&](std::size_t t) { return active_faces.empty() || active_faces[std::size_t(face_of[t])]; };
  SelfIntersections out;
  if (tris.empty()) return out;
  Tree tree(tris.begin(), tris.end());
  tree.build();

  // Per-triangle lists, merged in order afterwards: deterministic for any thread count.
  std::vector<std::vector<int>> hits(tris.size());
  parallel_for(ctx, tris.size(), [&](std::size_t i) {
    if (!active(i)) return;
    // Candidates by bounding box: a triangle-triangle query would first run the exact test on every
    // neighbour sharing a corner (always true), and then intersect_beyond_shared again.
    std::vector<Tree::Primitive_id> ids;
    tree.all_intersected_primitives(tris[i].bbox(), std::back_inserter(ids));
    for (const auto& id : ids) {
      const auto j = std::size_t(id - tris.cbegin());
      if (j == i || (j < i && active(j))) continue;  // each pair once, from its first active face
      if (intersect_beyond_shared(corners[i], corners[j], tris[i], tris[j])) hits[i].push_back(int(j));
    }
    std::sort(hits[i].begin(), hits[i].end());
  }, 64);
  for (std::size_t i = 0; i < hits.size(); ++i) {
    out.pairs += hits[i].size();
    for (int j : hits[i])
      if (out.examples.size() < max_examples)
        out.examples.emplace_back(std::minmax(face_of[i], face_of[std::size_t(j)]));
  }
  std::sort(out.examples.begin(), out.examples.end());
  return out;
}

bool added_faces_meet_others(Context& ctx, const std::vector<Vec3>& vertices, const std::vector<Triangle>& faces,
                             const std::function<bool(std::size_t)>& candidate, const Eigen::AlignedBox3d& box,
                             const std::vector<Triangle>& added) {
  TriangleMesh local;
  std::unordered_map<int, int> index;
  auto local_face = [&](const Triangle& t) {
    Triangle u;
    for (int k = 0; k < 3; ++k) {
      auto [it, fresh] = index.emplace(t[k], int(local.vertices.size()));
      if (fresh) local.vertices.push_back(vertices[std::size_t(t[k])]);
      u[k] = it->second;
    }
    local.faces.push_back(u);
  };
  for (std::size_t f = 0; f < faces.size(); ++f) {
    if (!candidate(f)) continue;
    Eigen::AlignedBox3d fb;
    for (int x : faces[f]) fb.extend(vertices[std::size_t(x)]);
    if (fb.intersects(box)) local_face(faces[f]);
  }
  std::vector<char> active(local.faces.size(), 0);
  for (const Triangle& t : added) local_face(t);
  active.resize(local.faces.size(), 1);
  return self_intersections(ctx, local, 0, active).pairs > 0;
}

std::size_t count_zero_area_faces(const TriangleMesh& mesh) {
  std::size_t n = 0;
  for (const Triangle& t : mesh.faces) {
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
    auto p = [&](int k) { const Vec3& x = mesh.vertices[t[k]]; return Point(x.x(), x.y(), x.z()); };
    if (CGAL::collinear(p(0), p(1), p(2))) ++n;
  }
  return n;
}

}  // namespace primrecon
