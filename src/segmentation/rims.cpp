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

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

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

namespace primrecon::seg {

namespace {

// The footprint's edge across a rim, from every wall point near it. Across the edge (s > 0
// outside), the projected density is that of two sheets blurred by the noise, 2 Φ(-s/σ), plus the
// rim's line of height h, (h/σ) φ(s/σ). The rim's own points are picked as the outline of that
// blur, which sits ~0.5σ outside the edge (thin_plate, 50k, 0.5 %: rims fitted 0.002–0.004 out,
// σ 0.0058): the edge offset t0 (and σ, which the patch RMS underestimates) maximise the
// likelihood of the points' offsets `t` within ±window.
double edge_offset(const std::vector<double>& t, double sigma, double h, double window) {
  if (t.size() < 16) return 0;
  constexpr double inv_sqrt_2pi = 0.3989422804014327;
  auto f = [&](double u, double sg) {
    return std::erfc(u / (sg * std::sqrt(2.0))) + (h / sg) * inv_sqrt_2pi * std::exp(-0.5 * u * u / (sg * sg));
  };
  // t0 runs over ±2σ in steps of 0.02σ, σ over 0.8–2 times its estimate. The likelihood is smooth
  // and single-peaked in t0, so each σ is searched every 0.1σ first and then every 0.02σ around the
  // best; on thin_plate (50k, 0.5 %) that is a quarter of the full grid's cost and the same edges.
  constexpr int kMax = 100, coarse = 5, steps = 200;
  double best = 0, best_ll = -std::numeric_limits<double>::infinity();
  for (int si = 0; si <= 12; ++si) {
    const double sg = sigma * (0.8 + 0.1 * si);
    auto loglik = [&](int k) {
      const double t0 = 0.02 * k * sigma;
      double z = 0;
      for (int q = 0; q <= steps; ++q) {
        const double u = -window + 2 * window * q / steps;
        z += (q == 0 || q == steps ? 0.5 : 1.0) * f(u - t0, sg);
      }
      z *= 2 * window / steps;
      double ll = -double(t.size()) * std::log(z);
      for (double x : t) ll += std::log(std::max(1e-300, f(x - t0, sg)));
      return ll;
    };
    int kc = -kMax;
    double llc = -std::numeric_limits<double>::infinity();
    for (int k = -kMax; k <= kMax; k += coarse) {
      const double ll = loglik(k);
      if (ll > llc) llc = ll, kc = k;
    }
    for (int k = std::max(-kMax, kc - coarse + 1); k <= std::min(kMax, kc + coarse - 1); ++k) {
      const double ll = k == kc ? llc : loglik(k);
      if (ll > best_ll) best_ll = ll, best = 0.02 * k * sigma;
    }
  }
  return best;
}

}  // namespace

RimSquaring square_rims(std::span<const Vec3> points, std::span<const Vec3> outward, const std::vector<ThinWall>& walls,
                        const std::vector<int>& outline, const std::vector<int>& wall_of, double sigma, bool extend,
                        bool refine_edge, std::vector<int>& segment, std::vector<Primitive>& primitives) {
  RimSquaring out;
  if (outline.empty() || walls.empty() || wall_of.size() != outline.size()) return out;
  constexpr double pi = std::numbers::pi;
  std::vector<int> on_wall(points.size(), -1);
  for (std::size_t s = 0; s < outline.size(); ++s) on_wall[std::size_t(outline[s])] = wall_of[s];
  std::vector<std::vector<int>> members(primitives.size());
  for (std::size_t i = 0; i < points.size(); ++i)
    if (segment[i] >= 0) members[std::size_t(segment[i])].push_back(int(i));
  // Each rim in the wall's mid-plane, in a basis (u, v) of it.
  struct Rim {
    std::size_t k, w;
    bool curved;
    std::vector<Eigen::Vector2d> x, line;  // members; those the line is fitted to
    Eigen::Vector2d c, e, centre;          // line: a point, its normal; circle: centre, radius
    double r = 0;
  };
  auto basis = [&](std::size_t w, Vec3& u, Vec3& v) {
    const Vec3 n = walls[w].normal.normalized();
    u = (std::abs(n.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY()).cross(n).normalized();
    v = n.cross(u);
  };
  auto fit_line = [](const std::vector<Eigen::Vector2d>& x, Eigen::Vector2d& c, Eigen::Vector2d& e) {
    c = Eigen::Vector2d::Zero();
    for (const auto& q : x) c += q;
    c /= double(x.size());
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (const auto& q : x) cov += (q - c) * (q - c).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(cov / double(x.size()));
    e = es.eigenvectors().col(0);  // the line's normal (smallest eigenvalue)
    return es.eigenvalues();
  };
  std::vector<Rim> rims;
  for (std::size_t k = 0; k < primitives.size(); ++k) {
    const std::vector<int>& m = members[k];
    if (m.size() < 8) continue;
    std::vector<std::size_t> count(walls.size(), 0);
    for (int i : m)
      if (on_wall[std::size_t(i)] >= 0) ++count[std::size_t(on_wall[std::size_t(i)])];
    const std::size_t w = std::size_t(std::max_element(count.begin(), count.end()) - count.begin());
    if (2 * count[w] <= m.size()) continue;
    const Primitive& p = primitives[k];
    // A plane within 45° of the sheets is a piece of a sheet along the outline, not a rim.
    if (p.type == PrimitiveType::plane && std::abs(p.axis.dot(walls[w].normal)) > std::sqrt(0.5)) continue;
    Rim rim{.k = k, .w = w, .curved = false, .x = {}, .line = {}, .c = {}, .e = {}, .centre = {}, .r = 0};
    Vec3 u, v;
    basis(w, u, v);
    rim.x.resize(m.size());
    for (std::size_t s = 0; s < m.size(); ++s) {
      const Vec3 d = points[std::size_t(m[s])] - walls[w].mid;
      rim.x[s] = {d.dot(u), d.dot(v)};
    }
    const Eigen::Vector2d ev = fit_line(rim.x, rim.c, rim.e);
    const double line_rms = std::sqrt(std::max(0.0, ev(0)));
    const double extent = 2 * std::sqrt(std::max(0.0, ev(1))) * std::sqrt(3.0);
    // Kåsa's circle: x² + y² + D x + E y + F = 0 in least squares (centred on c for conditioning).
    Eigen::MatrixXd A(m.size(), 3);
    Eigen::VectorXd b(m.size());
    for (std::size_t s = 0; s < m.size(); ++s) {
      const Eigen::Vector2d q = rim.x[s] - rim.c;
      A.row(Eigen::Index(s)) << q.x(), q.y(), 1.0;
      b(Eigen::Index(s)) = -q.squaredNorm();
    }
    const Eigen::Vector3d sol = A.colPivHouseholderQr().solve(b);
    rim.centre = rim.c - 0.5 * sol.head<2>();
    const double r2 = 0.25 * sol.head<2>().squaredNorm() - sol(2);
    double circle_rms = std::numeric_limits<double>::infinity();
    rim.r = r2 > 0 ? std::sqrt(r2) : 0;
    if (rim.r > 0) {
      double s2 = 0;
      for (const auto& q : rim.x) s2 += std::pow((q - rim.centre).norm() - rim.r, 2);
      circle_rms = std::sqrt(s2 / double(m.size()));
    }
    // A slot's end (a half cylinder) fits a circle far better than a line; a straight rim fits a
    // circle of huge radius no better.
    rim.curved = p.type != PrimitiveType::plane && rim.r > 0 && rim.r < extent && circle_rms < 0.8 * line_rms;
    // And its outline directions are radial: a piece round a square corner of the outline (an L)
    // fits a circle too (thin_plate's corners, r 0.026–0.037 at 50k), but its directions are the
    // two sides' normals.
    std::vector<Eigen::Vector2d> o(m.size());
    for (std::size_t s = 0; s < m.size(); ++s) {
      const Vec3& w3 = outward[std::size_t(m[s])];
      o[s] = {w3.dot(u), w3.dot(v)};
      if (o[s].norm() > 0) o[s].normalize();
    }
    if (rim.curved) {
      std::size_t radial = 0;
      for (std::size_t s = 0; s < m.size(); ++s)
        radial += std::abs(o[s].dot((rim.x[s] - rim.centre).normalized())) > std::cos(25 * pi / 180);
      rim.curved = double(radial) >= 0.75 * double(m.size());
    }
    // A rim piece round a corner of the outline (two sides) fits a line between them, 6–10° off
    // either side (thin_plate, 50k, 0.5 %): the line is fitted to the members within 1.5σ of the
    // line through one member along its outline direction that holds the most, then to those within
    // 1.5σ of that fit.
    rim.line = rim.x;
    if (!rim.curved) {
      const double band = 1.5 * sigma;
      std::size_t best_count = 0, best_s = 0;
      for (std::size_t a = 0; a < m.size(); ++a) {
        if (o[a].squaredNorm() == 0) continue;
        std::size_t cnt = 0;
        for (std::size_t q = 0; q < m.size(); ++q) cnt += std::abs((rim.x[q] - rim.x[a]).dot(o[a])) < band;
        if (cnt > best_count) best_count = cnt, best_s = a;
      }
      if (best_count >= 8) {
        Eigen::Vector2d c0 = rim.x[best_s], e0 = o[best_s];
        for (int round = 0; round < 2; ++round) {
          std::vector<Eigen::Vector2d> in;
          for (const auto& q : rim.x)
            if (std::abs((q - c0).dot(e0)) < band) in.push_back(q);
          if (in.size() < 8) break;
          fit_line(in, c0, e0);
          rim.line = std::move(in);
          rim.c = c0;
          rim.e = e0;
        }
      }
    }
    // Then to every outline point of the wall within 3σ, then 1.5σ (twice), of that line whose
    // outline direction is within 30° of its normal: a side's pieces 10–20 δ long tilt by up to 10° on their own
    // (thin_plate, 50k, 0.5 %), the side's whole outline does not.
    if (!rim.curved && rim.line.size() >= 8) {
      for (int round = 0; round < 3; ++round) {
        const double band = (round == 0 ? 3.0 : 1.5) * sigma;  // the piece's own line may be tilted
        std::vector<Eigen::Vector2d> in;
        for (std::size_t s = 0; s < outline.size(); ++s) {
          if (std::size_t(wall_of[s]) != w) continue;
          const Vec3 d = points[std::size_t(outline[s])] - walls[w].mid;
          const Eigen::Vector2d y(d.dot(u), d.dot(v));
          const Vec3& w3 = outward[std::size_t(outline[s])];
          const Eigen::Vector2d oy = Eigen::Vector2d(w3.dot(u), w3.dot(v)).normalized();
          if (std::abs((y - rim.c).dot(rim.e)) < band && std::abs(oy.dot(rim.e)) > std::cos(30 * pi / 180))
            in.push_back(y);
        }
        if (in.size() < 8) break;
        fit_line(in, rim.c, rim.e);
        rim.line = std::move(in);
      }
    }
    rims.push_back(std::move(rim));
  }
  // Pieces of one straight rim (their lines within 12° and 2σ of each other) share one line fitted
  // to them all.
  std::vector<std::size_t> group(rims.size());
  for (std::size_t a = 0; a < rims.size(); ++a) group[a] = a;
  auto root = [&](std::size_t a) {
    while (group[a] != a) a = group[a] = group[group[a]];
    return a;
  };
  for (std::size_t a = 0; a < rims.size(); ++a)
    for (std::size_t b = a + 1; b < rims.size(); ++b) {
      const Rim &A = rims[a], &B = rims[b];
      if (A.w != B.w || A.curved || B.curved) continue;
      if (std::abs(A.e.dot(B.e)) < std::cos(12 * pi / 180)) continue;
      if (std::abs((B.c - A.c).dot(A.e)) > 2 * sigma || std::abs((A.c - B.c).dot(B.e)) > 2 * sigma) continue;
      group[root(b)] = root(a);
    }
  std::vector<std::vector<std::size_t>> groups(rims.size());
  for (std::size_t a = 0; a < rims.size(); ++a) groups[root(a)].push_back(a);
  std::vector<int> rim_wall(primitives.size(), -1);  // the wall of each squared segment
  for (const std::vector<std::size_t>& g : groups) {
    if (g.empty()) continue;
    Rim& R = rims[g.front()];
    const ThinWall& W = walls[R.w];
    Vec3 u, v;
    basis(R.w, u, v);
    const Vec3 n = W.normal.normalized();
    Eigen::Vector2d c = R.c, e = R.e;
    if (g.size() > 1) {
      // The pieces' lines hold the same outline points: the best supported one.
      std::size_t top = g.front();
      for (std::size_t a : g)
        if (rims[a].line.size() > rims[top].line.size()) top = a;
      c = rims[top].c;
      e = rims[top].e;
    }
    double r = R.r;
    if (refine_edge) {
      // The edge from every point of the wall near the rim, within the pieces' extent along it.
      const Eigen::Vector2d along(-e.y(), e.x());
      double lo = std::numeric_limits<double>::infinity(), hi = -lo, side = 0;
      for (std::size_t a : g)
        for (const Eigen::Vector2d& q : rims[a].line) lo = std::min(lo, (q - c).dot(along)), hi = std::max(hi, (q - c).dot(along));
      for (std::size_t a : g)
        for (std::size_t s = 0; s < rims[a].x.size(); ++s) {
          const Eigen::Vector2d& q = rims[a].x[s];
          if (R.curved) lo = std::min(lo, (q - c).dot(along)), hi = std::max(hi, (q - c).dot(along));
          // Outside = the side the outline directions point to.
          const Eigen::Vector2d gdir = R.curved ? Eigen::Vector2d((q - R.centre).normalized()) : e;
          side += (gdir.x() * u + gdir.y() * v).dot(outward[std::size_t(members[rims[a].k][s])]);
        }
      const double sgn = side >= 0 ? 1.0 : -1.0;
      const double window = 4 * 1.5 * sigma;
      std::vector<double> t;
      for (std::size_t i = 0; i < points.size(); ++i) {
        const Vec3 d = points[i] - W.mid;
        if (std::abs(d.dot(n)) > 0.5 * W.h + 3 * sigma) continue;
        const Eigen::Vector2d y(d.dot(u), d.dot(v));
        double ti;
        if (R.curved) {
          ti = (y - R.centre).norm() - r;
        } else {
          if ((y - c).dot(along) < lo || (y - c).dot(along) > hi) continue;
          ti = (y - c).dot(e);
        }
        if (std::abs(ti) < window) t.push_back(sgn * ti);
      }
      const double t0 = sgn * edge_offset(t, sigma, W.h, window);
      if (R.curved) r += t0;
      else c += t0 * e;
      out.refined += int(g.size());
    }
    for (std::size_t a : g) {
      Primitive q;
      Primitive& p = primitives[rims[a].k];
      if (R.curved) {
        q.type = PrimitiveType::cylinder;
        q.axis = n;
        q.origin = W.mid + R.centre.x() * u + R.centre.y() * v;
        q.radius = r;
      } else {
        q.type = PrimitiveType::plane;
        q.axis = (e.x() * u + e.y() * v).normalized();
        if (p.type == PrimitiveType::plane && q.axis.dot(p.axis) < 0) q.axis = -q.axis;
        q.origin = W.mid + c.x() * u + c.y() * v;
      }
      p = q;
      rim_wall[rims[a].k] = int(R.w);
      ++out.squared;
    }
  }
  // The greedy expansion on the outline leaves most of each rim in pieces too small to keep or in
  // the sheets (thin_plate, 50k, 0.5 %: 42 % of the rim points in a rim segment): an outline point
  // outside every rim segment joins the nearest squared rim of its wall within 2σ whose normal is
  // within 30° of its outline direction.
  if (extend && out.squared > 0) {
    std::vector<PreparedPrimitive> prepared;
    for (const Primitive& p : primitives) prepared.emplace_back(p);
    const double cos_max = std::cos(30 * pi / 180);
    for (std::size_t s = 0; s < outline.size(); ++s) {
      const std::size_t i = std::size_t(outline[s]);
      if (segment[i] >= 0 && rim_wall[std::size_t(segment[i])] >= 0) continue;
      int best = -1;
      double best_d = 2 * sigma;
      for (std::size_t k = 0; k < primitives.size(); ++k) {
        if (rim_wall[k] != wall_of[s]) continue;
        Vec3 nk;
        const double d = std::abs(prepared[k].distance(points[i], &nk));
        if (d < best_d && std::abs(nk.dot(outward[i])) > cos_max) best = int(k), best_d = d;
      }
      if (best >= 0) segment[i] = best, ++out.extended;
    }
  }
  return out;
}

}  // namespace primrecon::seg
