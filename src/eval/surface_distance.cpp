// SPDX-License-Identifier: GPL-3.0-or-later
#include "eval/surface_distance.hpp"

#include "core/errors.hpp"
#include "core/parallel.hpp"

#include <CGAL/AABB_segment_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <fmt/format.h>

namespace primrecon {

namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;

Point to_cgal(const Vec3& p) { return Point(p.x(), p.y(), p.z()); }
Vec3 from_cgal(const Point& p) { return Vec3(p.x(), p.y(), p.z()); }

// One AABB tree over a vector of CGAL objects; the primitive id is an iterator into it.
template <class Object, template <class, class> class Primitive>
struct Tree {
  using Iterator = typename std::vector<Object>::const_iterator;
  using Prim = Primitive<K, Iterator>;
  using Traits = CGAL::AABB_traits<K, Prim>;
  std::vector<Object> objects;
  std::vector<int> ids;  // input index of each object (degenerate ones are left out)
  CGAL::AABB_tree<Traits> tree;

  void build() {
    tree.insert(objects.begin(), objects.end());
    tree.build();
    // Built now so that concurrent queries only read.
    tree.accelerate_distance_queries();
  }
  ClosestPoint closest(const Vec3& q) const {
    const Point p = to_cgal(q);
    const auto [point, id] = tree.closest_point_and_primitive(p);
    ClosestPoint c;
    c.point = from_cgal(point);
    c.distance = (c.point - q).norm();
    c.face = ids[std::size_t(id - objects.begin())];
    return c;
  }
};

template <class T>
std::vector<ClosestPoint> closest_all_of(Context& ctx, const T& tree, const std::vector<Vec3>& queries) {
  std::vector<ClosestPoint> out(queries.size());
  parallel_for(ctx, queries.size(), [&](std::size_t i) { out[i] = tree.closest(queries[i]); }, 512);
  return out;
}

template <class KK, class T>
using TrianglePrim = CGAL::AABB_triangle_primitive<KK, T>;
template <class KK, class T>
using SegmentPrim = CGAL::AABB_segment_primitive<KK, T>;
}  // namespace

struct SurfaceDistance::Impl : Tree<K::Triangle_3, TrianglePrim> {};
struct SegmentDistance::Impl : Tree<K::Segment_3, SegmentPrim> {};

SurfaceDistance::SurfaceDistance(const TriangleMesh& mesh) : impl_(std::make_unique<Impl>()) {
  if (mesh.faces.empty()) throw InputError("surface distance: the mesh has no faces");
  const int n = int(mesh.vertices.size());
  for (const Vec3& v : mesh.vertices)
    if (!v.allFinite()) throw InputError("surface distance: a mesh vertex has NaN or infinite coordinates");
  impl_->objects.reserve(mesh.faces.size());
  for (std::size_t i = 0; i < mesh.faces.size(); ++i) {
    const Triangle& f = mesh.faces[i];
    for (int v : f)
      if (v < 0 || v >= n) throw InputError(fmt::format("surface distance: face index {} out of range [0, {})", v, n));
    K::Triangle_3 t(to_cgal(mesh.vertices[f[0]]), to_cgal(mesh.vertices[f[1]]), to_cgal(mesh.vertices[f[2]]));
    // A zero-area triangle has no supporting plane (CGAL's projection would divide by zero); its
    // points lie on its neighbours' edges in any sensible mesh.
    if (t.is_degenerate()) continue;
    impl_->objects.push_back(t);
    impl_->ids.push_back(int(i));
  }
  if (impl_->objects.empty()) throw InputError("surface distance: every face of the mesh has zero area");
  impl_->build();
}
SurfaceDistance::~SurfaceDistance() = default;
SurfaceDistance::SurfaceDistance(SurfaceDistance&&) noexcept = default;
SurfaceDistance& SurfaceDistance::operator=(SurfaceDistance&&) noexcept = default;

ClosestPoint SurfaceDistance::closest(const Vec3& q) const { return impl_->closest(q); }
std::vector<ClosestPoint> SurfaceDistance::closest_all(Context& ctx, const std::vector<Vec3>& queries) const {
  return closest_all_of(ctx, *impl_, queries);
}

SegmentDistance::SegmentDistance(const CurveNetwork& curves) : impl_(std::make_unique<Impl>()) {
  if (curves.edges.empty()) throw InputError("segment distance: the curve network has no edges");
  const int n = int(curves.vertices.size());
  for (std::size_t i = 0; i < curves.edges.size(); ++i) {
    const Edge& e = curves.edges[i];
    for (int v : e)
      if (v < 0 || v >= n) throw InputError(fmt::format("segment distance: edge index {} out of range [0, {})", v, n));
    if (!curves.vertices[e[0]].allFinite() || !curves.vertices[e[1]].allFinite())
      throw InputError("segment distance: a curve vertex has NaN or infinite coordinates");
    K::Segment_3 s(to_cgal(curves.vertices[e[0]]), to_cgal(curves.vertices[e[1]]));
    if (s.is_degenerate()) continue;
    impl_->objects.push_back(s);
    impl_->ids.push_back(int(i));
  }
  if (impl_->objects.empty()) throw InputError("segment distance: every edge of the curve network has zero length");
  impl_->build();
}
SegmentDistance::~SegmentDistance() = default;
SegmentDistance::SegmentDistance(SegmentDistance&&) noexcept = default;
SegmentDistance& SegmentDistance::operator=(SegmentDistance&&) noexcept = default;

ClosestPoint SegmentDistance::closest(const Vec3& q) const { return impl_->closest(q); }
std::vector<ClosestPoint> SegmentDistance::closest_all(Context& ctx, const std::vector<Vec3>& queries) const {
  return closest_all_of(ctx, *impl_, queries);
}

}  // namespace primrecon
