// SPDX-License-Identifier: GPL-3.0-or-later
#include "bench_denoise_cgal.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/bilateral_smooth_point_set.h>
#include <CGAL/edge_aware_upsample_point_set.h>
#include <CGAL/jet_smooth_point_set.h>
#include <CGAL/property_map.h>
#include <CGAL/vcm_estimate_edges.h>
#include <CGAL/vcm_estimate_normals.h>

#include <iterator>
#include <utility>

namespace primrecon::bench {

namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using Vector = K::Vector_3;
using PN = std::pair<Point, Vector>;
#ifdef CGAL_LINKED_WITH_TBB
using Tag = CGAL::Parallel_tag;
#else
using Tag = CGAL::Sequential_tag;
#endif

Point to_p(const Vec3& v) { return Point(v.x(), v.y(), v.z()); }
Vector to_v(const Vec3& v) { return Vector(v.x(), v.y(), v.z()); }
Vec3 from(const Point& p) { return Vec3(p.x(), p.y(), p.z()); }

std::vector<PN> pairs(const std::vector<Vec3>& p, const std::vector<Vec3>& n) {
  std::vector<PN> out;
  for (std::size_t i = 0; i < p.size(); ++i) out.emplace_back(to_p(p[i]), to_v(n[i]));
  return out;
}
}  // namespace

std::vector<Vec3> cgal_jet_smooth(const std::vector<Vec3>& points, int k) {
  std::vector<Point> pts;
  for (const Vec3& p : points) pts.push_back(to_p(p));
  CGAL::jet_smooth_point_set<CGAL::Sequential_tag>(pts, unsigned(k));
  std::vector<Vec3> out;
  for (const Point& p : pts) out.push_back(from(p));
  return out;
}

std::vector<Vec3> cgal_bilateral_smooth(const std::vector<Vec3>& points, const std::vector<Vec3>& normals, int k,
                                        double sharpness_deg, int iterations) {
  std::vector<PN> pn = pairs(points, normals);
  const auto np = CGAL::parameters::point_map(CGAL::First_of_pair_property_map<PN>())
                      .normal_map(CGAL::Second_of_pair_property_map<PN>())
                      .sharpness_angle(sharpness_deg);
  for (int i = 0; i < iterations; ++i) CGAL::bilateral_smooth_point_set<CGAL::Sequential_tag>(pn, unsigned(k), np);
  std::vector<Vec3> out;
  for (const PN& p : pn) out.push_back(from(p.first));
  return out;
}

std::vector<Vec3> cgal_vcm_feature_points(const std::vector<Vec3>& points, double offset_radius,
                                          double convolution_radius, double threshold) {
  std::vector<Point> pts;
  for (const Vec3& p : points) pts.push_back(to_p(p));
  std::vector<std::array<double, 6>> cov;
  CGAL::compute_vcm(pts, cov, offset_radius, convolution_radius, CGAL::parameters::geom_traits(K()));
  std::vector<Vec3> out;
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (CGAL::vcm_is_on_feature_edge(cov[i], threshold)) out.push_back(points[i]);
  return out;
}

std::vector<Vec3> cgal_ear_upsample(const std::vector<Vec3>& points, const std::vector<Vec3>& normals,
                                    double sharpness_deg, double edge_sensitivity, double neighbor_radius,
                                    std::size_t total, std::vector<Vec3>* normals_out) {
  const std::vector<PN> pn = pairs(points, normals);
  std::vector<PN> added;
  CGAL::edge_aware_upsample_point_set<Tag>(
      pn, std::back_inserter(added),
      CGAL::parameters::point_map(CGAL::First_of_pair_property_map<PN>())
          .normal_map(CGAL::Second_of_pair_property_map<PN>())
          .sharpness_angle(sharpness_deg)
          .edge_sensitivity(edge_sensitivity)
          .neighbor_radius(neighbor_radius)
          .number_of_output_points(total));
  std::vector<Vec3> out = points;
  for (const PN& p : added) out.push_back(from(p.first));
  if (normals_out) {
    *normals_out = normals;
    for (const PN& p : added) normals_out->push_back(Vec3(p.second.x(), p.second.y(), p.second.z()).normalized());
  }
  return out;
}

}  // namespace primrecon::bench
