// SPDX-License-Identifier: GPL-3.0-or-later
// square_rims (departure, docs/method.md "Stage 2", "Thin-wall rims"): the rim segments of a thin
// wall, refitted in the wall's mid-plane as lines or circles and moved onto the footprint's edge.
#include "segmentation/chromosome.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

namespace primrecon::seg {

namespace {

constexpr double pi = std::numbers::pi;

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
  // best: a quarter of the full grid's cost, and the same edges (thin_plate, 50k, 0.5 %: stage 2
  // 2.8 -> 2.1 s, the mesh md5-identical).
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

// A rim segment in its wall's mid-plane, in the basis (u, v) of that plane.
struct Rim {
  std::size_t k, w;
  bool curved;
  std::vector<Eigen::Vector2d> x, line;  // members; those the line is fitted to
  Eigen::Vector2d c, e, centre;          // line: a point, its normal; circle: centre, radius
  double r = 0;
};

struct Basis {
  Vec3 u, v;
  Eigen::Vector2d operator()(const Vec3& d) const { return {d.dot(u), d.dot(v)}; }
};

Basis basis_of(const ThinWall& wall) {
  const Vec3 n = wall.normal.normalized();
  const Vec3 u = (std::abs(n.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY()).cross(n).normalized();
  return {u, n.cross(u)};
}

// The least-squares line through x (a point c, its normal e); returns the covariance eigenvalues.
Eigen::Vector2d fit_line(const std::vector<Eigen::Vector2d>& x, Eigen::Vector2d& c, Eigen::Vector2d& e) {
  c = Eigen::Vector2d::Zero();
  for (const auto& q : x) c += q;
  c /= double(x.size());
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const auto& q : x) cov += (q - c) * (q - c).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(cov / double(x.size()));
  e = es.eigenvectors().col(0);  // the line's normal (smallest eigenvalue)
  return es.eigenvalues();
}

// Kåsa's circle: x² + y² + D x + E y + F = 0 in least squares (centred on c for conditioning).
// Sets rim.centre and rim.r (0 if none); returns the RMS distance to the circle (∞ if none).
double fit_circle(Rim& rim) {
  const std::size_t m = rim.x.size();
  Eigen::MatrixXd A(m, 3);
  Eigen::VectorXd b(m);
  for (std::size_t s = 0; s < m; ++s) {
    const Eigen::Vector2d q = rim.x[s] - rim.c;
    A.row(Eigen::Index(s)) << q.x(), q.y(), 1.0;
    b(Eigen::Index(s)) = -q.squaredNorm();
  }
  const Eigen::Vector3d sol = A.colPivHouseholderQr().solve(b);
  rim.centre = rim.c - 0.5 * sol.head<2>();
  const double r2 = 0.25 * sol.head<2>().squaredNorm() - sol(2);
  rim.r = r2 > 0 ? std::sqrt(r2) : 0;
  if (!(rim.r > 0)) return std::numeric_limits<double>::infinity();
  double s2 = 0;
  for (const auto& q : rim.x) s2 += std::pow((q - rim.centre).norm() - rim.r, 2);
  return std::sqrt(s2 / double(m));
}

// A rim piece round a corner of the outline (two sides) fits a line between them, 6–10° off
// either side (thin_plate, 50k, 0.5 %): the line is fitted to the members within 1.5σ of the
// line through one member along its outline direction that holds the most, then to those within
// 1.5σ of that fit. `o`: the members' outline directions in the plane.
void fit_side_line(Rim& rim, const std::vector<Eigen::Vector2d>& o, double sigma) {
  const std::size_t m = rim.x.size();
  const double band = 1.5 * sigma;
  std::size_t best_count = 0, best_s = 0;
  for (std::size_t a = 0; a < m; ++a) {
    if (o[a].squaredNorm() == 0) continue;
    std::size_t cnt = 0;
    for (std::size_t q = 0; q < m; ++q) cnt += std::abs((rim.x[q] - rim.x[a]).dot(o[a])) < band;
    if (cnt > best_count) best_count = cnt, best_s = a;
  }
  if (best_count < 8) return;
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

// Then to every outline point of the wall within 3σ, then 1.5σ (twice), of that line whose
// outline direction is within 30° of its normal: a side's pieces 10–20 δ long tilt by up to 10° on
// their own (thin_plate, 50k, 0.5 %), the side's whole outline does not.
void fit_to_outline(Rim& rim, std::span<const Vec3> points, std::span<const Vec3> outward, const ThinWall& wall,
                    const Basis& b, const std::vector<int>& outline, const std::vector<int>& wall_of, double sigma) {
  for (int round = 0; round < 3; ++round) {
    const double band = (round == 0 ? 3.0 : 1.5) * sigma;  // the piece's own line may be tilted
    std::vector<Eigen::Vector2d> in;
    for (std::size_t s = 0; s < outline.size(); ++s) {
      if (std::size_t(wall_of[s]) != rim.w) continue;
      const Eigen::Vector2d y = b(points[std::size_t(outline[s])] - wall.mid);
      const Eigen::Vector2d oy = b(outward[std::size_t(outline[s])]).normalized();
      if (std::abs((y - rim.c).dot(rim.e)) < band && std::abs(oy.dot(rim.e)) > std::cos(30 * pi / 180)) in.push_back(y);
    }
    if (in.size() < 8) break;
    fit_line(in, rim.c, rim.e);
    rim.line = std::move(in);
  }
}

// Segment k as a rim of wall w (its members `m`): a line, or a circle where the primitive was curved
// and a circle fits better. None for a plane within 45° of the sheets (a piece of a sheet).
std::optional<Rim> fit_rim(std::span<const Vec3> points, std::span<const Vec3> outward, const ThinWall& wall,
                           const std::vector<int>& outline, const std::vector<int>& wall_of, std::size_t k,
                           std::size_t w, const Primitive& p, const std::vector<int>& m, double sigma) {
  if (p.type == PrimitiveType::plane && std::abs(p.axis.dot(wall.normal)) > std::sqrt(0.5)) return std::nullopt;
  Rim rim{.k = k, .w = w, .curved = false, .x = {}, .line = {}, .c = {}, .e = {}, .centre = {}, .r = 0};
  const Basis b = basis_of(wall);
  rim.x.resize(m.size());
  for (std::size_t s = 0; s < m.size(); ++s) rim.x[s] = b(points[std::size_t(m[s])] - wall.mid);
  const Eigen::Vector2d ev = fit_line(rim.x, rim.c, rim.e);
  const double line_rms = std::sqrt(std::max(0.0, ev(0)));
  const double extent = 2 * std::sqrt(std::max(0.0, ev(1))) * std::sqrt(3.0);
  const double circle_rms = fit_circle(rim);
  // A slot's end (a half cylinder) fits a circle far better than a line; a straight rim fits a
  // circle of huge radius no better.
  rim.curved = p.type != PrimitiveType::plane && rim.r > 0 && rim.r < extent && circle_rms < 0.8 * line_rms;
  // And its outline directions are radial: a piece round a square corner of the outline (an L)
  // fits a circle too (thin_plate's corners, r 0.026–0.037 at 50k), but its directions are the
  // two sides' normals.
  std::vector<Eigen::Vector2d> o(m.size());
  for (std::size_t s = 0; s < m.size(); ++s) {
    o[s] = b(outward[std::size_t(m[s])]);
    if (o[s].norm() > 0) o[s].normalize();
  }
  if (rim.curved) {
    std::size_t radial = 0;
    for (std::size_t s = 0; s < m.size(); ++s)
      radial += std::abs(o[s].dot((rim.x[s] - rim.centre).normalized())) > std::cos(25 * pi / 180);
    rim.curved = double(radial) >= 0.75 * double(m.size());
  }
  rim.line = rim.x;
  if (!rim.curved) fit_side_line(rim, o, sigma);
  if (!rim.curved && rim.line.size() >= 8) fit_to_outline(rim, points, outward, wall, b, outline, wall_of, sigma);
  return rim;
}

// Pieces of one straight rim (their lines within 12° and 2σ of each other), by union-find; each
// group in ascending order of its pieces.
std::vector<std::vector<std::size_t>> group_rims(const std::vector<Rim>& rims, double sigma) {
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
  std::erase_if(groups, [](const auto& g) { return g.empty(); });
  return groups;
}

// The offset along the rim's normal (a line's) or radius (a circle's) that puts it on the
// footprint's edge, from every point of the wall near it, within the pieces' extent along it.
double edge_shift(std::span<const Vec3> points, std::span<const Vec3> outward, const ThinWall& W, const Basis& b,
                  const std::vector<Rim>& rims, const std::vector<std::size_t>& g,
                  const std::vector<std::vector<int>>& members, const Eigen::Vector2d& c, const Eigen::Vector2d& e,
                  double r, double sigma) {
  const Rim& R = rims[g.front()];
  const Vec3 n = W.normal.normalized();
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
      side += (gdir.x() * b.u + gdir.y() * b.v).dot(outward[std::size_t(members[rims[a].k][s])]);
    }
  const double sgn = side >= 0 ? 1.0 : -1.0;
  const double window = 4 * 1.5 * sigma;
  std::vector<double> t;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Vec3 d = points[i] - W.mid;
    if (std::abs(d.dot(n)) > 0.5 * W.h + 3 * sigma) continue;
    const Eigen::Vector2d y = b(d);
    double ti;
    if (R.curved) {
      ti = (y - R.centre).norm() - r;
    } else {
      if ((y - c).dot(along) < lo || (y - c).dot(along) > hi) continue;
      ti = (y - c).dot(e);
    }
    if (std::abs(ti) < window) t.push_back(sgn * ti);
  }
  return sgn * edge_offset(t, sigma, W.h, window);
}

// The greedy expansion on the outline leaves most of each rim in pieces too small to keep or in
// the sheets (thin_plate, 50k, 0.5 %: 42 % of the rim points in a rim segment): an outline point
// outside every rim segment joins the nearest squared rim of its wall within 2σ whose normal is
// within 30° of its outline direction. Returns the points relabelled.
int extend_rims(std::span<const Vec3> points, std::span<const Vec3> outward, const std::vector<int>& outline,
                const std::vector<int>& wall_of, const std::vector<int>& rim_wall, double sigma,
                const std::vector<Primitive>& primitives, std::vector<int>& segment) {
  std::vector<PreparedPrimitive> prepared;
  for (const Primitive& p : primitives) prepared.emplace_back(p);
  const double cos_max = std::cos(30 * pi / 180);
  int extended = 0;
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
    if (best >= 0) segment[i] = best, ++extended;
  }
  return extended;
}

}  // namespace

RimSquaring square_rims(std::span<const Vec3> points, std::span<const Vec3> outward, const std::vector<ThinWall>& walls,
                        const std::vector<int>& outline, const std::vector<int>& wall_of, double sigma, bool extend,
                        bool refine_edge, std::vector<int>& segment, std::vector<Primitive>& primitives) {
  RimSquaring out;
  if (outline.empty() || walls.empty() || wall_of.size() != outline.size()) return out;
  std::vector<int> on_wall(points.size(), -1);
  for (std::size_t s = 0; s < outline.size(); ++s) on_wall[std::size_t(outline[s])] = wall_of[s];
  std::vector<std::vector<int>> members(primitives.size());
  for (std::size_t i = 0; i < points.size(); ++i)
    if (segment[i] >= 0) members[std::size_t(segment[i])].push_back(int(i));
  // A rim: a segment most of whose members are outline points of one wall.
  std::vector<Rim> rims;
  for (std::size_t k = 0; k < primitives.size(); ++k) {
    const std::vector<int>& m = members[k];
    if (m.size() < 8) continue;
    std::vector<std::size_t> count(walls.size(), 0);
    for (int i : m)
      if (on_wall[std::size_t(i)] >= 0) ++count[std::size_t(on_wall[std::size_t(i)])];
    const std::size_t w = std::size_t(std::max_element(count.begin(), count.end()) - count.begin());
    if (2 * count[w] <= m.size()) continue;
    if (auto rim = fit_rim(points, outward, walls[w], outline, wall_of, k, w, primitives[k], m, sigma))
      rims.push_back(std::move(*rim));
  }
  std::vector<int> rim_wall(primitives.size(), -1);  // the wall of each squared segment
  for (const std::vector<std::size_t>& g : group_rims(rims, sigma)) {
    const Rim& R = rims[g.front()];
    const ThinWall& W = walls[R.w];
    const Basis b = basis_of(W);
    // The pieces of a group share one line: the best supported one (their lines hold the same
    // outline points).
    Eigen::Vector2d c = R.c, e = R.e;
    if (g.size() > 1) {
      std::size_t top = g.front();
      for (std::size_t a : g)
        if (rims[a].line.size() > rims[top].line.size()) top = a;
      c = rims[top].c;
      e = rims[top].e;
    }
    double r = R.r;
    if (refine_edge) {
      const double t0 = edge_shift(points, outward, W, b, rims, g, members, c, e, r, sigma);
      if (R.curved) r += t0;
      else c += t0 * e;
      out.refined += int(g.size());
    }
    for (std::size_t a : g) {
      Primitive q;
      Primitive& p = primitives[rims[a].k];
      if (R.curved) {
        q.type = PrimitiveType::cylinder;
        q.axis = W.normal.normalized();
        q.origin = W.mid + R.centre.x() * b.u + R.centre.y() * b.v;
        q.radius = r;
      } else {
        q.type = PrimitiveType::plane;
        q.axis = (e.x() * b.u + e.y() * b.v).normalized();
        if (p.type == PrimitiveType::plane && q.axis.dot(p.axis) < 0) q.axis = -q.axis;
        q.origin = W.mid + c.x() * b.u + c.y() * b.v;
      }
      p = q;
      rim_wall[rims[a].k] = int(R.w);
      ++out.squared;
    }
  }
  if (extend && out.squared > 0) out.extended = extend_rims(points, outward, outline, wall_of, rim_wall, sigma, primitives, segment);
  return out;
}

}  // namespace primrecon::seg
