// SPDX-License-Identifier: GPL-3.0-or-later
#include "rpd/cell_clipper.hpp"

#include <algorithm>
#include <cmath>

namespace primrecon::rpd_detail {

double CellClipper::radius(const ClipInput& in, int i) const {
  const Vec3& p = in.seeds[i];
  double corner_r = 0.0;
  for (const Vec3& c : in.corner) corner_r = std::max(corner_r, (c - p).squaredNorm());
  double r = 0.0;
  for (const PolyVertex& v : poly_) {
    if (!v.well_conditioned) return std::sqrt(corner_r);  // the polygon lies in the triangle
    r = std::max(r, (v.x - p).squaredNorm());
  }
  return std::sqrt(std::min(r, corner_r));
}

CellClipper::Cut CellClipper::clip_by(const ClipInput& in, int i, int l, PredicateStats& stats) {
  const std::size_t n = poly_.size();
  cut_.resize(n);
  std::size_t cut_count = 0;
  for (std::size_t t = 0; t < n; ++t) {
    cut_[t] = clipped_by(in, i, l, poly_[t], stats) ? 1 : 0;
    cut_count += cut_[t];
  }
  if (cut_count == 0) return Cut::none;
  if (cut_count == n) {
    poly_.clear();
    return Cut::all;
  }
  out_.clear();
  for (std::size_t t = 0; t < n; ++t) {
    const std::size_t u = (t + 1) % n;
    const int support = poly_[t].next;  // edge t -> u
    if (!cut_[t]) out_.push_back(poly_[t]);
    if (cut_[t] != cut_[u]) {
      PolyVertex v;
      if (!cut_[t]) {
        v.prev = support;
        v.next = l;
      } else {
        v.prev = l;
        v.next = support;
      }
      make_vertex(in, i, v);
      out_.push_back(v);
    }
  }
  poly_.swap(out_);
  return Cut::some;
}

void CellClipper::clip(const ClipInput& in, const Vec3& face_normal, int i, const SeedSet& seeds, ClipStats& stats) {
  poly_.resize(3);
  for (int t = 0; t < 3; ++t) {
    poly_[t].prev = -1 - ((t + 2) % 3);
    poly_[t].next = -1 - t;
    make_vertex(in, i, poly_[t]);
  }
  const double wi = seeds.weights ? seeds.weights[i] : 0.0;
  const Vec3& pi = (*seeds.positions)[std::size_t(i)];
  // Seed j cannot cut the polygon when |p_i - p_j| > R + sqrt(R^2 - w_i + w_max), R the largest
  // distance from p_i to the polygon (triangle inequality on the power distances).
  auto security = [&](double r) { return r + std::sqrt(std::max(0.0, r * r - wi + seeds.max_weight)); };
  double bound = security(radius(in, i));

  const KnnTable& knn = *seeds.knn;
  const int* row = knn.row(std::size_t(i));
  const double* row_sq = knn.row_sq_distance(std::size_t(i));
  for (int t = 0; t < knn.k; ++t) {
    const int j = row[t];
    if (j < 0) return;  // every other seed was a candidate
    const double dist = std::sqrt(row_sq[t]);
    if (dist > bound * (1.0 + 1e-9)) return;
    if (!seeds.competes(j, face_normal)) continue;
    const Cut cut = clip_by(in, i, j, stats.predicates);
    if (cut == Cut::all) return;
    if (cut == Cut::some) bound = security(radius(in, i));
  }
  // The nearest neighbours did not suffice: cut by every seed inside the security ball. Seeds
  // outside it cannot cut the polygon, which only shrinks, so one pass completes the cell. The
  // polygon is an intersection of half-planes, so the order of the cuts does not change it: the
  // ball is not sorted, and the k nearest, already cut by, are skipped (thin_plate at 1%: balls of
  // hundreds of seeds, most on the other sheet; sorting them was 8% of the run's CPU).
  ++stats.refetches;
  const double last_sq = knn.k > 0 ? row_sq[knn.k - 1] : -1.0;  // no row (a single seed): skip none
  seeds.tree->radius_unsorted(pi, bound * (1.0 + 1e-9), extra_, &extra_sq_);
  for (std::size_t r = 0; r < extra_.size(); ++r) {
    const int j = extra_[r];
    if (j == i || !seeds.competes(j, face_normal)) continue;
    if (extra_sq_[r] < last_sq || (knn.k > 0 && extra_sq_[r] == last_sq && std::find(row, row + knn.k, j) != row + knn.k)) continue;
    if (clip_by(in, i, j, stats.predicates) == Cut::all) return;
  }
}

}  // namespace primrecon::rpd_detail
