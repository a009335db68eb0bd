// Exact distances from points to a triangle mesh and to a set of segments (CGAL AABB trees
// underneath; CGAL stays inside surface_distance.cpp).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/types.hpp"

#include <memory>
#include <vector>

namespace primrecon {

struct ClosestPoint {
  Vec3 point = Vec3::Zero();
  double distance = 0.0;
  int face = -1;  // face (or segment) index of the closest point
};

// Point-to-surface distances to the triangles of a mesh. Degenerate triangles are kept (a
// zero-area triangle is still a segment or a point of the surface).
class SurfaceDistance {
 public:
  // Throws InputError for a mesh without faces or with non-finite vertices.
  explicit SurfaceDistance(const TriangleMesh& mesh);
  ~SurfaceDistance();
  SurfaceDistance(SurfaceDistance&&) noexcept;
  SurfaceDistance& operator=(SurfaceDistance&&) noexcept;

  ClosestPoint closest(const Vec3& q) const;
  // closest() of every query, in parallel; deterministic.
  std::vector<ClosestPoint> closest_all(Context& ctx, const std::vector<Vec3>& queries) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Point-to-polyline distances to the edges of a curve network.
class SegmentDistance {
 public:
  // Throws InputError for a network without edges.
  explicit SegmentDistance(const CurveNetwork& curves);
  ~SegmentDistance();
  SegmentDistance(SegmentDistance&&) noexcept;
  SegmentDistance& operator=(SegmentDistance&&) noexcept;

  ClosestPoint closest(const Vec3& q) const;
  std::vector<ClosestPoint> closest_all(Context& ctx, const std::vector<Vec3>& queries) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace primrecon
