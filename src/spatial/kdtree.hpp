// A kd-tree over 3D points (nanoflann underneath) with k-nearest and radius queries.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/types.hpp"

#include <memory>
#include <vector>

namespace primrecon {

// Neighbours of many queries, k per query, stored row-major: query q owns [q*k, q*k + k).
// When fewer than k points exist, missing entries have index -1 and distance +inf.
struct KnnTable {
  int k = 0;
  std::vector<int> index;
  std::vector<double> sq_distance;
  const int* row(std::size_t q) const { return index.data() + q * std::size_t(k); }
  const double* row_sq_distance(std::size_t q) const { return sq_distance.data() + q * std::size_t(k); }
};

class KdTree {
 public:
  // Copies the points; the tree does not refer to the caller's storage.
  explicit KdTree(std::vector<Vec3> points);
  ~KdTree();
  KdTree(KdTree&&) noexcept;
  KdTree& operator=(KdTree&&) noexcept;

  std::size_t size() const { return points_.size(); }
  const std::vector<Vec3>& points() const { return points_; }

  // The k nearest points, closest first (ties in index order is not guaranteed).
  void knn(const Vec3& q, int k, std::vector<int>& index, std::vector<double>& sq_distance) const;
  // Index of the nearest point, -1 for an empty tree.
  int nearest(const Vec3& q, double* sq_distance = nullptr) const;
  // Every point with |p - q| <= radius, closest first.
  void radius(const Vec3& q, double radius, std::vector<int>& index,
              std::vector<double>* sq_distance = nullptr) const;
  // The same points in the tree's traversal order (deterministic, not by distance), for callers
  // whose result does not depend on the order: sorting a large ball was 12% of thin_plate's CPU.
  void radius_unsorted(const Vec3& q, double radius, std::vector<int>& index,
                       std::vector<double>* sq_distance = nullptr) const;

  // k nearest of every query, in parallel. With `exclude_self`, query i is tree point i
  // and is left out of its own row.
  KnnTable knn_all(Context& ctx, const std::vector<Vec3>& queries, int k) const;
  KnnTable knn_self(Context& ctx, int k) const;

 private:
  struct Impl;
  std::vector<Vec3> points_;
  std::unique_ptr<Impl> impl_;
};

// Per point of the tree, the mean distance to its k nearest other points (missing neighbours of a
// tree with fewer than k + 1 points are left out). Deterministic for any thread count.
std::vector<double> point_spacing(Context& ctx, const KdTree& tree, int k = 6);

// Mean over the points of the mean distance to their k nearest other points: the paper's
// average point spacing δ. Default k = 6 (the valence of a regular triangle mesh). Duplicates
// count with distance 0. Throws InputError with fewer than two points.
double average_spacing(Context& ctx, const std::vector<Vec3>& points, int k = 6);

}  // namespace primrecon
