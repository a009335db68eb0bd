// SPDX-License-Identifier: GPL-3.0-or-later
#include "bench_segmentation_cgal.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Random.h>
#include <CGAL/Shape_detection/Efficient_RANSAC.h>
#include <CGAL/Shape_detection/Region_growing/Region_growing.h>
#include <CGAL/Shape_detection/Region_growing/Region_growing_on_point_set.h>
#include <CGAL/property_map.h>

#include <chrono>
#include <cmath>
#include <numbers>
#include <tuple>

namespace primrecon::bench {

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Vector = Kernel::Vector_3;
using Pwn = std::pair<Point, Vector>;
using Pwns = std::vector<Pwn>;
using PointMap = CGAL::First_of_pair_property_map<Pwn>;
using NormalMap = CGAL::Second_of_pair_property_map<Pwn>;

Pwns to_cgal(const std::vector<Vec3>& p, const std::vector<Vec3>& n) {
  Pwns out(p.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    out[i] = {Point(p[i].x(), p[i].y(), p[i].z()), Vector(n[i].x(), n[i].y(), n[i].z())};
  return out;
}

Vec3 v3(const Vector& v) { return Vec3(v.x(), v.y(), v.z()); }
Vec3 p3(const Point& p) { return Vec3(p.x(), p.y(), p.z()); }

double since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// Least-squares plane of a region (CGAL's region growing returns only indices).
Primitive plane_of(const std::vector<Vec3>& p, const std::vector<std::size_t>& idx) {
  Vec3 c = Vec3::Zero();
  for (std::size_t i : idx) c += p[i];
  c /= double(idx.size());
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (std::size_t i : idx) C += (p[i] - c) * (p[i] - c).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
  Primitive pr;
  pr.type = PrimitiveType::plane;
  pr.origin = c;
  pr.axis = es.eigenvectors().col(0).normalized();
  return pr;
}

}  // namespace

BaselineResult cgal_efficient_ransac(const std::vector<Vec3>& points, const std::vector<Vec3>& normals,
                                     const BaselineSettings& s) {
  // Efficient RANSAC reorders its input range (Efficient_RANSAC.h: "The data in the input is
  // reordered"), so indices_of_assigned_points() index the shuffled range: each point carries its
  // input index.
  using Pwni = std::tuple<Point, Vector, std::size_t>;
  using Pwnis = std::vector<Pwni>;
  using Traits = CGAL::Shape_detection::Efficient_RANSAC_traits<Kernel, Pwnis, CGAL::Nth_of_tuple_property_map<0, Pwni>,
                                                                CGAL::Nth_of_tuple_property_map<1, Pwni>>;
  using Ransac = CGAL::Shape_detection::Efficient_RANSAC<Traits>;
  const auto t0 = std::chrono::steady_clock::now();
  Pwnis pts(points.size());
  for (std::size_t i = 0; i < points.size(); ++i)
    pts[i] = {Point(points[i].x(), points[i].y(), points[i].z()), Vector(normals[i].x(), normals[i].y(), normals[i].z()), i};
  CGAL::get_default_random() = CGAL::Random(unsigned(s.seed));
  Ransac ransac;
  ransac.set_input(pts);
  ransac.add_shape_factory<CGAL::Shape_detection::Plane<Traits>>();
  ransac.add_shape_factory<CGAL::Shape_detection::Sphere<Traits>>();
  ransac.add_shape_factory<CGAL::Shape_detection::Cylinder<Traits>>();
  ransac.add_shape_factory<CGAL::Shape_detection::Cone<Traits>>();
  Ransac::Parameters par;
  par.probability = 0.01;
  par.min_points = std::size_t(s.min_points);
  par.epsilon = s.epsilon;
  par.cluster_epsilon = s.cluster_epsilon;
  par.normal_threshold = std::cos(s.normal_degrees * std::numbers::pi / 180);
  ransac.detect(par);
  BaselineResult r;
  r.segment.assign(points.size(), -1);
  for (const auto& shape : ransac.shapes()) {
    Primitive pr;
    if (auto* pl = dynamic_cast<CGAL::Shape_detection::Plane<Traits>*>(shape.get())) {
      pr.type = PrimitiveType::plane;
      const Kernel::Plane_3 plane = *pl;
      pr.axis = v3(plane.orthogonal_vector()).normalized();
      pr.origin = p3(plane.point());
    } else if (auto* sp = dynamic_cast<CGAL::Shape_detection::Sphere<Traits>*>(shape.get())) {
      pr.type = PrimitiveType::sphere;
      pr.origin = p3(sp->center());
      pr.radius = sp->radius();
    } else if (auto* cy = dynamic_cast<CGAL::Shape_detection::Cylinder<Traits>*>(shape.get())) {
      pr.type = PrimitiveType::cylinder;
      pr.origin = p3(cy->axis().point());
      pr.axis = v3(cy->axis().to_vector()).normalized();
      pr.radius = cy->radius();
    } else if (auto* co = dynamic_cast<CGAL::Shape_detection::Cone<Traits>*>(shape.get())) {
      pr.type = PrimitiveType::cone;
      pr.origin = p3(co->apex());
      pr.axis = v3(co->axis()).normalized();
      pr.angle = co->angle();
    } else {
      continue;
    }
    const int id = int(r.primitives.size());
    r.primitives.push_back(pr);
    for (std::size_t i : shape->indices_of_assigned_points()) r.segment[std::get<2>(pts[i])] = id;
  }
  r.seconds = since(t0);
  return r;
}

BaselineResult cgal_region_growing_planes(const std::vector<Vec3>& points, const std::vector<Vec3>& normals,
                                          const BaselineSettings& s) {
  namespace SD = CGAL::Shape_detection;
  using Query = SD::Point_set::K_neighbor_query<Kernel, Pwns, PointMap>;
  using Region = SD::Point_set::Least_squares_plane_fit_region<Kernel, Pwns, PointMap, NormalMap>;
  using Sorting = SD::Point_set::Least_squares_plane_fit_sorting<Kernel, Pwns, Query, PointMap>;
  using Growing = SD::Region_growing<Pwns, Query, Region, typename Sorting::Seed_map>;
  const auto t0 = std::chrono::steady_clock::now();
  Pwns pts = to_cgal(points, normals);
  Query query(pts, std::size_t(s.k));
  Region region(pts, s.epsilon, s.normal_degrees, std::size_t(s.min_points));
  Sorting sorting(pts, query);
  sorting.sort();
  Growing growing(pts, query, region, sorting.seed_map());
  std::vector<std::vector<std::size_t>> regions;
  growing.detect(std::back_inserter(regions));
  BaselineResult r;
  r.segment.assign(points.size(), -1);
  for (const auto& reg : regions) {
    const int id = int(r.primitives.size());
    r.primitives.push_back(plane_of(points, reg));
    for (std::size_t i : reg) r.segment[i] = id;
  }
  r.seconds = since(t0);
  return r;
}

}  // namespace primrecon::bench
