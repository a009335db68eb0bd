// Plain data types shared by every stage: point clouds, triangle meshes, curve networks, boxes.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <limits>

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace primrecon {

using Vec3 = Eigen::Vector3d;
using Rgb = std::array<std::uint8_t, 3>;
using Triangle = std::array<int, 3>;
using Edge = std::array<int, 2>;

// Axis-aligned bounding box; empty() until a point is added.
struct Box3 {
  Vec3 min = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 max = Vec3::Constant(-std::numeric_limits<double>::infinity());

  bool empty() const { return !(min.array() <= max.array()).all(); }
  void extend(const Vec3& p) {
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
  Vec3 center() const { return 0.5 * (min + max); }
  Vec3 extent() const { return empty() ? Vec3::Zero() : Vec3(max - min); }
  double diagonal() const { return extent().norm(); }
  double longest_side() const { return extent().maxCoeff(); }
};

Box3 bounding_box(const std::vector<Vec3>& points);

// Points exactly equal to an earlier one (-0 equals +0).
std::size_t count_duplicate_points(const std::vector<Vec3>& points);

// A point set. Optional per-point arrays are either empty or as long as `positions`.
struct PointCloud {
  std::vector<Vec3> positions;
  std::vector<Vec3> normals;                              // unit length where present
  std::vector<Rgb> colors;                                // optional display colours
  std::map<std::string, std::vector<int>> labels;         // e.g. "segment", "is_feature"
  std::map<std::string, std::vector<double>> scalars;     // e.g. "residual"

  std::size_t size() const { return positions.size(); }
  bool empty() const { return positions.empty(); }
  bool has_normals() const { return !normals.empty(); }
  // Throws InternalError when an optional array's length differs from size().
  void check_consistent() const;
  // Keeps the points whose keep[i] is true, in order, with all their attributes.
  PointCloud subset(const std::vector<bool>& keep) const;
};

// An indexed triangle mesh. Optional per-vertex / per-face arrays are empty or full length.
struct TriangleMesh {
  std::vector<Vec3> vertices;
  std::vector<Triangle> faces;
  std::vector<Vec3> vertex_normals;
  std::vector<Rgb> vertex_colors;
  std::map<std::string, std::vector<int>> vertex_labels;
  std::map<std::string, std::vector<double>> vertex_scalars;
  std::map<std::string, std::vector<int>> face_labels;    // e.g. "patch"

  bool empty() const { return faces.empty(); }
  void check_consistent() const;
};

// Polylines as a graph: feature curves, sharp edges of a ground-truth part.
struct CurveNetwork {
  std::vector<Vec3> vertices;
  std::vector<Edge> edges;
  std::map<std::string, std::vector<int>> edge_labels;    // e.g. "curve"
};

}  // namespace primrecon
