// SPDX-License-Identifier: GPL-3.0-or-later
#include "pipeline/projection.hpp"

#include "features/intersection.hpp"
#include "spatial/kdtree.hpp"

#include <algorithm>
#include <cmath>
#include <map>

namespace primrecon {

namespace {

// Moves the points of well-fitted patches onto their primitive, with the primitive's normal
// (oriented like the point's). A point the GA left unassigned, or one too far from its own
// primitive, goes to the nearest primitive among its neighbours' patches when it is close enough
// and takes that patch's label: left off their surface, such points put creases into flat faces
// (on box at 0.5% noise they were in 77% of the mesh's false sharp edges).
ProjectionCounts project_to_patches(Context& ctx, PointCloud& points, const SegmentationResult& seg, double delta,
                                    const ProjectionParams& p) {
  ProjectionCounts counts;
  if (p.max_rms_ratio <= 0 || seg.segment_rms.empty()) return counts;
  std::vector<double> rms = seg.segment_rms;
  std::nth_element(rms.begin(), rms.begin() + long(rms.size() / 2), rms.end());
  const double median = rms[rms.size() / 2];
  std::vector<int>& segment = points.labels.at("segment");
  std::vector<int>& type = points.labels.at("primitive_type");
  const std::vector<int>& is_feature = points.labels.at("is_feature");
  // A patch is trusted when it fits well; a point joins it when close enough to its primitive.
  auto trusted = [&](int s) { return s >= 0 && seg.segment_rms[std::size_t(s)] <= p.max_rms_ratio * median; };
  auto eligible = [&](int s, const Vec3& x, double& distance) {
    if (!trusted(s)) return false;
    distance = std::abs(signed_distance(seg.primitives[std::size_t(s)], x));
    return distance <= p.max_distance_rms * std::max(seg.segment_rms[std::size_t(s)], 1e-12);
  };
  const int k = std::max(0, p.neighbours);
  const KdTree tree(points.positions);
  const KnnTable knn = k > 0 ? tree.knn_self(ctx, std::min<int>(k + 1, int(points.size()))) : KnnTable{};
  // Decide from the labels as they were, so the result does not depend on the visiting order.
  const std::vector<int> before = segment;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (is_feature[i]) continue;
    const Vec3& x = points.positions[i];
    double best = 0;
    int target = eligible(before[i], x, best) ? before[i] : -1;
    if (target < 0 && k > 0) {
      // Among the neighbours' patches: the closest eligible primitive, else (a stray point amid
      // trusted patches: noise equation (3.1) left) the closest one within the snap distance.
      int snap = -1, on_trusted = 0, others = 0;
      double snap_distance = p.snap_distance * delta;
      const int* row = knn.row(i);
      for (int c = 0; c < knn.k; ++c) {
        const int j = row[c];
        if (j < 0 || std::size_t(j) == i || is_feature[std::size_t(j)]) continue;
        const int s = before[std::size_t(j)];
        ++others;
        if (!trusted(s)) continue;
        ++on_trusted;
        if (s == target || s == snap) continue;
        double d = 0;
        if (eligible(s, x, d)) {
          if (target < 0 || d < best) {
            target = s;
            best = d;
          }
        } else if (d <= snap_distance) {
          snap = s;
          snap_distance = d;
        }
      }
      if (target < 0 && snap >= 0 && on_trusted >= 3 * others / 4) target = snap;
    }
    if (target < 0) continue;
    const Primitive& prim = seg.primitives[std::size_t(target)];
    points.positions[i] = project(prim, x);
    Vec3 n = normal_at(prim, points.positions[i]);
    if (n.dot(points.normals[i]) < 0) n = -n;
    points.normals[i] = n;
    if (target != before[i]) {
      segment[i] = target;
      type[i] = int(prim.type);
      ++counts.relabelled;
    }
    ++counts.moved;
  }
  return counts;
}

// A point of patch A whose nearest feature point lies on A's edge with patch B belongs on the side
// of B where most of A's points near that edge are; one on the other side by more than the
// tolerance crossed the edge (tangential noise, which equation (3.1) does not move) and is moved
// onto the intersection curve, where the feature points' larger weights hide it in stage 5.
std::size_t clip_beyond_features(PointCloud& points, const SegmentationResult& seg, const FeatureResult& f,
                                 double delta, const ProjectionParams& p) {
  if (p.clip_tolerance < 0 || f.size() == 0) return 0;
  const std::vector<int>& segment = points.labels.at("segment");
  const std::vector<int>& is_feature = points.labels.at("is_feature");
  const KdTree tree(f.positions);
  const double reach = 3.0 * delta;
  struct Near {
    std::size_t point;
    int feature;
    double side;  // (x - f) . n_B, with n_B the other patch's normal at the feature point
  };
  std::vector<Near> near;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (is_feature[i] || segment[i] < 0) continue;
    double d2 = 0;
    const int j = tree.nearest(points.positions[i], &d2);
    if (j < 0 || d2 > reach * reach || f.segment_c[std::size_t(j)] >= 0) continue;
    const auto k = std::size_t(j);
    const bool on_a = f.segment_a[k] == segment[i], on_b = f.segment_b[k] == segment[i];
    if (!on_a && !on_b) continue;
    const Vec3& n_other = on_a ? f.normal_b[k] : f.normal_a[k];
    near.push_back({i, j, (points.positions[i] - f.positions[k]).dot(n_other)});
  }
  // Majority side per (patch, curve).
  std::map<std::pair<int, int>, double> vote;
  for (const Near& n : near) vote[{segment[n.point], f.curve[std::size_t(n.feature)]}] += n.side > 0 ? 1 : -1;
  std::size_t clipped = 0;
  for (const Near& n : near) {
    const double valid = vote[{segment[n.point], f.curve[std::size_t(n.feature)]}];
    if (valid == 0 || n.side * valid >= 0 || std::abs(n.side) <= p.clip_tolerance * delta) continue;
    const auto k = std::size_t(n.feature);
    const int a = f.segment_a[k], b = f.segment_b[k];
    const std::optional<Vec3> q = project_to_intersection(seg.primitives[std::size_t(a)], seg.primitives[std::size_t(b)],
                                                          points.positions[n.point]);
    if (!q || (*q - points.positions[n.point]).norm() > reach) continue;
    points.positions[n.point] = *q;
    ++clipped;
  }
  return clipped;
}

}  // namespace

ProjectionCounts project_onto_primitives(Context& ctx, PointCloud& points, const SegmentationResult& seg,
                                         const FeatureResult& features, double delta, const ProjectionParams& params) {
  ProjectionCounts counts = project_to_patches(ctx, points, seg, delta, params);
  if (params.max_rms_ratio > 0) counts.clipped = clip_beyond_features(points, seg, features, delta, params);
  return counts;
}

}  // namespace primrecon
