// Internal to src/rpd: the restricted power cell of one seed inside one surface triangle, by
// Sutherland-Hodgman clipping with the bisectors of the seed's nearest neighbours, stopped by a
// security radius that proves no farther seed can cut the polygon.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "rpd/power_predicates.hpp"
#include "spatial/kdtree.hpp"

#include <vector>

namespace primrecon::rpd_detail {

struct SeedSet {
  const std::vector<Vec3>* positions = nullptr;  // projected seeds
  const double* weights = nullptr;                // nullptr: RVD
  double max_weight = 0.0;
  const KdTree* tree = nullptr;
  const KnnTable* knn = nullptr;  // seed neighbours, self excluded, nearest first
  // Sheet test: seed j competes on a surface triangle only when normal[j] . triangle normal >=
  // min_dot (normal[j]: unit normal of the face the seed projects to). nullptr: every seed competes.
  const Vec3* normals = nullptr;
  double min_dot = -2.0;
  bool competes(int j, const Vec3& face_normal) const {
    return !normals || normals[j].dot(face_normal) >= min_dot;
  }
};

struct ClipStats {
  PredicateStats predicates;
  std::size_t refetches = 0;
};

class CellClipper {
 public:
  // Clips `in`'s triangle to seed i's power cell; the result (possibly empty) is polygon().
  // Only seeds that compete on the triangle (unit normal `face_normal`) cut.
  void clip(const ClipInput& in, const Vec3& face_normal, int i, const SeedSet& seeds, ClipStats& stats);
  const std::vector<PolyVertex>& polygon() const { return poly_; }

 private:
  enum class Cut { none, some, all };
  Cut clip_by(const ClipInput& in, int i, int l, PredicateStats& stats);
  double radius(const ClipInput& in, int i) const;

  std::vector<PolyVertex> poly_, out_;
  std::vector<char> cut_;
  std::vector<int> extra_;
  std::vector<double> extra_sq_;
};

}  // namespace primrecon::rpd_detail
