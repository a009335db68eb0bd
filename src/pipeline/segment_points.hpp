// Stages 1 and 2 on raw points, for the commands that start later in the pipeline
// (`primrecon features` / `denoise` on raw points): the same calls and frame as run_pipeline.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "connectivity/connectivity.hpp"
#include "core/context.hpp"
#include "core/types.hpp"
#include "segmentation/segmentation.hpp"

#include <vector>

namespace primrecon {

// Everything in the input frame.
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
  double seconds_t1 = 0, seconds_t2 = 0;
};

// Runs in the normalised frame (bbox centred, longest side 1) like run_pipeline, so that the
// bbox-relative defaults mean the same. Throws InputError for fewer than 10 points or non-finite
// coordinates; Cancelled through the Context.
SegmentedPoints segment_points(Context& ctx, const PointCloud& raw, const ConnectivityParams& stage1,
                               const DetectionParams& stage2);

}  // namespace primrecon
