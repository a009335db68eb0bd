// SPDX-License-Identifier: GPL-3.0-or-later
#include "eval/mesh_metrics.hpp"

#include "core/errors.hpp"
#include "core/parallel.hpp"
#include "eval/sampling.hpp"
#include "eval/surface_distance.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace primrecon {

namespace {

void check_indices(const TriangleMesh& m, const char* which) {
  const int n = int(m.vertices.size());
  for (const Triangle& f : m.faces)
    for (int v : f)
      if (v < 0 || v >= n)
        throw InputError(fmt::format("{} mesh: face refers to vertex {} but there are {} vertices", which, v, n));
  for (const Vec3& p : m.vertices)
    if (!p.allFinite()) throw InputError(fmt::format("{} mesh: a vertex has NaN or infinite coordinates", which));
}

double mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / double(v.size());
}
double mean_sq(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x * x;
  return v.empty() ? 0.0 : s / double(v.size());
}
double max_of(const std::vector<double>& v) { return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()); }

std::vector<double> distances(const std::vector<ClosestPoint>& c) {
  std::vector<double> d(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) d[i] = c[i].distance;
  return d;
}

Vec3 face_normal(const TriangleMesh& m, int f) {
  const Triangle& t = m.faces[std::size_t(f)];
  const Vec3 c = (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]);
  const double n = c.norm();
  return n > 0.0 ? Vec3(c / n) : Vec3::Zero();
}

// One direction: samples of one mesh against the other's surface.
struct Direction {
  std::vector<double> distance;
  double nc = 0.0;
};
Direction measure(Context& ctx, const SurfaceSamples& from, const TriangleMesh& to_mesh, const SurfaceDistance& to) {
  const std::vector<ClosestPoint> c = to.closest_all(ctx, from.positions);
  Direction d;
  d.distance.resize(c.size());
  double nc = 0.0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    d.distance[i] = c[i].distance;
    nc += std::abs(from.normals[i].dot(face_normal(to_mesh, c[i].face)));
  }
  d.nc = c.empty() ? 0.0 : nc / double(c.size());
  return d;
}

}  // namespace

FScore f_score(double tau, const std::vector<double>& output_to_gt, const std::vector<double>& gt_to_output) {
  FScore s;
  s.tau = tau;
  auto within = [tau](const std::vector<double>& d) {
    if (d.empty()) return 0.0;
    return double(std::count_if(d.begin(), d.end(), [tau](double x) { return x < tau; })) / double(d.size());
  };
  s.precision = within(output_to_gt);
  s.recall = within(gt_to_output);
  s.f1 = s.precision + s.recall > 0.0 ? 2.0 * s.precision * s.recall / (s.precision + s.recall) : 0.0;
  return s;
}

MeshMetrics compare_meshes(Context& ctx, const TriangleMesh& output, const TriangleMesh& gt,
                           const MeshMetricsParams& params) {
  if (params.samples < 1) throw UsageError(fmt::format("mesh metrics: samples must be >= 1 (got {})", params.samples));
  if (params.edge_samples < 1)
    throw UsageError(fmt::format("mesh metrics: edge_samples must be >= 1 (got {})", params.edge_samples));
  if (!(params.tau > 0.0) || !(params.tau_small > 0.0) || !(params.edge_tau > 0.0))
    throw UsageError("mesh metrics: the F1 thresholds must be > 0");
  if (!(params.sharp_angle > 0.0 && params.sharp_angle < 180.0))
    throw UsageError(fmt::format("mesh metrics: sharp_angle must be in (0, 180) degrees (got {})", params.sharp_angle));
  if (output.faces.empty()) throw InputError("output mesh: no faces to compare");
  if (gt.faces.empty()) throw InputError("ground-truth mesh: no faces to compare");
  check_indices(output, "output");
  check_indices(gt, "ground-truth");

  const double unit = bounding_box(gt.vertices).longest_side();
  const auto n = std::size_t(params.samples);
  ctx.report("eval: mesh samples", 0.0);
  const SurfaceSamples so = sample_surface(ctx, output, n, 1);
  const SurfaceSamples sg = sample_surface(ctx, gt, n, 2);
  ctx.report("eval: mesh distances", 0.2);
  const SurfaceDistance dist_gt(gt), dist_out(output);
  const Direction og = measure(ctx, so, gt, dist_gt);
  ctx.report("eval: mesh distances", 0.5);
  const Direction go = measure(ctx, sg, output, dist_out);
  ctx.report("eval: mesh edges", 0.8);

  MeshMetrics m;
  m.samples = n;
  m.cd_out_to_gt = mean(og.distance);
  m.cd_gt_to_out = mean(go.distance);
  m.cd_l1 = 0.5 * (m.cd_out_to_gt + m.cd_gt_to_out);
  m.cd_l2 = mean_sq(og.distance) + mean_sq(go.distance);
  m.hausdorff_out_to_gt = max_of(og.distance);
  m.hausdorff_gt_to_out = max_of(go.distance);
  m.hausdorff = std::max(m.hausdorff_out_to_gt, m.hausdorff_gt_to_out);
  m.f1_small = f_score(params.tau_small * unit, og.distance, go.distance);
  m.f1 = f_score(params.tau * unit, og.distance, go.distance);
  m.nc_out_to_gt = og.nc;
  m.nc_gt_to_out = go.nc;
  m.nc = 0.5 * (og.nc + go.nc);

  const auto ne = std::size_t(params.edge_samples);
  const CurveNetwork sharp_out = sharp_edges(output, params.sharp_angle), sharp_gt = sharp_edges(gt, params.sharp_angle);
  const std::vector<Vec3> eo = sample_curves(ctx, sharp_out, ne, 3);
  const std::vector<Vec3> eg = sample_curves(ctx, sharp_gt, ne, 4);
  m.edge_samples_out = eo.size();
  m.edge_samples_gt = eg.size();
  const double edge_tau = params.edge_tau * unit;
  if (eo.empty() && eg.empty()) {
    m.ecd = 0.0;
    m.ef1 = {edge_tau, 1.0, 1.0, 1.0};
  } else if (eo.empty() || eg.empty()) {
    m.ecd = std::numeric_limits<double>::infinity();
    m.ef1 = {edge_tau, 0.0, 0.0, 0.0};
  } else {
    // Samples against the other mesh's sharp polylines, exactly: sample-to-sample distances
    // would add the sampling gap (about length / edge_samples) to every distance.
    const std::vector<double> d_og = distances(SegmentDistance(sharp_gt).closest_all(ctx, eo));
    const std::vector<double> d_go = distances(SegmentDistance(sharp_out).closest_all(ctx, eg));
    m.ecd = 0.5 * (mean(d_og) + mean(d_go));
    m.ef1 = f_score(edge_tau, d_og, d_go);
  }
  ctx.report("eval: mesh edges", 1.0);
  return m;
}

}  // namespace primrecon
