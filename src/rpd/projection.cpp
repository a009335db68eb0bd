// SPDX-License-Identifier: GPL-3.0-or-later
#include "rpd/projection.hpp"

#include "core/parallel.hpp"
#include "spatial/kdtree.hpp"

#include <algorithm>
#include <array>
#include <memory>
#include <cmath>
#include <limits>

namespace primrecon::rpd_detail {

// Closest point of triangle (a, b, c) to p, by the Voronoi regions of its features.
Vec3 closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  const double denom = va + vb + vc;
  if (!(std::fabs(denom) > 0)) return a;  // zero-area triangle: any corner is as good
  return a + ab * (vb / denom) + ac * (vc / denom);
}

std::vector<Vec3> closest_points(Context& ctx, const TriangleMesh& surface, const std::vector<Vec3>& queries,
                                 std::vector<double>& distance, std::vector<int>& face) {
  // Centroids in a kd-tree; a triangle closer than the best one found so far has its centroid
  // within (best distance + its circumscribing radius about the centroid), which bounds the search.
  // One long sliver would make that bound large for every query (thin_plate at 1%: balls of
  // hundreds of faces, 9% of the run's CPU), so the faces whose radius is more than 4x the median
  // get a tree and a bound of their own.
  const std::size_t nf = surface.faces.size();
  std::vector<Vec3> centroid(nf);
  std::vector<double> radius(nf);
  for (std::size_t f = 0; f < nf; ++f) {
    const Vec3& a = surface.vertices[std::size_t(surface.faces[f][0])];
    const Vec3& b = surface.vertices[std::size_t(surface.faces[f][1])];
    const Vec3& c = surface.vertices[std::size_t(surface.faces[f][2])];
    centroid[f] = (a + b + c) / 3.0;
    radius[f] = std::max({(a - centroid[f]).norm(), (b - centroid[f]).norm(), (c - centroid[f]).norm()});
  }
  double cap = std::numeric_limits<double>::infinity();
  if (nf > 0) {
    std::vector<double> sorted = radius;
    std::nth_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(nf / 2), sorted.end());
    cap = 4.0 * sorted[nf / 2];
  }
  struct Tier {
    std::vector<int> face;  // tree point -> surface face
    double reach = 0.0;
    std::unique_ptr<KdTree> tree;
  };
  std::array<Tier, 2> tiers;
  std::array<std::vector<Vec3>, 2> tier_points;
  for (std::size_t f = 0; f < nf; ++f) {
    const int t = radius[f] > cap ? 1 : 0;
    tiers[std::size_t(t)].face.push_back(int(f));
    tier_points[std::size_t(t)].push_back(centroid[f]);
    tiers[std::size_t(t)].reach = std::max(tiers[std::size_t(t)].reach, radius[f]);
  }
  for (std::size_t t = 0; t < 2; ++t) {
    tiers[t].reach *= 1.0 + 1e-9;
    if (!tiers[t].face.empty()) tiers[t].tree = std::make_unique<KdTree>(std::move(tier_points[t]));
  }

  std::vector<Vec3> out(queries.size());
  distance.assign(queries.size(), 0.0);
  face.assign(queries.size(), -1);
  ProgressScope progress(ctx, "rpd: projecting seeds", queries.size());
  const std::size_t chunk = 512;
  parallel_for(ctx, (queries.size() + chunk - 1) / chunk, [&](std::size_t c) {
    std::vector<int> idx;
    std::vector<double> sq;
    const std::size_t end = std::min(queries.size(), (c + 1) * chunk);
    for (std::size_t q = c * chunk; q < end; ++q) {
      const Vec3& p = queries[q];
      double best = std::numeric_limits<double>::infinity();
      Vec3 best_point = p;
      int best_face = -1;
      auto consider = [&](int f) {
        const Triangle& t = surface.faces[std::size_t(f)];
        const Vec3 x = closest_on_triangle(p, surface.vertices[std::size_t(t[0])], surface.vertices[std::size_t(t[1])],
                                           surface.vertices[std::size_t(t[2])]);
        const double d = (x - p).squaredNorm();
        // Ties (a point over an edge) go to the lower face index, whatever the search order.
        if (d < best || (d == best && f < best_face)) {
          best = d;
          best_point = x;
          best_face = f;
        }
      };
      std::array<double, 2> kth_sq{};  // the k-th nearest centroid; inf when k is the whole tier
      for (std::size_t t = 0; t < 2; ++t) {
        if (!tiers[t].tree) continue;
        const int k = int(std::min<std::size_t>(6, tiers[t].face.size()));
        tiers[t].tree->knn(p, k, idx, sq);
        for (int r : idx) consider(tiers[t].face[std::size_t(r)]);
        kth_sq[t] = std::size_t(k) < tiers[t].face.size() ? sq.back() : std::numeric_limits<double>::infinity();
      }
      for (std::size_t t = 0; t < 2; ++t) {
        const Tier& tier = tiers[t];
        if (!tier.tree) continue;
        const double limit = std::sqrt(best) + tier.reach;
        if (kth_sq[t] > limit * limit) continue;  // every centroid within the bound was among the k
        tier.tree->radius_unsorted(p, limit, idx, &sq);
        for (int r : idx) consider(tier.face[std::size_t(r)]);
      }
      out[q] = best_point;
      face[q] = best_face;
      distance[q] = std::sqrt(best);
    }
    progress.advance(end - c * chunk);
  }, 1);
  return out;
}

}  // namespace primrecon::rpd_detail
