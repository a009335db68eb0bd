// SPDX-License-Identifier: GPL-3.0-or-later
#include "pipeline/projection.hpp"

#include "core/errors.hpp"
#include "core/parallel.hpp"
#include "core/statistics.hpp"
#include "features/intersection.hpp"
#include "spatial/kdtree.hpp"

#include <algorithm>
#include <cmath>
#include <map>

namespace primrecon {

double base_move_threshold(const ProjectionParams& p, double noise_scale, double delta) {
  if (p.base_max_offset <= 0) return 0.0;
  return std::max(p.base_max_offset * noise_scale, p.base_min_offset * delta);
}

void validate(const ProjectionParams& p) {
  auto check = [](const char* name, double v) {
    if (!(std::isfinite(v) && v >= 0))
      throw UsageError(std::string("projection: ") + name + " must be a finite number >= 0, got " + std::to_string(v));
  };
  check("max_rms_ratio", p.max_rms_ratio);
  check("max_distance_rms", p.max_distance_rms);
  check("snap_distance", p.snap_distance);
  check("base_max_offset", p.base_max_offset);
  check("base_min_offset", p.base_min_offset);
  check("base_feature_margin", p.base_feature_margin);
  check("base_feature_max_offset", p.base_feature_max_offset);
  check("base_feature_radius", p.base_feature_radius);
  check("base_feature_min_offset", p.base_feature_min_offset);
  check("base_turn_radius", p.base_turn_radius);
  check("base_crease_radius", p.base_crease_radius);
  check("base_normal_radius", p.base_normal_radius);
  check("freeform_smooth_radius", p.freeform_smooth_radius);
  check("freeform_smooth_max_shift", p.freeform_smooth_max_shift);
  if (p.base_feature_spacing_k < 0)
    throw UsageError("projection: base_feature_spacing_k must be >= 0, got " + std::to_string(p.base_feature_spacing_k));
  if (p.freeform_smooth_passes < 0)
    throw UsageError("projection: freeform_smooth_passes must be >= 0, got " + std::to_string(p.freeform_smooth_passes));
  auto check_angle = [](const char* name, double v) {
    if (!(std::isfinite(v) && v >= 0 && v <= 180))
      throw UsageError(std::string("projection: ") + name + " must be an angle in [0, 180] degrees, got " + std::to_string(v));
  };
  check_angle("freeform_smooth_max_angle", p.freeform_smooth_max_angle);
  check_angle("base_trust_max_angle", p.base_trust_max_angle);
  check_angle("base_max_turn", p.base_max_turn);
  if (p.base_trust_primitives < 0 || p.base_trust_primitives > 2)
    throw UsageError("projection: base_trust_primitives must be 0, 1 or 2, got " + std::to_string(p.base_trust_primitives));
  if (p.neighbours < 0) throw UsageError("projection: neighbours must be >= 0, got " + std::to_string(p.neighbours));
  if (!std::isfinite(p.clip_tolerance)) throw UsageError("projection: clip_tolerance must be finite");
}

std::vector<int> primitive_types(const std::vector<int>& segment, const std::vector<Primitive>& primitives) {
  std::vector<int> type;
  type.reserve(segment.size());
  for (int s : segment) type.push_back(s >= 0 && std::size_t(s) < primitives.size() ? int(primitives[std::size_t(s)].type) : -1);
  return type;
}

namespace {

// Moves the points of well-fitted patches onto their primitive, with the primitive's normal
// (oriented like the point's), and gives each point the label of the primitive it went to:
//  1. each point picks the closest eligible primitive among its own and its neighbours' patches
//     (this redraws the border between tangent patches, cylinder into sphere, that the GA could
//     only place within the noise); a stray point amid trusted patches that is too far from all
//     of them for that snaps onto the closest within the snap distance;
//  2. a majority vote among the neighbours removes the speckle the residual noise leaves in a
//     tangent border (primitives within π/6 of each other), where either primitive is within the noise (isolated points projected onto
//     the other primitive fold tiny triangles into creases);
//  3. the projection.
// Points left off their surface put creases into flat faces: on box at 0.5% noise the GA's
// unassigned points were in 77% of the mesh's false sharp edges.
ProjectionCounts project_to_patches(Context& ctx, PointCloud& points, const SegmentationResult& seg,
                                    const std::vector<double>& scale, double delta, const ProjectionParams& p,
                                    std::span<const double> bias, std::vector<char>* on_primitive) {
  ProjectionCounts counts;
  if (p.max_rms_ratio <= 0 || scale.empty()) return counts;
  const double typical = median(scale);
  std::vector<int>& segment = points.labels.at("segment");
  std::vector<int>& type = points.labels.at("primitive_type");
  const std::vector<int>& is_feature = points.labels.at("is_feature");
  const std::size_t n = points.size();
  // A patch is trusted when it fits well; a point may join it when close enough to its primitive.
  auto trusted = [&](int s) { return s >= 0 && scale[std::size_t(s)] <= p.max_rms_ratio * typical; };
  auto distance = [&](int s, std::size_t i) {
    return std::abs(signed_distance(seg.primitives[std::size_t(s)], points.positions[i]));
  };
  auto eligible = [&](int s, std::size_t i) {
    return trusted(s) && distance(s, i) <= p.max_distance_rms * std::max(scale[std::size_t(s)], 1e-12);
  };
  const int k = std::min<int>(std::max(0, p.neighbours), int(n) - 1);
  const KnnTable knn = k > 0 ? KdTree(points.positions).knn_self(ctx, k + 1) : KnnTable{};
  auto neighbours = [&](std::size_t i, auto&& visit) {
    if (k <= 0) return;
    const int* row = knn.row(i);
    for (int c = 0; c < knn.k; ++c)
      if (row[c] >= 0 && std::size_t(row[c]) != i && !is_feature[std::size_t(row[c])]) visit(std::size_t(row[c]));
  };

  // 1. The closest eligible primitive (every decision reads the GA's labels: order-independent).
  std::vector<int> target(n, -1);
  const auto biased = [&](std::size_t i) { return !bias.empty() && bias[i] != 0; };
  parallel_for(ctx, n, [&](std::size_t i) {
    if (is_feature[i]) return;
    if (biased(i)) {
      const int s = segment[i];
      if (trusted(s) && std::abs(signed_distance(seg.primitives[std::size_t(s)], points.positions[i]) - bias[i]) <=
                            p.max_distance_rms * std::max(scale[std::size_t(s)], 1e-12))
        target[i] = s;
      return;
    }
    int best = eligible(segment[i], i) ? segment[i] : -1;
    double best_d = best >= 0 ? distance(best, i) : 0;
    int snap = -1, on_trusted = 0, others = 0;
    double snap_d = p.snap_distance * delta;
    neighbours(i, [&](std::size_t j) {
      const int s = segment[j];
      ++others;
      if (!trusted(s)) return;
      ++on_trusted;
      if (s == best || s == snap) return;
      const double d = distance(s, i);
      if (eligible(s, i)) {
        if (best < 0 || d < best_d) {
          best = s;
          best_d = d;
        }
      } else if (d <= snap_d) {
        snap = s;
        snap_d = d;
      }
    });
    if (best < 0 && snap >= 0 && 4 * on_trusted >= 3 * others) best = snap;
    target[i] = best;
  });

  // 2. Majority vote, two Jacobi passes: a point follows a strict majority of its neighbours when
  // that primitive is eligible for it too.
  const double tangent_cos = std::cos(M_PI / 6);  // the smallest sharp-feature angle, π/6
  for (int pass = 0; pass < 2 && k > 0; ++pass) {
    std::vector<int> voted = target;
    parallel_for(ctx, n, [&](std::size_t i) {
      if (target[i] < 0 || biased(i)) return;
      std::vector<std::pair<int, int>> tally;  // (primitive, votes), a handful of entries
      neighbours(i, [&](std::size_t j) {
        if (target[j] < 0) return;
        auto it = std::find_if(tally.begin(), tally.end(), [&](const auto& e) { return e.first == target[j]; });
        if (it == tally.end()) tally.emplace_back(target[j], 1);
        else ++it->second;
      });
      int mine = 0, top = -1, top_votes = 0;
      for (const auto& [s, votes] : tally) {
        if (s == target[i]) mine = votes;
        if (votes > top_votes || (votes == top_votes && s < top)) {
          top = s;
          top_votes = votes;
        }
      }
      if (top < 0 || top == target[i] || top_votes <= mine || !eligible(top, i)) return;
      // Only across tangent borders: at a sharp edge the distances decide clearly.
      const Vec3& x = points.positions[i];
      const Vec3 a = normal_at(seg.primitives[std::size_t(target[i])], x);
      if (std::abs(a.dot(normal_at(seg.primitives[std::size_t(top)], x))) >= tangent_cos) voted[i] = top;
    });
    target.swap(voted);
  }

  // 3. Projection.
  for (std::size_t i = 0; i < n; ++i) {
    if (target[i] < 0) continue;
    const Primitive& prim = seg.primitives[std::size_t(target[i])];
    points.positions[i] = project(prim, points.positions[i]);
    Vec3 normal = normal_at(prim, points.positions[i]);
    if (biased(i)) {
      // Stage 4's normal stays: where the primitive is off the points, its normal is off by the
      // slope of the difference (freeform, fandisk's planes over curved faces).
      points.positions[i] += bias[i] * normal;
      ++counts.shifted;
    } else {
      if (normal.dot(points.normals[i]) < 0) normal = -normal;
      points.normals[i] = normal;
    }
    if (target[i] != segment[i]) {
      segment[i] = target[i];
      type[i] = int(prim.type);
      ++counts.relabelled;
    }
    ++counts.moved;
    if (on_primitive) (*on_primitive)[i] = biased(i) ? 2 : 1;
  }
  return counts;
}

// A point of patch A whose nearest feature point lies on A's edge with patch B belongs on the side
// of B where most of A's points near that edge are; one on the other side by more than the
// tolerance crossed the edge (tangential noise, which equation (3.1) does not move) and is moved
// onto the intersection curve, where the feature points' larger weights hide it in stage 5.
std::size_t clip_beyond_features(PointCloud& points, const SegmentationResult& seg, const FeatureResult& f,
                                 double delta, const ProjectionParams& p, std::vector<char>* on_primitive) {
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
    if (on_primitive) (*on_primitive)[n.point] = 1;
    ++clipped;
  }
  return clipped;
}

}  // namespace

std::vector<double> robust_patch_scale(const std::vector<Vec3>& positions, const SegmentationResult& seg) {
  std::vector<double> scale = seg.segment_rms;
  std::vector<std::vector<double>> residual(scale.size());
  for (std::size_t i = 0; i < positions.size() && i < seg.segment.size(); ++i)
    if (const int s = seg.segment[i]; s >= 0 && std::size_t(s) < residual.size() && std::size_t(s) < seg.primitives.size())
      residual[std::size_t(s)].push_back(std::abs(signed_distance(seg.primitives[std::size_t(s)], positions[i])));
  for (std::size_t s = 0; s < scale.size(); ++s) {
    std::vector<double>& r = residual[s];
    if (r.size() < 10) continue;  // too few for a median to mean more than the RMS
    scale[s] = std::min(scale[s], 1.4826 * median(std::move(r)));
  }
  return scale;
}

ProjectionCounts project_onto_primitives(Context& ctx, PointCloud& points, const SegmentationResult& seg,
                                         const std::vector<double>& patch_scale, const FeatureResult& features,
                                         double delta, const ProjectionParams& params,
                                         std::span<const double> bias, std::vector<char>* on_primitive) {
  if (!bias.empty() && bias.size() != points.size()) throw InputError("projection: need one bias per point");
  if (on_primitive) on_primitive->assign(points.size(), 0);
  ProjectionCounts counts = project_to_patches(ctx, points, seg, patch_scale, delta, params, bias, on_primitive);
  if (params.max_rms_ratio > 0)
    counts.clipped = clip_beyond_features(points, seg, features, delta, params, on_primitive);
  return counts;
}

}  // namespace primrecon
