// Stages 1 and 2 as run_pipeline runs them, shared by `primrecon reconstruct` (run_pipeline),
// `primrecon segment` / `features` / `denoise` on raw points and bench_segmentation: one frame
// (normalised, Morton-ordered) and one call sequence, so that the product and the bench agree.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "connectivity/connectivity.hpp"
#include "core/context.hpp"
#include "core/normalize.hpp"
#include "core/types.hpp"
#include "segmentation/segmentation.hpp"

#include <vector>

namespace primrecon {

// The frame every stage runs in: the bounding box centred, its longest side 1 (so that defaults
// expressed as fractions of the bounding box mean the same on every part), and the points along a
// Morton curve (every stage revisits each point's neighbours many times; along the curve they sit
// close in memory: 300k points, 1.5x less CPU than in a sampler's random order).
struct PipelineFrame {
  Normalization normalization;
  std::vector<int> order;  // order[k]: the input index of the frame's k-th point
  PointCloud cloud;        // positions and normals (when the input has them), normalised, in `order`
  double spacing = 0;      // average spacing δ in the normalised frame
};

// Throws InputError when the bounding box has zero extent.
PipelineFrame pipeline_frame(Context& ctx, const PointCloud& raw);

// out[k] = v[index[k]]: a per-point array put in the order `index` lists (PipelineFrame::order).
template <class T>
std::vector<T> gather(const std::vector<T>& v, const std::vector<int>& index) {
  std::vector<T> out;
  out.reserve(index.size());
  for (int i : index) out.push_back(v[std::size_t(i)]);
  return out;
}

// Stages 1 and 2 on a cloud in the pipeline's frame, everything in that frame and order.
struct Stages12 {
  ConnectivityResult stage1;
  PointGraph graph;  // stage 1's restricted Delaunay edges
  SegmentationResult segmentation;
  double seconds_t1 = 0, seconds_t2 = 0;  // wall clock
  double cpu_t1 = 0, cpu_t2 = 0;          // process CPU seconds (user + sys, all threads)
  double peak_mb_t1 = 0, peak_mb_t2 = 0;  // resident-memory high-water mark after each stage
};
Stages12 run_stages_1_2(Context& ctx, const PointCloud& framed, const ConnectivityParams& stage1,
                        const DetectionParams& stage2);

// Everything in the input's frame and order.
struct SegmentedPoints {
  std::vector<Vec3> normals;          // per point: its primitive's normal (stage 1's for unassigned points)
  std::vector<int> segment;           // per point, -1 = unassigned
  std::vector<Primitive> primitives;  // per segment
  std::vector<int> segment_size;      // per segment: points
  std::vector<double> segment_rms;    // per segment: RMS distance (input length units)
  std::vector<Edge> edges;            // the point graph (stage 1's restricted Delaunay edges), i < j
  double spacing = 0;                 // average spacing δ, input length units
  TriangleMesh base_surface;          // stage 1's screened Poisson surface, for the base-surface checks
  std::size_t hidden_points = 0;      // points in no face of stage 1's graph
  std::vector<char> wall_sheet;       // per segment (or empty): SegmentationResult::wall_sheet
  SegmentationDiagnostics diagnostics;  // stage 2's, lengths in the normalised frame
  double seconds_t1 = 0, seconds_t2 = 0;
};

// Stage 2's result in the frame, mapped back to the input's frame and order (base_surface and
// hidden_points left empty).
SegmentedPoints to_input_frame(const PipelineFrame& frame, const PointGraph& graph, SegmentationResult seg);

// A point graph on the input's indices renumbered into the frame's order.
PointGraph to_frame_order(const PipelineFrame& frame, const PointGraph& input_graph);

// Stage 2 alone on normals and a graph already in the frame's order (a cached stage 1), as
// run_stages_1_2 runs it; the result in the input's frame and order.
SegmentedPoints segment_framed(Context& ctx, const PipelineFrame& frame, const std::vector<Vec3>& normals,
                               const PointGraph& graph, const DetectionParams& stage2);

// Stage 2 alone on a graph and normals of the input's points, in the input's order (a mesh's
// faces, the kNN stand-in), run in the pipeline's frame; the result in the input's frame and order.
SegmentedPoints segment_on_graph(Context& ctx, const PointCloud& raw, const std::vector<Vec3>& normals,
                                 const PointGraph& graph, const DetectionParams& stage2);

// pipeline_frame, run_stages_1_2 and to_input_frame: what run_pipeline's stages 1-2 give, in the
// input's frame and order. Throws InputError for fewer than 10 points or non-finite coordinates;
// Cancelled through the Context.
SegmentedPoints segment_points(Context& ctx, const PointCloud& raw, const ConnectivityParams& stage1,
                               const DetectionParams& stage2);

}  // namespace primrecon
