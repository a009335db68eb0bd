// SPDX-License-Identifier: GPL-3.0-or-later
#include "pipeline/segment_points.hpp"

#include "core/errors.hpp"
#include "core/normalize.hpp"
#include "pipeline/pipeline.hpp"
#include "segmentation/graph.hpp"
#include "spatial/kdtree.hpp"

#include <chrono>

namespace primrecon {

SegmentedPoints segment_points(Context& ctx, const PointCloud& raw, const ConnectivityParams& stage1,
                               const DetectionParams& stage2) {
  if (raw.size() < 10)
    throw InputError("stages 1-2 need at least 10 points, got " + std::to_string(raw.size()));
  for (const Vec3& p : raw.positions)
    if (!p.allFinite()) throw InputError("the point cloud has NaN or infinite coordinates");
  using Clock = std::chrono::steady_clock;
  const auto since = [](Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); };

  const Normalization frame = normalization_for(bounding_box(raw.positions));
  PointCloud cloud;
  cloud.positions = raw.positions;
  cloud.normals = raw.normals;
  apply(frame, cloud);

  SegmentedPoints out;
  auto t0 = Clock::now();
  ConnectivityResult s1 = build_connectivity(ctx, cloud, stage1);
  out.seconds_t1 = since(t0);
  out.hidden_points = s1.hidden_points.size();
  t0 = Clock::now();
  const PointGraph graph = graph_from_mesh(s1.graph);
  SegmentationResult seg = detect_primitives(ctx, cloud.positions, s1.normals, graph, stage2);
  out.seconds_t2 = since(t0);

  for (std::size_t i = 0; i < graph.size(); ++i)
    for (int j : graph.neighbors(i))
      if (int(i) < j) out.edges.push_back({int(i), j});
  out.normals = std::move(seg.normals);  // directions: the uniform scale does not change them
  out.segment = std::move(seg.segment);
  for (const Primitive& p : seg.primitives) out.primitives.push_back(inverse_transform(p, frame.center, frame.scale));
  out.segment_size = std::move(seg.segment_size);
  for (double r : seg.segment_rms) out.segment_rms.push_back(r / frame.scale);
  out.base_surface = std::move(s1.base_surface);
  invert(frame, out.base_surface);
  out.spacing = average_spacing(ctx, cloud.positions) / frame.scale;
  return out;
}

}  // namespace primrecon
