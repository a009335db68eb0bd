// CGAL's Point_set_processing_3 normals, for comparison in bench_normals (CGAL headers live
// only here: they compile slowly).
// SPDX-License-Identifier: GPL-3.0-or-later
#include "bench_normals_cgal.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/mst_orient_normals.h>
#include <CGAL/pca_estimate_normals.h>
#include <CGAL/property_map.h>

#include <tuple>

namespace primrecon::bench {

namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Item = std::tuple<K::Point_3, K::Vector_3, std::size_t>;
const CGAL::Nth_of_tuple_property_map<0, Item> point_map;
const CGAL::Nth_of_tuple_property_map<1, Item> normal_map;
}  // namespace

std::vector<Vec3> cgal_normals(const std::vector<Vec3>& points, const std::vector<Vec3>* unoriented, int k,
                               std::size_t* not_oriented) {
  std::vector<Item> items;
  items.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Vec3 n = unoriented ? (*unoriented)[i] : Vec3::Zero();
    items.emplace_back(K::Point_3(points[i].x(), points[i].y(), points[i].z()), K::Vector_3(n.x(), n.y(), n.z()), i);
  }
  const auto params = CGAL::parameters::point_map(point_map).normal_map(normal_map);
  if (!unoriented) CGAL::pca_estimate_normals<CGAL::Sequential_tag>(items, unsigned(k), params);
  // mst_orient_normals reorders the range: oriented points first.
  const auto first_unoriented = CGAL::mst_orient_normals(items, unsigned(k), params);
  if (not_oriented) *not_oriented = std::size_t(items.end() - first_unoriented);
  std::vector<Vec3> out(points.size());
  for (const Item& it : items) {
    const K::Vector_3& n = std::get<1>(it);
    out[std::get<2>(it)] = Vec3(n.x(), n.y(), n.z()).normalized();
  }
  return out;
}

}  // namespace primrecon::bench
