// SPDX-License-Identifier: GPL-3.0-or-later
#include "pipeline/base_check.hpp"

#include "core/parallel.hpp"
#include "eval/surface_distance.hpp"
#include "spatial/kdtree.hpp"
#include "core/errors.hpp"

#include <cassert>
#include <cmath>

namespace primrecon {

namespace {

// Per face of `base`, its unit normal (zero for a degenerate face).
std::vector<Vec3> face_normals(const TriangleMesh& base) {
  std::vector<Vec3> normals;
  normals.reserve(base.faces.size());
  for (const Triangle& t : base.faces) {
    const Vec3 n = (base.vertices[std::size_t(t[1])] - base.vertices[std::size_t(t[0])])
                       .cross(base.vertices[std::size_t(t[2])] - base.vertices[std::size_t(t[0])]);
    const double len = n.norm();
    normals.push_back(len > 0 ? Vec3(n / len) : Vec3::Zero());
  }
  return normals;
}

}  // namespace

BaseSurfaceCheckCounts move_onto_base_surface(Context& ctx, PointCloud& points, const TriangleMesh& base,
                                              const std::vector<Vec3>& feature_points, const BaseSurfaceMove& m,
                                              const std::vector<char>& on_primitive) {
  BaseSurfaceCheckCounts counts;
  if (m.max_offset <= 0 || base.faces.empty() || points.size() == 0) return counts;
  if (m.trust_primitives > 0 && on_primitive.size() != points.size())
    throw InternalError("move_onto_base_surface: need one projection flag per point");
  const std::vector<int>& is_feature = points.labels.at("is_feature");
  const std::size_t n = points.size();
  const KdTree features(feature_points);
  std::vector<char> checked(n, 0);
  parallel_for(ctx, n, [&](std::size_t i) {
    if (is_feature[i]) return;
    double d2 = 0;
    if (!feature_points.empty() && features.nearest(points.positions[i], &d2) >= 0 &&
        d2 <= m.feature_margin * m.feature_margin)
      return;
    checked[i] = 1;
  });
  std::vector<std::size_t> query_index;
  std::vector<Vec3> queries;
  for (std::size_t i = 0; i < n; ++i)
    if (checked[i]) query_index.push_back(i), queries.push_back(points.positions[i]);
  counts.checked = queries.size();
  if (queries.empty()) return counts;
  const SurfaceDistance surface(base);
  const std::vector<ClosestPoint> closest = surface.closest_all(ctx, queries);
  const std::vector<Vec3> normal = face_normals(base);
  // The turn test looks at the faces whose centroids lie near the foot point.
  std::vector<Vec3> centroids;
  if (m.max_turn_deg > 0 || (m.trust_primitives > 0 && m.normal_radius > 0)) {
    centroids.reserve(base.faces.size());
    for (const Triangle& t : base.faces)
      centroids.push_back((base.vertices[std::size_t(t[0])] + base.vertices[std::size_t(t[1])] +
                           base.vertices[std::size_t(t[2])]) / 3.0);
  }
  const KdTree faces(centroids);
  std::vector<double> area;
  if (!centroids.empty())
    for (const Triangle& t : base.faces)
      area.push_back(0.5 * (base.vertices[std::size_t(t[1])] - base.vertices[std::size_t(t[0])])
                               .cross(base.vertices[std::size_t(t[2])] - base.vertices[std::size_t(t[0])])
                               .norm());
  const double min_cos = std::cos(m.max_turn_deg * M_PI / 180.0);
  const double trust_cos = std::cos(m.trust_max_angle * M_PI / 180.0);
  std::vector<char> unexplained(queries.size(), 0);
  const std::vector<int>* segment = m.crease_radius > 0 ? &points.labels.at("segment") : nullptr;
  const double crease_cos = std::cos(m.crease_min_angle * M_PI / 180.0);
  const KdTree cloud(m.crease_radius > 0 ? points.positions : std::vector<Vec3>{});
  // 0 = stays, 1 = moves, 2 = spared (primitive), 3 = spared (base turns), 4 = spared (patch crease)
  std::vector<char> verdict(queries.size(), 0);
  parallel_for(ctx, queries.size(), [&](std::size_t q) {
    if (closest[q].distance <= m.max_offset || closest[q].face < 0) return;
    const std::size_t i = query_index[q];
    if (m.trust_primitives > 0 && on_primitive[i] == kOnWallSheet) {
      verdict[q] = 2;  // the base surface was made from the stage-1 normals the wall's fit overruled
      return;
    }
    if (m.trust_primitives > 0 && on_primitive[i] > 0 && on_primitive[i] <= m.trust_primitives) {
      // It still moves when the base surface faces another way at its foot: the point was projected
      // onto its primitive beyond the primitive's face (thin_plate's rims, a 4σ-wide face no patch
      // covers, whose points lie within 3 RMS of the sheets' planes). Where the base surface only
      // wobbles about the primitive (it follows the noise at Poisson's resolution) it stays.
      // Marching cubes' facets tilt by tens of degrees: the base normal there is the area-weighted
      // mean of the faces round the foot point.
      Vec3 foot_normal = normal[std::size_t(closest[q].face)];
      if (m.normal_radius > 0) {
        thread_local std::vector<int> near;
        faces.radius_unsorted(closest[q].point, m.normal_radius, near);
        Vec3 sum = Vec3::Zero();
        for (int f : near) sum += area[std::size_t(f)] * normal[std::size_t(f)];
        if (sum.squaredNorm() > 0) foot_normal = sum.normalized();
      }
      if (points.normals[i].dot(foot_normal) >= trust_cos) {
        verdict[q] = 2;
        return;
      }
      unexplained[q] = 1;
    }
    if (m.crease_radius > 0) {
      // A crease between two patches, found by stage 3 or not: the base surface rounds it.
      thread_local std::vector<int> near;
      cloud.radius_unsorted(points.positions[i], m.crease_radius, near);
      for (int j : near) {
        const auto k = std::size_t(j);
        const int s = (*segment)[k];
        if (s < 0 || s == (*segment)[i] || (!on_primitive.empty() && on_primitive[k] != 1 && on_primitive[k] != kOnWallSheet)) continue;
        if (std::abs(points.normals[k].dot(points.normals[i])) < crease_cos) {
          verdict[q] = 4;
          return;
        }
      }
    }
    if (m.max_turn_deg > 0) {
      const Vec3& foot_normal = normal[std::size_t(closest[q].face)];
      thread_local std::vector<int> near;
      faces.radius_unsorted(closest[q].point, m.turn_radius, near);
      for (int f : near)
        if (normal[std::size_t(f)].dot(foot_normal) < min_cos) {
          verdict[q] = 3;
          return;
        }
    }
    verdict[q] = 1;
  });
  for (std::size_t q = 0; q < queries.size(); ++q) {
    if (verdict[q] == 2) ++counts.spared_primitive;
    if (verdict[q] == 3) ++counts.spared_rounded;
    if (verdict[q] == 4) ++counts.spared_crease;
    if (verdict[q] != 1) continue;
    counts.unexplained += unexplained[q];
    const std::size_t i = query_index[q];
    points.positions[i] = closest[q].point;
    // The Poisson surface is oriented outward; a degenerate face leaves the point's normal as it was.
    if (const Vec3& f = normal[std::size_t(closest[q].face)]; f.squaredNorm() > 0) points.normals[i] = f;
    ++counts.moved;
  }
  return counts;
}

std::size_t drop_features_off_base_surface(Context& ctx, FeatureResult& f, const TriangleMesh& base,
                                           const std::vector<double>& max_offset, double radius) {
  const std::size_t m = f.size();
  assert(max_offset.size() == m);
  if (base.faces.empty() || m == 0) return 0;
  const SurfaceDistance surface(base);
  const std::vector<ClosestPoint> closest = surface.closest_all(ctx, f.positions);
  const KdTree tree(f.positions);
  std::vector<char> keep(m, 1);
  parallel_for(ctx, m, [&](std::size_t i) {
    thread_local std::vector<int> idx;
    tree.radius(f.positions[i], radius, idx);
    double sum = closest[i].distance;
    std::size_t count = 1;
    for (int j : idx)
      if (std::size_t(j) != i) sum += closest[std::size_t(j)].distance, ++count;
    if (max_offset[i] > 0 && sum / double(count) > max_offset[i]) keep[i] = 0;
  });
  return keep_features(f, keep);
}

void mark_wall_sheets(const std::vector<int>& segment, const std::vector<char>& wall_sheet, std::vector<char>& on_primitive) {
  if (wall_sheet.empty()) return;
  for (std::size_t i = 0; i < on_primitive.size() && i < segment.size(); ++i) {
    const int l = segment[i];
    if (on_primitive[i] == 1 && l >= 0 && std::size_t(l) < wall_sheet.size() && wall_sheet[std::size_t(l)] == 2)
      on_primitive[i] = kOnWallSheet;
  }
}

}  // namespace primrecon
