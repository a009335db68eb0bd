// SPDX-License-Identifier: GPL-3.0-or-later
#include "pipeline/segment_points.hpp"

#include "core/errors.hpp"
#include "core/memory.hpp"
#include "pipeline/pipeline.hpp"
#include "segmentation/graph.hpp"
#include "spatial/kdtree.hpp"
#include "spatial/spatial_order.hpp"

#include <chrono>
#include <ctime>

namespace primrecon {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
double cpu_seconds_since(std::clock_t c0) { return double(std::clock() - c0) / CLOCKS_PER_SEC; }

// out[index[k]] = v[k]: the inverse of gather for a permutation.
template <class T>
std::vector<T> scatter(std::vector<T> v, const std::vector<int>& index) {
  std::vector<T> out(v.size());
  for (std::size_t k = 0; k < v.size(); ++k) out[std::size_t(index[k])] = std::move(v[k]);
  return out;
}

}  // namespace

PipelineFrame pipeline_frame(Context& ctx, const PointCloud& raw) {
  PipelineFrame f;
  f.normalization = normalization_for(bounding_box(raw.positions));
  f.cloud.positions = raw.positions;
  f.cloud.normals = raw.normals;
  apply(f.normalization, f.cloud);
  f.order = morton_order(f.cloud.positions);
  f.cloud.positions = gather(f.cloud.positions, f.order);
  if (f.cloud.has_normals()) f.cloud.normals = gather(f.cloud.normals, f.order);
  f.spacing = average_spacing(ctx, f.cloud.positions);
  return f;
}

Stages12 run_stages_1_2(Context& ctx, const PointCloud& framed, const ConnectivityParams& stage1,
                        const DetectionParams& stage2) {
  Stages12 r;
  auto t0 = Clock::now();
  std::clock_t c0 = std::clock();
  r.stage1 = build_connectivity(ctx, framed, stage1);
  r.seconds_t1 = seconds_since(t0);
  r.cpu_t1 = cpu_seconds_since(c0);
  r.peak_mb_t1 = peak_resident_memory_mb();
  t0 = Clock::now();
  c0 = std::clock();
  r.graph = graph_from_mesh(r.stage1.graph);
  r.segmentation = detect_primitives(ctx, framed.positions, r.stage1.normals, r.graph, stage2);
  r.seconds_t2 = seconds_since(t0);
  r.cpu_t2 = cpu_seconds_since(c0);
  r.peak_mb_t2 = peak_resident_memory_mb();
  return r;
}

SegmentedPoints to_input_frame(const PipelineFrame& frame, const PointGraph& graph, SegmentationResult seg) {
  const Normalization& n = frame.normalization;
  SegmentedPoints out;
  for (std::size_t i = 0; i < graph.size(); ++i)
    for (int j : graph.neighbors(i))
      if (int(i) < j) {
        const int a = frame.order[i], b = frame.order[std::size_t(j)];
        out.edges.push_back({std::min(a, b), std::max(a, b)});
      }
  out.normals = scatter(std::move(seg.normals), frame.order);  // directions: the uniform scale does not change them
  out.segment = scatter(std::move(seg.segment), frame.order);
  for (const Primitive& p : seg.primitives) out.primitives.push_back(inverse_transform(p, n.center, n.scale));
  out.segment_size = std::move(seg.segment_size);
  out.wall_sheet = std::move(seg.wall_sheet);
  for (double r : seg.segment_rms) out.segment_rms.push_back(r / n.scale);
  out.spacing = frame.spacing / n.scale;
  out.diagnostics = std::move(seg.diagnostics);
  return out;
}

PointGraph to_frame_order(const PipelineFrame& frame, const PointGraph& input_graph) {
  if (input_graph.size() != frame.order.size())
    throw InputError("the point graph has " + std::to_string(input_graph.size()) + " vertices for " +
                     std::to_string(frame.order.size()) + " points");
  std::vector<int> rank(frame.order.size());
  for (std::size_t k = 0; k < frame.order.size(); ++k) rank[std::size_t(frame.order[k])] = int(k);
  std::vector<Edge> edges;
  edges.reserve(input_graph.edge_count());
  for (std::size_t i = 0; i < input_graph.size(); ++i)
    for (int j : input_graph.neighbors(i))
      if (int(i) < j) edges.push_back({rank[i], rank[std::size_t(j)]});
  return graph_from_edges(frame.order.size(), edges);
}

SegmentedPoints segment_framed(Context& ctx, const PipelineFrame& frame, const std::vector<Vec3>& normals,
                               const PointGraph& graph, const DetectionParams& stage2) {
  const auto t0 = Clock::now();
  SegmentationResult seg = detect_primitives(ctx, frame.cloud.positions, normals, graph, stage2);
  SegmentedPoints out = to_input_frame(frame, graph, std::move(seg));
  out.seconds_t2 = seconds_since(t0);
  return out;
}

SegmentedPoints segment_on_graph(Context& ctx, const PointCloud& raw, const std::vector<Vec3>& normals,
                                 const PointGraph& graph, const DetectionParams& stage2) {
  if (normals.size() != raw.size())
    throw InputError("primitive detection needs one normal per point (" + std::to_string(normals.size()) +
                     " normals for " + std::to_string(raw.size()) + " points)");
  const PipelineFrame frame = pipeline_frame(ctx, raw);
  return segment_framed(ctx, frame, gather(normals, frame.order), to_frame_order(frame, graph), stage2);
}

SegmentedPoints segment_points(Context& ctx, const PointCloud& raw, const ConnectivityParams& stage1,
                               const DetectionParams& stage2) {
  if (raw.size() < 10)
    throw InputError("stages 1-2 need at least 10 points, got " + std::to_string(raw.size()));
  for (const Vec3& p : raw.positions)
    if (!p.allFinite()) throw InputError("the point cloud has NaN or infinite coordinates");
  const PipelineFrame frame = pipeline_frame(ctx, raw);
  Stages12 s = run_stages_1_2(ctx, frame.cloud, stage1, stage2);
  SegmentedPoints out = to_input_frame(frame, s.graph, std::move(s.segmentation));
  out.hidden_points = s.stage1.hidden_points.size();
  out.base_surface = std::move(s.stage1.base_surface);
  invert(frame.normalization, out.base_surface);
  out.seconds_t1 = s.seconds_t1;
  out.seconds_t2 = s.seconds_t2;
  return out;
}

}  // namespace primrecon
