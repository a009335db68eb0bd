// SPDX-License-Identifier: GPL-3.0-or-later
// thin_wall_rim_normals (departure, docs/method.md "Stage 2", "Thin-wall rims"): the rim faces of a
// thin wall (thin_plate's outer sides and slot walls, a few σ tall) get the stage-1 normals of the
// two sheets, because every PCA neighbourhood there is mostly sheet points: 65–87° off the rim's
// own normal at 20k points, 0.5 % noise. ρ's normal term then makes the sheets' planes cheaper for
// every rim point than the rim's own primitive, and no seed on a rim survives. Where a probe
// segmentation has two near-parallel planes a few σ apart (the sheets), the points along the
// outline of their common footprint are given the outline's outward direction as their normal.
#include "segmentation/chromosome.hpp"

#include "core/parallel.hpp"
#include "core/statistics.hpp"
#include "spatial/kdtree.hpp"


#include <algorithm>
#include <cmath>

namespace primrecon::seg {

namespace {

struct Plane {
  Vec3 normal, origin;
};

Plane plane_of(const Patch& p) {
  const Primitive& q = p.prim.primitive();
  return {q.axis.normalized(), q.origin};
}

// Whether the two sheets lie on top of each other: most of the smaller patch, projected onto the
// larger's plane, is within 2δ of the larger's projected points. Two parallel plane strips side by
// side (a turned part's probe fits planes to strips of its cylinders: stepped_shaft at 50k, 4σ
// apart) touch only along their common border.
bool stacked(const Problem& pb, const Patch& a, const Patch& b, const Plane& A, const RimParams& rp) {
  const Patch& big = a.members.size() >= b.members.size() ? a : b;
  const Patch& small = &big == &a ? b : a;
  if (double(small.members.size()) < rp.min_balance * double(big.members.size())) return false;
  auto flat = [&](int i) {
    const Vec3& p = pb.points[std::size_t(i)];
    return Vec3(p - A.normal.dot(p - A.origin) * A.normal);
  };
  std::vector<Vec3> base;
  base.reserve(big.members.size());
  for (int i : big.members) base.push_back(flat(i));
  const KdTree tree(std::move(base));
  const std::size_t step = std::max<std::size_t>(1, small.members.size() / 500);
  std::size_t near = 0, tried = 0;
  for (std::size_t s = 0; s < small.members.size(); s += step, ++tried) {
    double d2 = 0;
    tree.nearest(flat(small.members[s]), &d2);
    near += d2 < 4 * rp.spacing * rp.spacing;
  }
  return double(near) >= rp.min_stacked * double(tried);
}

// The noise of one sheet from its members' absolute offsets from it (MAD × 1.4826). σ comes from
// 16-point PCA neighbourhoods, which on clean input reach across a thin wall: thin_plate's clean
// 10k copy has σ 0.0097, its sheets 0.02 apart, 2.06 σ, a wall by σ; its sheets' own spread is ~0,
// and a wall is thinner than rim_max_wall × the smaller of the two.
double sheet_noise(std::vector<double> offsets) { return 1.4826 * median(std::move(offsets)); }

}  // namespace

std::vector<int> thin_wall_rim_normals(Context& ctx, const Problem& pb, const Chromosome& probe, const RimParams& rp,
                                       std::vector<Vec3>& normals, std::vector<ThinWall>* walls_out,
                                       std::vector<int>* wall_of) {
  const std::size_t K = probe.patches.size();
  // Each sheet of a wall is a large face: at 1 % the probe fits planes to strips of pipe_tee's inner
  // and outer cylinders (9 % of the points each, stacked 4.4 σ apart across its wall), whose
  // outlines are not rims.
  const std::size_t big = std::max(std::size_t(std::max(8 * pb.min_size, 100)), std::size_t(rp.min_share * double(pb.size())));
  const double cos_parallel = std::cos(rp.max_angle_deg * 3.14159265358979323846 / 180);
  std::vector<int> done(pb.size(), 0);  // 1 + the wall of an outline point
  // The walls: two near-parallel planes a few σ apart, or one plane whose members lie in two
  // sheets (the probe's σ_a of 15° often fits both sheets with one plane): the mean distances of
  // the members on either side differ by ~1.6σ for one noisy sheet, by ~h for two sheets h apart.
  struct Wall {
    int a, b;  // patches (b = a for one plane)
    Vec3 n, mid;
    double h;
  };
  std::vector<Wall> walls;
  for (std::size_t k = 0; k < K; ++k) {
    const Patch& p = probe.patches[k];
    if (!is_plane(probe, int(k)) || p.members.size() < big) continue;
    const Plane A = plane_of(p);
    double sp = 0, sn = 0;
    std::size_t np = 0, nn = 0, central = 0;
    for (int i : p.members) {
      const double d = A.normal.dot(pb.points[std::size_t(i)] - A.origin);
      if (d > 0) sp += d, ++np;
      else sn += d, ++nn;
      central += std::abs(d) < 0.5 * pb.sigma;
    }
    if (!np || !nn) continue;
    const double h = sp / double(np) - sn / double(nn);
    std::vector<double> spread;
    spread.reserve(p.members.size());
    for (int i : p.members) {
      const double d = A.normal.dot(pb.points[std::size_t(i)] - A.origin);
      spread.push_back(std::abs(d - (d > 0 ? sp / double(np) : sn / double(nn))));
    }
    const double sheet = sheet_noise(std::move(spread));
    // And few members near the fitted plane, between the sheets: 38 % within σ/2 for one sheet,
    // 10 % for two sheets 3.4σ apart (a wide band of outliers also spreads the two means).
    if (h > rp.min_spread * pb.sigma && h < rp.max_wall * std::min(pb.sigma, sheet) &&
        double(central) < rp.max_central * double(p.members.size()))
      walls.push_back({int(k), int(k), A.normal, A.origin, h});
  }
  for (const auto& [ab, count] : adjacent_pairs(pb, probe)) {
    const auto [a, b] = ab;
    if (count < 4 || std::size_t(a) >= K || std::size_t(b) >= K) continue;
    const Patch& pa = probe.patches[std::size_t(a)];
    const Patch& pq = probe.patches[std::size_t(b)];
    if (!is_plane(probe, a) || !is_plane(probe, b) || pa.members.size() < big || pq.members.size() < big) continue;
    const Plane A = plane_of(pa), B = plane_of(pq);
    if (std::abs(A.normal.dot(B.normal)) < cos_parallel) continue;
    // The two sheets: their separation, measured at B's points, is a few σ (a thin wall).
    Vec3 cb = Vec3::Zero();
    for (int i : pq.members) cb += pb.points[std::size_t(i)];
    cb /= double(pq.members.size());
    const double h = std::abs(A.normal.dot(cb - A.origin));
    std::vector<double> da, db;
    for (int i : pa.members) da.push_back(std::abs(A.normal.dot(pb.points[std::size_t(i)] - A.origin)));
    for (int i : pq.members) db.push_back(std::abs(B.normal.dot(pb.points[std::size_t(i)] - B.origin)));
    const double sheet = std::max(sheet_noise(std::move(da)), sheet_noise(std::move(db)));
    if (!(h > rp.min_wall * pb.sigma && h < rp.max_wall * std::min(pb.sigma, sheet))) continue;
    if (!stacked(pb, pa, pq, A, rp)) continue;
    walls.push_back({a, b, A.normal, A.origin + 0.5 * A.normal.dot(cb - A.origin) * A.normal, h});
  }
  for (std::size_t wi = 0; wi < walls.size(); ++wi) {
    const Wall& w = walls[wi];
    const int a = w.a, b = w.b;
    const Vec3 n = w.n, mid = w.mid;
    const double h = w.h;
    // The wall's points: both sheets and the unassigned points next to them within the wall.
    std::vector<int> wall;
    for (std::size_t i = 0; i < pb.size(); ++i) {
      const int l = probe.label[i];
      bool in = l == a || l == b;
      if (!in && l < 0 && std::abs(n.dot(pb.points[i] - mid)) < 0.5 * h + 3 * pb.sigma)
        for (int j : pb.graph.neighbors(i)) in |= probe.label[std::size_t(j)] == a || probe.label[std::size_t(j)] == b;
      if (in && !done[i]) wall.push_back(int(i));
    }
    if (wall.size() < std::size_t(rp.neighbours + 1)) continue;
    // The footprint in the mid-plane: both sheets project onto it together.
    std::vector<Vec3> flat(wall.size());
    for (std::size_t s = 0; s < wall.size(); ++s) {
      const Vec3& p = pb.points[std::size_t(wall[s])];
      flat[s] = p - n.dot(p - mid) * n;
    }
    const KdTree tree(flat);
    const KnnTable t = tree.knn_self(ctx, rp.neighbours);
    std::vector<Vec3> outward(wall.size(), Vec3::Zero());
    parallel_for(ctx, wall.size(), [&](std::size_t s) {
      Vec3 c = Vec3::Zero();
      double r = 0;
      int m = 0;
      for (int j = 0; j < t.k; ++j) {
        const int q = t.row(s)[j];
        if (q < 0) continue;
        c += flat[std::size_t(q)];
        r += std::sqrt(t.row_sq_distance(s)[j]);
        ++m;
      }
      if (m < t.k / 2) return;
      c /= double(m);
      r /= double(m);
      // Off-centre neighbourhood: the point is on the footprint's outline. Uniform in a disc the
      // centroid offset is ~0.15 of the mean neighbour distance at k = 48; at a straight outline
      // it is 0.64 of it (a half disc).
      const Vec3 v = c - flat[s];
      if (v.norm() > rp.outline_offset * r) outward[s] = -v.normalized();
    });
    for (std::size_t s = 0; s < wall.size(); ++s)
      if (outward[s].squaredNorm() > 0) {
        normals[std::size_t(wall[s])] = outward[s];
        done[std::size_t(wall[s])] = int(wi) + 1;
      }
  }
  std::vector<int> outline;
  if (walls_out) walls_out->clear();
  for (const Wall& w : walls)
    if (walls_out) walls_out->push_back({w.n, w.mid, w.h});
  if (wall_of) wall_of->clear();
  for (std::size_t i = 0; i < pb.size(); ++i)
    if (done[i]) {
      outline.push_back(int(i));
      if (wall_of) wall_of->push_back(done[i] - 1);
    }
  return outline;
}

int insert_rims(const Problem& pb, Chromosome& ch, const std::vector<int>& outline) {
  if (outline.empty()) return 0;
  // The outline points alone, on the graph they induce (ascending indices keep rows sorted).
  std::vector<int> local(pb.size(), -1);
  for (std::size_t s = 0; s < outline.size(); ++s) local[std::size_t(outline[s])] = int(s);
  std::vector<Vec3> pts(outline.size()), nrm(outline.size());
  PointGraph g;
  g.offset.assign(1, 0);
  std::vector<double> flat(outline.size());
  for (std::size_t s = 0; s < outline.size(); ++s) {
    const std::size_t i = std::size_t(outline[s]);
    pts[s] = pb.points[i];
    nrm[s] = pb.normals[i];
    flat[s] = pb.flatness[i];
    for (int j : pb.graph.neighbors(i))
      if (local[std::size_t(j)] >= 0) g.neighbor.push_back(local[std::size_t(j)]);
    g.offset.push_back(int(g.neighbor.size()));
  }
  Problem sub(pts, nrm, g);
  sub.sigma = pb.sigma;
  sub.sigma_a = pb.sigma_a;
  sub.truncation = pb.truncation;
  sub.normal_cap = pb.normal_cap;
  sub.patch_cost = pb.patch_cost;
  sub.edge_cost = pb.edge_cost;
  sub.w_error = pb.w_error;
  sub.w_prior = pb.w_prior;
  sub.min_size = pb.min_size;
  sub.split_offset = 0;
  sub.curved_seeds = pb.curved_seeds;
  sub.fit = pb.fit;
  sub.flatness = std::move(flat);
  const Chromosome rims = greedy_expansion(sub, seed_order(sub, nullptr));
  Chromosome trial = ch;
  const std::size_t m = std::size_t(std::max(2 * pb.min_size, 24));
  int added = 0;
  for (const Patch& p : rims.patches) {
    if (p.members.size() < m) continue;
    const int c = int(trial.patches.size());
    trial.patches.emplace_back();
    for (int s : p.members) trial.set(outline[std::size_t(s)], c);
    ++added;
  }
  if (!added) return 0;
  refresh(pb, trial);
  fine_tune_boundaries(pb, trial, 2);
  if (!(trial.energy < ch.energy)) return 0;
  ch = std::move(trial);
  return added;
}
}  // namespace primrecon::seg
