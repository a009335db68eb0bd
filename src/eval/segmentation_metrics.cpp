// SPDX-License-Identifier: GPL-3.0-or-later
#include "eval/segmentation_metrics.hpp"

#include "core/errors.hpp"
#include "core/parallel.hpp"
#include "eval/hungarian.hpp"
#include "spatial/kdtree.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace primrecon {

namespace {

const std::vector<int>& label(const PointCloud& c, const char* name, const char* which) {
  const auto it = c.labels.find(name);
  if (it == c.labels.end())
    throw InputError(fmt::format("{}: no per-point label \"{}\" (needed for segmentation metrics)", which, name));
  if (it->second.size() != c.size())
    throw InputError(fmt::format("{}: label \"{}\" has {} values for {} points", which, name, it->second.size(), c.size()));
  return it->second;
}

double degrees(double radians) { return radians * 180.0 / std::numbers::pi; }

double axis_angle_deg(const Vec3& a, const Vec3& b) {
  return degrees(std::acos(std::clamp(std::abs(a.normalized().dot(b.normalized())), 0.0, 1.0)));
}

double point_line_distance(const Vec3& x, const Vec3& origin, const Vec3& axis) {
  const Vec3 d = x - origin;
  return (d - d.dot(axis) * axis).norm();
}

// `centroid` is the mean of the GT patch's points: the place where offsets and axis lines are compared.
PrimitiveError parameter_error(const Primitive& g, const Primitive& p, const Vec3& centroid) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  PrimitiveError e;
  e.type = g.type;
  e.axis_angle_deg = e.radius_rel = e.angle_error_deg = nan;
  switch (g.type) {
    case PrimitiveType::plane:
      e.axis_angle_deg = axis_angle_deg(g.axis, p.axis);
      e.center_distance = std::abs(signed_distance(p, project(g, centroid)));
      break;
    case PrimitiveType::sphere:
      e.radius_rel = std::abs(p.radius - g.radius) / g.radius;
      e.center_distance = (p.origin - g.origin).norm();
      break;
    case PrimitiveType::cylinder: {
      e.axis_angle_deg = axis_angle_deg(g.axis, p.axis);
      e.radius_rel = std::abs(p.radius - g.radius) / g.radius;
      const Vec3 on_axis = g.origin + (centroid - g.origin).dot(g.axis) * g.axis;
      e.center_distance = point_line_distance(on_axis, p.origin, p.axis.normalized());
      break;
    }
    case PrimitiveType::cone:
      e.axis_angle_deg = axis_angle_deg(g.axis, p.axis);
      e.angle_error_deg = degrees(std::abs(p.angle - g.angle));
      e.center_distance = (p.origin - g.origin).norm();
      break;
  }
  return e;
}

template <class K>
std::vector<K> sorted_keys(const std::map<K, std::size_t>& m) {
  std::vector<K> k;
  for (const auto& [key, v] : m) k.push_back(key);
  return k;
}

}  // namespace

SegmentationMetrics segmentation_metrics(Context& ctx, const SegmentationInput& in, const SegmentationParams& params) {
  if (!in.output || !in.gt) throw UsageError("segmentation metrics: output and ground-truth clouds are required");
  if (!(params.coverage_eps > 0.0)) throw UsageError("segmentation metrics: coverage_eps must be > 0");
  const PointCloud& out = *in.output;
  const PointCloud& gt = *in.gt;
  if (out.empty()) throw InputError("segmentation metrics: the output point cloud is empty");
  if (gt.empty()) throw InputError("segmentation metrics: the ground-truth point cloud is empty");
  const std::vector<int>& segment = label(out, "segment", "output point cloud");
  const std::vector<int>& gt_patch = label(gt, "patch", "ground-truth points");
  const bool gt_has_type = gt.labels.count("surface_type") > 0;
  const std::vector<int> no_type(gt.size(), -1);
  const std::vector<int>& gt_type = gt_has_type ? label(gt, "surface_type", "ground-truth points") : no_type;

  SegmentationMetrics m;
  const std::size_t n = out.size();
  std::vector<int> patch(n), type(n);
  const auto source = out.labels.find("source_index");
  // -1 marks points the method created (stage 3's feature points): they have no input point, and
  // their GT patch on an edge is ambiguous, so they are left out like outliers.
  const bool has_source = source != out.labels.end() && source->second.size() == n &&
                          std::all_of(source->second.begin(), source->second.end(),
                                      [&](int j) { return j >= -1 && j < int(gt.size()); }) &&
                          std::any_of(source->second.begin(), source->second.end(), [](int j) { return j >= 0; });
  if (n == gt.size()) {
    patch = gt_patch;
    type = gt_type;
  } else if (has_source) {
    // Subset copies written by synth name their points.ply index: an exact transfer.
    for (std::size_t i = 0; i < n; ++i) {
      const int j = source->second[i];
      if (j < 0) {
        patch[i] = type[i] = -1;
        ++m.created_points;
        continue;
      }
      patch[i] = gt_patch[std::size_t(j)];
      type[i] = gt_type[std::size_t(j)];
    }
  } else {
    m.labels_transferred = true;
    const KdTree tree(gt.positions);
    parallel_for(ctx, n, [&](std::size_t i) {
      const auto j = std::size_t(tree.nearest(out.positions[i]));
      patch[i] = gt_patch[j];
      type[i] = gt_type[j];
    });
  }

  // Predicted type per segment: from the primitives, else the majority "primitive_type".
  std::map<int, int> segment_type;
  if (in.predicted_primitives) {
    for (const auto& [id, p] : *in.predicted_primitives) segment_type[id] = int(p.type);
  } else if (out.labels.count("primitive_type")) {
    const std::vector<int>& pt = label(out, "primitive_type", "output point cloud");
    std::map<int, std::map<int, std::size_t>> votes;
    for (std::size_t i = 0; i < n; ++i)
      if (segment[i] >= 0 && pt[i] >= 0) ++votes[segment[i]][pt[i]];
    for (const auto& [s, v] : votes)
      segment_type[s] = std::max_element(v.begin(), v.end(), [](const auto& a, const auto& b) {
                          return a.second < b.second;  // first maximum: the smallest type wins ties
                        })->first;
  }

  std::map<int, std::size_t> gt_size, pred_size;
  for (std::size_t i = 0; i < n; ++i) {
    if (patch[i] < 0) continue;  // outliers have no true patch
    ++m.points;
    ++gt_size[patch[i]];
    if (segment[i] >= 0) ++pred_size[segment[i]];
    else ++m.unassigned;
  }
  if (m.points == 0) throw InputError("segmentation metrics: no output point has a ground-truth patch");
  const std::vector<int> gt_ids = sorted_keys(gt_size), pred_ids = sorted_keys(pred_size);
  std::map<int, std::size_t> gt_index, pred_index;
  for (std::size_t k = 0; k < gt_ids.size(); ++k) gt_index[gt_ids[k]] = k;
  for (std::size_t k = 0; k < pred_ids.size(); ++k) pred_index[pred_ids[k]] = k;
  m.gt_segments = gt_ids.size();
  m.predicted_segments = pred_ids.size();

  std::vector<std::vector<double>> iou(gt_ids.size(), std::vector<double>(pred_ids.size(), 0.0));
  for (std::size_t i = 0; i < n; ++i)
    if (patch[i] >= 0 && segment[i] >= 0) iou[gt_index[patch[i]]][pred_index[segment[i]]] += 1.0;
  for (std::size_t g = 0; g < gt_ids.size(); ++g)
    for (std::size_t p = 0; p < pred_ids.size(); ++p) {
      const double inter = iou[g][p];
      iou[g][p] = inter / (double(gt_size[gt_ids[g]]) + double(pred_size[pred_ids[p]]) - inter);
    }
  const std::vector<int> assigned = max_weight_assignment(iou);
  double sum = 0.0;
  std::vector<int> match_of(gt_ids.size(), -1);  // predicted id per GT index
  for (std::size_t g = 0; g < gt_ids.size(); ++g) {
    SegmentMatch s;
    s.gt = gt_ids[g];
    s.gt_points = gt_size[gt_ids[g]];
    if (assigned[g] >= 0 && iou[g][std::size_t(assigned[g])] > 0.0) {
      s.predicted = pred_ids[std::size_t(assigned[g])];
      s.iou = iou[g][std::size_t(assigned[g])];
    }
    match_of[g] = s.predicted;
    sum += s.iou;
    m.matches.push_back(s);
  }
  m.miou = sum / double(gt_ids.size());

  m.has_types = gt_has_type && !segment_type.empty();
  if (m.has_types) {
    std::size_t correct = 0, analytic = 0, analytic_correct = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (patch[i] < 0) continue;
      const int pred = match_of[gt_index[patch[i]]];
      const auto it = pred >= 0 ? segment_type.find(pred) : segment_type.end();
      const bool ok = it != segment_type.end() && it->second == type[i];
      correct += ok;
      if (type[i] >= 0 && type[i] <= 3) {
        ++analytic;
        analytic_correct += ok;
      }
    }
    m.type_accuracy = double(correct) / double(m.points);
    m.type_accuracy_analytic = analytic ? double(analytic_correct) / double(analytic) : 0.0;
  }

  m.has_primitives = in.predicted_primitives != nullptr && !in.predicted_primitives->empty();
  if (!m.has_primitives) return m;
  const std::map<int, Primitive>& pred = *in.predicted_primitives;

  if (in.gt_primitives) {
    std::map<int, Vec3> centroid;
    std::map<int, std::size_t> count;
    for (std::size_t i = 0; i < gt.size(); ++i) {
      auto [it, inserted] = centroid.emplace(gt_patch[i], Vec3::Zero());
      it->second += gt.positions[i];
      ++count[gt_patch[i]];
    }
    for (auto& [id, c] : centroid) c /= double(count[id]);
    for (const SegmentMatch& s : m.matches) {
      const auto g = in.gt_primitives->find(s.gt);
      const auto p = pred.find(s.predicted);
      if (s.predicted < 0 || g == in.gt_primitives->end() || p == pred.end()) continue;
      if (g->second.type != p->second.type) {
        ++m.type_mismatches;
        continue;
      }
      PrimitiveError e = parameter_error(g->second, p->second, centroid[s.gt]);
      e.gt = s.gt;
      e.predicted = s.predicted;
      m.parameter_errors.push_back(e);
      PrimitiveErrorSummary& sum_t = m.parameter_summary[e.type];
      ++sum_t.pairs;
      sum_t.axis_angle_deg += e.axis_angle_deg;
      sum_t.radius_rel += e.radius_rel;
      sum_t.angle_error_deg += e.angle_error_deg;
      sum_t.center_distance += e.center_distance;
    }
    for (auto& [t, s] : m.parameter_summary) {
      const double k = double(s.pairs);
      s.axis_angle_deg /= k;
      s.radius_rel /= k;
      s.angle_error_deg /= k;
      s.center_distance /= k;
    }
  }

  double residual = 0.0;
  std::size_t with_primitive = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const auto it = segment[i] >= 0 ? pred.find(segment[i]) : pred.end();
    if (it == pred.end()) continue;
    residual += std::abs(signed_distance(it->second, out.positions[i]));
    ++with_primitive;
  }
  m.residual = with_primitive ? residual / double(with_primitive) : std::numeric_limits<double>::quiet_NaN();

  const double eps = params.coverage_eps * bounding_box(gt.positions).longest_side();
  std::vector<char> covered(gt.size(), 0);
  parallel_for(ctx, gt.size(), [&](std::size_t i) {
    if (gt_patch[i] < 0) return;
    for (const auto& [id, p] : pred)
      if (std::abs(signed_distance(p, gt.positions[i])) < eps) {
        covered[i] = 1;
        return;
      }
  });
  std::size_t on_surface = 0, hit = 0;
  for (std::size_t i = 0; i < gt.size(); ++i)
    if (gt_patch[i] >= 0) {
      ++on_surface;
      hit += std::size_t(covered[i]);
    }
  m.coverage = on_surface ? double(hit) / double(on_surface) : 0.0;
  return m;
}

}  // namespace primrecon
