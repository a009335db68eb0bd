// SPDX-License-Identifier: GPL-3.0-or-later
// split_creases (departure, docs/method.md "Stage 2", "Narrow faces"): a curved patch that holds two
// faces meeting at a crease (stepped_shaft's shoulder plane and its 45° chamfer fitted as one wide
// cone) is split in two when the two primitives explain its points better than one by more than a
// patch's prior. The new boundary's edges are not charged: E_edge is there against rough and
// arbitrary boundaries, and a boundary along which two primitives meet at an angle well above the
// normal noise is neither; charging it makes every face narrower than ~6σ cheaper to merge.
#include "segmentation/chromosome.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <tuple>
#include <utility>

namespace primrecon::seg {

namespace {

// The total-least-squares line through 2-D points (a profile: height along an axis, distance from
// it): their mean and the covariance's principal direction.
std::pair<Eigen::Vector2d, Eigen::Vector2d> principal_line(const std::vector<Eigen::Vector2d>& q) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& x : q) mean += x;
  mean /= double(q.size());
  Eigen::Matrix2d C = Eigen::Matrix2d::Zero();
  for (const auto& x : q) C += (x - mean) * (x - mean).transpose();
  return {mean, Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(C).eigenvectors().col(1)};
}

struct Split {
  double delta = 0;              // E_fit change without the new boundary's edges (noise points)
  std::vector<int> band;         // members that leave for the new patch
  std::vector<int> rest;         // members that stay
  const Primitive* axis = nullptr;  // the axis both parts were fitted about (null: free fits)
  Fit band_fit, rest_fit;
  double band_cost = 0, rest_cost = 0;
};

double cost_of(const Problem& pb, const std::vector<int>& members, const PreparedPrimitive& prim) {
  double c = 0;
  for (int i : members) c += pb.rho(i, prim);
  return c;
}

// Σ min((d/σ)², T): ρ without its normal term. Stage-1 normals blend the faces for a few σ each
// side of a crease, and across a band 5–7σ wide that bias is systematic: on the shoulder built in
// code ρ prefers a 77° cone to the annulus's plane and a 40° cone to the 45° chamfer.
double distance_cost(const Problem& pb, const std::vector<int>& members, const PreparedPrimitive& prim) {
  double c = 0;
  for (int i : members) {
    const double d = prim.distance(pb.points[std::size_t(i)]) / pb.sigma;
    c += std::min(d * d, pb.truncation);
  }
  return c;
}

double median_of(std::vector<double> v) {
  const auto mid = v.begin() + std::ptrdiff_t(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

}  // namespace

// The members' profile (h along the axis, r from it) is fitted by a line, on the members within
// 3σ of the first line a second time; a line is a plane normal to the axis, a cylinder or a cone
// about it. Each type's one or two profile parameters then minimise distance_cost (positions only,
// see there) by a compass search from the line, and the plane or cylinder (one parameter) is kept
// over the cone (two) unless the cone lowers that cost by more than the fit's complexity margin.
Fit fit_coaxial(const Problem& pb, const std::vector<int>& members, const Vec3& origin, const Vec3& axis) {
  Fit out;
  if (members.size() < 8) return out;
  const Vec3 a = axis.normalized();
  std::vector<double> h(members.size()), r(members.size());
  Vec3 centroid = Vec3::Zero();
  double facing = 0;  // which way the members' normals point along the axis (the plane's side)
  for (std::size_t s = 0; s < members.size(); ++s) {
    const Vec3& x = pb.points[std::size_t(members[s])];
    const Vec3 d = x - origin;
    h[s] = d.dot(a);
    r[s] = (d - h[s] * a).norm();
    centroid += x;
    facing += pb.normals[std::size_t(members[s])].dot(a);
  }
  centroid /= double(members.size());
  // Total least squares line through the profile points with |distance| < limit (all when infinite).
  auto line = [&](const Eigen::Vector2d* c0, const Eigen::Vector2d* d0, Eigen::Vector2d& c, Eigen::Vector2d& d) {
    const double limit = 3 * pb.sigma;
    auto keep = [&](std::size_t s) {
      if (!c0) return true;
      const Eigen::Vector2d q(h[s] - c0->x(), r[s] - c0->y());
      return std::abs(q.x() * d0->y() - q.y() * d0->x()) < limit;
    };
    std::vector<Eigen::Vector2d> kept;
    for (std::size_t s = 0; s < h.size(); ++s)
      if (keep(s)) kept.emplace_back(h[s], r[s]);
    if (kept.size() < 8) return false;
    std::tie(c, d) = principal_line(kept);
    d.normalize();
    return d.allFinite();
  };
  Eigen::Vector2d c1, d1, c, d;
  if (!line(nullptr, nullptr, c1, d1) || !line(&c1, &d1, c, d)) return out;
  if (d.y() < 0) d = -d;  // r grows along d

  const double min_angle = pb.fit.min_cone_angle * std::numbers::pi / 180;
  Box3 box;
  for (int i : members) box.extend(pb.points[std::size_t(i)]);
  const double far = pb.fit.max_radius * box.extent().norm();  // a farther apex: degenerate, as in fit.cpp
  auto make = [&](PrimitiveType type, double x, double y, Primitive& q) {
    q = Primitive{};
    q.type = type;
    if (type == PrimitiveType::plane) {
      q.origin = origin + x * a;
      q.axis = facing < 0 ? Vec3(-a) : a;
      return true;
    }
    if (type == PrimitiveType::cylinder) {
      q.origin = origin + (centroid - origin).dot(a) * a;
      q.axis = a;
      q.radius = x;
      return x > 0;
    }
    // Cone: the profile line through c + y·(−sin x, cos x) with direction (cos x, sin x), r growing.
    const double dh = std::cos(x), dr = std::sin(x);
    const double angle = std::atan2(dr, std::abs(dh));
    if (!(dr > 0 && angle > min_angle && angle < std::numbers::pi / 2 - min_angle)) return false;
    const double h0 = c.x() - y * dr, r0 = c.y() + y * dh;
    q.axis = dh > 0 ? a : Vec3(-a);
    q.origin = origin + (h0 - r0 * dh / dr) * a;
    q.angle = angle;
    return (q.origin - centroid).norm() < far;
  };
  auto objective = [&](PrimitiveType type, double x, double y) {
    Primitive q;
    if (!make(type, x, y, q)) return std::numeric_limits<double>::infinity();
    return distance_cost(pb, members, PreparedPrimitive(q));
  };
  // Compass search on (x, y) from the start with steps (sx, sy), halved down to 1/64 (sy = 0: 1-D).
  auto search = [&](PrimitiveType type, double x, double y, double sx, double sy) {
    double f = objective(type, x, y);
    for (int halvings = 0; halvings < 6;) {
      bool better = false;
      for (const auto& [ex, ey] : {std::pair{1.0, 0.0}, {-1.0, 0.0}, {0.0, 1.0}, {0.0, -1.0}}) {
        if (ey != 0 && sy == 0) continue;
        const double g = objective(type, x + ex * sx, y + ey * sy);
        if (g < f) f = g, x += ex * sx, y += ey * sy, better = true;
      }
      if (!better) sx *= 0.5, sy *= 0.5, ++halvings;
    }
    return std::pair{x, y};
  };
  std::vector<Primitive> candidates;  // simplest first
  Primitive q;
  const auto [hp, unused_p] = search(PrimitiveType::plane, median_of(h), 0, pb.sigma, 0);
  make(PrimitiveType::plane, hp, 0, q);
  candidates.push_back(q);
  const auto [rc, unused_c] = search(PrimitiveType::cylinder, median_of(r), 0, pb.sigma, 0);
  if (make(PrimitiveType::cylinder, rc, 0, q)) candidates.push_back(q);
  const double phi0 = std::atan2(d.y(), d.x());
  const auto [phi, off] = search(PrimitiveType::cone, phi0, 0, 4 * std::numbers::pi / 180, pb.sigma);
  if (make(PrimitiveType::cone, phi, off, q)) candidates.push_back(q);
  std::vector<double> cost;
  for (const Primitive& p : candidates) cost.push_back(distance_cost(pb, members, PreparedPrimitive(p)));
  // The plane or cylinder (one parameter) unless the cone (two) is better by the fit's margin.
  std::size_t best = 0;
  for (std::size_t t = 1; t < candidates.size(); ++t) {
    const bool cone = candidates[t].type == PrimitiveType::cone;
    if (cone ? cost[t] * (1 + pb.fit.margin) < cost[best] : cost[t] < cost[best]) best = t;
  }
  const FitData data{pb.points, pb.normals, &members};
  out = evaluate_fit(data, candidates[best]);
  out.valid = std::isfinite(out.rms);
  return out;
}

namespace {

// Mean angle (radians) between the two primitives' normals at the points of either part that
// have a graph neighbour in the other: the crease the split claims.
double crease_angle(const Problem& pb, const std::vector<int>& members, const std::vector<char>& side,
                    const std::vector<int>& slot, const PreparedPrimitive& a, const PreparedPrimitive& b, int label,
                    const Chromosome& ch) {
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t s = 0; s < members.size(); ++s) {
    const int i = members[s];
    bool border = false;
    for (int j : pb.graph.neighbors(std::size_t(i)))
      border |= ch.label[std::size_t(j)] == label && side[std::size_t(slot[std::size_t(j)])] != side[s];
    if (!border) continue;
    Vec3 na, nb;
    a.distance(pb.points[std::size_t(i)], &na);
    b.distance(pb.points[std::size_t(i)], &nb);
    sum += std::acos(std::min(1.0, std::abs(na.dot(nb))));
    ++n;
  }
  return n ? sum / double(n) : 0.0;
}

// The two-segment profile of the members about `axis`: points ordered along the profile's
// principal direction, cut where two total-least-squares lines leave the least squared distance
// (both sides ≥ m points); false where that cut is at either end of the range (the best cut wants
// a side smaller than m). side[s] = 1 for the smaller side. A shoulder's annulus and chamfer are
// two segments of the turned part's profile, and the order along it is what the noise (across the
// profile) disturbs least; a band grown a few rings from a neighbour is not where their crease is.
bool profile_breakpoint(const Problem& pb, const std::vector<int>& mem, const Primitive& axis, std::size_t m,
                        std::vector<char>& side) {
  const std::size_t n = mem.size();
  if (n < 2 * m) return false;
  const Vec3 a = axis.axis.normalized();
  std::vector<Eigen::Vector2d> q(n);
  for (std::size_t s = 0; s < n; ++s) {
    const Vec3 d = pb.points[std::size_t(mem[s])] - axis.origin;
    const double h = d.dot(a);
    q[s] = Eigen::Vector2d(h, (d - h * a).norm());
  }
  const auto [mean, e] = principal_line(q);
  std::vector<std::size_t> order(n);
  for (std::size_t s = 0; s < n; ++s) order[s] = s;
  std::sort(order.begin(), order.end(), [&](std::size_t i, std::size_t j) {
    const double ti = (q[i] - mean).dot(e), tj = (q[j] - mean).dot(e);
    return ti < tj || (ti == tj && i < j);
  });
  // Prefix moments (centred on the mean for conditioning): count, Σx, Σy, Σxx, Σyy, Σxy.
  using M = Eigen::Matrix<double, 6, 1>;
  std::vector<M> pre(n + 1, M::Zero());
  for (std::size_t t = 0; t < n; ++t) {
    const Eigen::Vector2d x = q[order[t]] - mean;
    M v;
    v << 1, x.x(), x.y(), x.x() * x.x(), x.y() * x.y(), x.x() * x.y();
    pre[t + 1] = pre[t] + v;
  }
  auto residual = [](const M& v) {  // least eigenvalue of the scatter matrix
    const double c = v[0], sxx = v[3] - v[1] * v[1] / c, syy = v[4] - v[2] * v[2] / c, sxy = v[5] - v[1] * v[2] / c;
    const double tr = sxx + syy, det = sxx * syy - sxy * sxy;
    return 0.5 * tr - std::sqrt(std::max(0.0, 0.25 * tr * tr - det));
  };
  double best = std::numeric_limits<double>::infinity();
  std::size_t cut = 0;
  for (std::size_t t = m; t + m <= n; ++t) {
    const double r = residual(pre[t]) + residual(pre[n] - pre[t]);
    if (r < best) best = r, cut = t;
  }
  if (!std::isfinite(best) || cut == m || cut + m == n) return false;
  side.assign(n, 0);
  const bool first_small = 2 * cut <= n;
  for (std::size_t t = 0; t < n; ++t) side[order[t]] = (t < cut) == first_small;
  return true;
}

// Patch `k` split from the band of `rings` graph rings along its border with patch `seed`, then
// alternating refits and likelier-primitive assignment. Returns false when a part gets too small
// or a fit fails. With `axis`, the parts are the two sides of profile_breakpoint, fitted about the
// axis (fit_coaxial), and not reassigned.
bool try_split(const Problem& pb, const Chromosome& ch, int k, int seed, int rings, std::vector<int>& slot,
               Split& out, const Primitive* axis = nullptr) {
  const Patch& p = ch.patches[std::size_t(k)];
  const std::vector<int>& mem = p.members;
  const std::size_t m = std::size_t(std::max(2 * pb.min_size, 24));
  for (std::size_t s = 0; s < mem.size(); ++s) slot[std::size_t(mem[s])] = int(s);
  std::vector<int> depth(mem.size(), -1), queue;
  for (std::size_t s = 0; s < mem.size(); ++s)
    for (int j : pb.graph.neighbors(std::size_t(mem[s])))
      if (ch.label[std::size_t(j)] == seed) {
        depth[s] = 0;
        queue.push_back(int(s));
        break;
      }
  for (std::size_t h = 0; h < queue.size(); ++h) {
    const int s = queue[h];
    if (depth[std::size_t(s)] + 1 >= rings) continue;
    for (int j : pb.graph.neighbors(std::size_t(mem[std::size_t(s)])))
      if (ch.label[std::size_t(j)] == k && depth[std::size_t(slot[std::size_t(j)])] < 0)
        depth[std::size_t(slot[std::size_t(j)])] = depth[std::size_t(s)] + 1, queue.push_back(slot[std::size_t(j)]);
  }
  std::vector<char> side(mem.size());
  for (std::size_t s = 0; s < mem.size(); ++s) side[s] = depth[s] >= 0;
  // Both coaxial parts hold at least a tenth of the patch: the faces a crease split looks for are
  // comparable (a chamfer and its annulus or disc), while the best cut of one face's profile is at
  // its end, the sliver where the stage-1 normals blend it with the next face, and a coaxial line
  // fits that as a cone steep enough for the crease test (cone_cylinder's cylinder at 50k: 2 %).
  // A best cut at the tenth itself is that sliver widened to the limit, not a crease between two
  // faces (anchor_dense at 1 %: a 45° cone split 267 : 2,412, a 75° cone at its end, and the
  // mesh's self-intersecting pairs 79 -> 466); cone_cylinder's top disc and cone at 1 % cut
  // 306 : 392 though the best cut of all is a sliver.
  if (axis && !profile_breakpoint(pb, mem, *axis, std::max(m, mem.size() / 10), side)) return false;
  std::vector<int> band, rest;
  Fit fb, fr;
  for (int round = 0; round < 4; ++round) {
    band.clear();
    rest.clear();
    for (std::size_t s = 0; s < mem.size(); ++s) (side[s] ? band : rest).push_back(mem[s]);
    if (band.size() < m || rest.size() < m) return false;
    // The first round chooses the types; later rounds refine them on the reassigned points.
    if (axis) {
      fb = fit_coaxial(pb, band, axis->origin, axis->axis);
      fr = fit_coaxial(pb, rest, axis->origin, axis->axis);
    } else {
      fb = fit_patch(pb, band, round ? &fb.primitive : nullptr);
      fr = fit_patch(pb, rest, round ? &fr.primitive : nullptr);
    }
    if (!fb.valid || !fr.valid) return false;
    // Coaxial parts keep the breakpoint's partition: within a few σ of the crease either line is
    // as near, and reassigning by distance hands each part the other's points whose noise
    // points its way, which tilts a 5–7σ band by 8° (shoulder built in code: 53° for 45°).
    if (round == 3 || axis) break;
    const PreparedPrimitive on_band(fb.primitive), on_rest(fr.primitive);
    bool moved = false;
    for (std::size_t s = 0; s < mem.size(); ++s) {
      const double rb = pb.rho(mem[s], on_band), rr = pb.rho(mem[s], on_rest);
      const char want = rb < rr ? 1 : rr < rb ? 0 : side[s];
      moved |= want != side[s];
      side[s] = want;
    }
    if (!moved) {
      band.clear();
      rest.clear();
      for (std::size_t s = 0; s < mem.size(); ++s) (side[s] ? band : rest).push_back(mem[s]);
      break;
    }
  }
  if (band.size() < m || rest.size() < m) return false;
  const PreparedPrimitive a(fb.primitive), b(fr.primitive);
  out.band_cost = cost_of(pb, band, a);
  out.rest_cost = cost_of(pb, rest, b);
  const double T = pb.truncation;
  // Coaxial splits too are tested on E_fit (ρ), though fitted on positions: tested on positions
  // alone they pass on true faces (50k, 0.5 %: hex_nut EF1 0.699 -> 0.637, pipe_tee 0.818 -> 0.771),
  // while on ρ they still pass on stepped_shaft at 50k (not at 20k: -20 noise points, 24 needed).
  out.delta = pb.w_error * (out.band_cost + out.rest_cost - p.cost) / T +
              pb.w_prior * (pb.patch_cost + pb.size_term(band.size()) + pb.size_term(rest.size()) -
                            pb.size_term(mem.size()));
  // The new boundary is not charged; instead the split must save crease_margin more patches'
  // priors: two free fits of one face's halves exploit local biases and gain a few noise points
  // wherever they are tried.
  if (!(out.delta < -pb.w_prior * pb.crease_margin * pb.patch_cost)) return false;
  if (crease_angle(pb, mem, side, slot, a, b, k, ch) < pb.crease) return false;
  out.band = std::move(band);
  out.rest = std::move(rest);
  out.band_fit = fb;
  out.rest_fit = fr;
  return true;
}

}  // namespace

int split_creases(const Problem& pb, Chromosome& ch, int rings, std::vector<CoaxialPiece>* pieces) {
  if (!(pb.crease > 0)) return 0;
  int splits = 0;
  std::vector<int> slot(pb.size(), 0);
  std::vector<char> coaxial_piece(pb.size(), 0);
  for (int pass = 0; pass < 2; ++pass) {
    refresh(pb, ch);
    const std::size_t K = ch.patches.size();
    const auto pairs = adjacent_pairs(pb, ch);
    std::vector<std::vector<int>> seeds(K);  // neighbours by shared edges, most first
    for (const auto& [ab, count] : pairs) {
      if (count < 4) continue;
      seeds[std::size_t(ab.first)].push_back(ab.second);
      seeds[std::size_t(ab.second)].push_back(ab.first);
    }
    bool split = false;
    for (std::size_t k = 0; k < K; ++k) {
      const Patch& p = ch.patches[k];
      if (!pb.crease_planes && p.prim.primitive().type == PrimitiveType::plane) continue;
      // The pieces of a coaxial split are the faces: not split again.
      if (std::count_if(p.members.begin(), p.members.end(), [&](int i) { return coaxial_piece[std::size_t(i)] != 0; }) * 2 >
          std::ptrdiff_t(p.members.size()))
        continue;
      if (p.members.size() < std::size_t(4 * std::max(2 * pb.min_size, 24))) continue;
      const std::size_t S = std::min<std::size_t>(3, seeds[k].size());
      // Axes of revolution the pieces may share: the patch's own and its neighbours' (cylinders
      // and cones), copied before any split adds a patch.
      std::vector<Primitive> axes;
      if (pb.crease_coaxial) {
        auto turned = [](const Primitive& q) { return q.type == PrimitiveType::cylinder || q.type == PrimitiveType::cone; };
        if (turned(p.prim.primitive())) axes.push_back(p.prim.primitive());
        for (std::size_t s = 0; s < S; ++s)
          if (turned(ch.patches[std::size_t(seeds[k][s])].prim.primitive()))
            axes.push_back(ch.patches[std::size_t(seeds[k][s])].prim.primitive());
      }
      // No free split where no axis is: ga7's free fits of a crease's two sides follow the blended
      // normals, and on a part without one they split a face for a few noise points (screw at 1 %:
      // its head's sphere into a tilted cylinder and a sphere, and the mesh then leaves a hole).
      if (pb.crease_coaxial && axes.empty()) continue;
      Split best, best_coaxial;
      for (std::size_t s = 0; s < S; ++s) {
        Split t;
        if (axes.empty() && try_split(pb, ch, int(k), seeds[k][s], rings, slot, t) && t.delta < best.delta)
          best = std::move(t);
        for (const Primitive& ax : s ? std::vector<Primitive>{} : axes) {  // the seed does not matter
          Split c;
          const bool ok = try_split(pb, ch, int(k), seeds[k][s], rings, slot, c, &ax);
          if (ok && c.delta < best_coaxial.delta) {
            best_coaxial = std::move(c);
            best_coaxial.axis = &ax;
          }
        }
      }
      // Where an axis is there, only coaxial splits: a free split of a turned part's narrow faces
      // explains the points better (each point on the nearer part: stepped_shaft's shoulder at 50k,
      // 233 against 304 noise points) by tilting the chamfer with the normals' blending (70° for 45°),
      // and the mesh's edges follow the primitives.
      if (!axes.empty()) best = std::move(best_coaxial);
      if (best.band.empty()) continue;
      if (best.axis)
        for (int i : p.members) coaxial_piece[std::size_t(i)] = 1;
      if (pieces && best.axis)
        for (const std::vector<int>* part : {&best.band, &best.rest})
          pieces->push_back({(part == &best.band ? best.band_fit : best.rest_fit).primitive, *part});
      const int c = int(ch.patches.size());
      ch.patches.emplace_back();
      for (int i : best.band) ch.set(i, c);
      auto install = [&](Patch& q, const Fit& f, double cost) {
        q.prim = PreparedPrimitive(f.primitive);
        q.cost = cost;
        q.dirty = false;
        q.cost_valid = true;
      };
      install(ch.patches[std::size_t(c)], best.band_fit, best.band_cost);
      install(ch.patches[k], best.rest_fit, best.rest_cost);
      ch.patches[std::size_t(c)].fitted_size = best.band.size();
      ch.patches[k].fitted_size = ch.patches[k].members.size() - best.band.size();
      split = true;
      ++splits;
    }
    if (!split) break;
  }
  refresh(pb, ch);
  return splits;
}

int keep_coaxial(const Problem& pb, Chromosome& ch, const std::vector<CoaxialPiece>& pieces) {
  int kept = 0;
  // The patch holding most of each piece (pieces come in pairs: band, rest).
  std::vector<int> at(pieces.size(), -1);
  for (std::size_t k = 0; k < pieces.size(); ++k) {
    const CoaxialPiece& piece = pieces[k];
    // The patch that holds most of the piece now (the boundary sweeps moved some of its points).
    std::vector<int> votes(ch.patches.size(), 0);
    for (int i : piece.members)
      if (ch.label[std::size_t(i)] >= 0) ++votes[std::size_t(ch.label[std::size_t(i)])];
    const int l = int(std::max_element(votes.begin(), votes.end()) - votes.begin());
    if (!votes.empty() && 2 * votes[std::size_t(l)] >= int(piece.members.size())) at[k] = l;
  }
  auto nearest_cost = [&](const std::vector<int>& pts, const PreparedPrimitive& a, const PreparedPrimitive* b) {
    double c = 0;
    for (int i : pts) {
      const Vec3& x = pb.points[std::size_t(i)];
      const double da = a.distance(x) / pb.sigma, db = b ? b->distance(x) / pb.sigma : da;
      c += std::min({da * da, db * db, pb.truncation});
    }
    return c;
  };
  for (std::size_t k = 0; k + 1 < pieces.size(); k += 2) {
    // Both parts at once get their primitives from the split back (not refitted: the boundary
    // sweeps, on ρ, gave each part the other's points whose blended normals point its way, and a
    // refit tilts a 5–7σ band again), compared with the current pair on the points' positions,
    // each point on the nearer primitive, as the split chose.
    const bool pair = at[k] >= 0 && at[k + 1] >= 0 && at[k] != at[k + 1];
    std::vector<int> labels;
    for (std::size_t j : {k, k + 1})
      if (at[j] >= 0 && (j == k || pair)) labels.push_back(at[j]);
    if (labels.empty()) continue;
    std::vector<Primitive> fits;
    std::vector<int> all;
    for (std::size_t t = 0; t < labels.size(); ++t) {
      fits.push_back(pieces[labels.size() == 2 ? k + t : (at[k] >= 0 ? k : k + 1)].primitive);
      const Patch& q = ch.patches[std::size_t(labels[t])];
      all.insert(all.end(), q.members.begin(), q.members.end());
    }
    const PreparedPrimitive na(fits[0]), nb(fits.back());
    const Patch& qa = ch.patches[std::size_t(labels[0])];
    const Patch& qb = ch.patches[std::size_t(labels.back())];
    const double now = nearest_cost(all, qa.prim, pair ? &qb.prim : nullptr);
    const double coaxial = nearest_cost(all, na, pair ? &nb : nullptr);
    if (!(coaxial <= now + double(labels.size()) * pb.truncation * pb.w_prior * pb.patch_cost)) continue;
    for (std::size_t t = 0; t < labels.size(); ++t) {
      Patch& q = ch.patches[std::size_t(labels[t])];
      q.prim = PreparedPrimitive(fits[t]);
      q.cost = cost_of(pb, q.members, q.prim);
      q.cost_valid = true;
      q.dirty = false;
      ++kept;
    }
  }
  if (kept) ch.energy = energy(pb, ch);
  return kept;
}

}  // namespace primrecon::seg
