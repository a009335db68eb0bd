// SPDX-License-Identifier: GPL-3.0-or-later
// settle_profile_corners (departure, docs/method.md "Profile corners"): the boundary between two
// adjacent faces of revolution about one axis (a plane normal to it, a cylinder or cone about it)
// placed by the Bayes rule on positions with each face's extent, and a chamfer the two faces
// shared inserted where the profile's corner is cut.
#include "segmentation/chromosome.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace primrecon::seg {

namespace {

using P2 = Eigen::Vector2d;

bool is_axial(const Primitive& p) { return p.type == PrimitiveType::cylinder || p.type == PrimitiveType::cone; }

// The plane in which two faces' profiles are straight lines: through the axis for faces of
// revolution (height along it, distance from it), or normal to the crease line of two planes.
struct Frame {
  bool axial = true;
  Vec3 o = Vec3::Zero(), a = Vec3::UnitZ();  // axial: the axis; else: o on the crease line
  Vec3 e1 = Vec3::UnitX(), e2 = Vec3::UnitY();  // the cross-section's basis (not axial)
  P2 of(const Vec3& x) const {
    const Vec3 d = x - o;
    if (!axial) return {d.dot(e1), d.dot(e2)};
    const double h = d.dot(a);
    return {h, (d - h * a).norm()};
  }
};

struct Line {
  P2 c = P2::Zero(), d = P2::UnitX();  // a point and the unit direction
  double rms = 0;
  bool valid = false;
};

// Robust total-least-squares line of profile points: a first fit, then again on the points within
// 3σ of it. A face of revolution about the axis has a straight profile; a tilted or curved one
// (a sphere, a cone about another axis) leaves an RMS well above σ.
Line profile_line(const std::vector<P2>& q, double sigma) {
  Line out;
  auto fit = [&](const Line* first) {
    P2 mean = P2::Zero();
    std::size_t n = 0;
    auto keep = [&](const P2& x) {
      if (!first) return true;
      const P2 e = x - first->c;
      return std::abs(e.x() * first->d.y() - e.y() * first->d.x()) < 3 * sigma;
    };
    for (const P2& x : q)
      if (keep(x)) mean += x, ++n;
    Line l;
    if (n < 8) return l;
    mean /= double(n);
    Eigen::Matrix2d C = Eigen::Matrix2d::Zero();
    for (const P2& x : q)
      if (keep(x)) C += (x - mean) * (x - mean).transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(C);
    l.c = mean;
    l.d = es.eigenvectors().col(1).normalized();
    l.rms = std::sqrt(std::max(0.0, es.eigenvalues()[0]) / double(n));
    l.valid = l.d.allFinite() && double(n) >= 0.8 * double(q.size());
    return l;
  };
  const Line first = fit(nullptr);
  if (!first.d.allFinite()) return out;
  return fit(&first);
}

// Distance from x to the ray start + t·e, t >= 0.
double ray_distance(const P2& x, const P2& start, const P2& e) {
  const P2 v = x - start;
  const double t = v.dot(e);
  return t <= 0 ? v.norm() : std::abs(v.x() * e.y() - v.y() * e.x());
}

double segment_distance(const P2& x, const P2& p, const P2& q) {
  const P2 e = q - p;
  const double L2 = e.squaredNorm();
  const double t = L2 > 0 ? std::clamp((x - p).dot(e) / L2, 0.0, 1.0) : 0.0;
  return (x - (p + t * e)).norm();
}

// One face's side of the corner K in the profile: a ray from K along e (a line), or an arc of the
// circle (C, R) from K, on the side `turn` (±1) of K as seen from C (a sphere centred on the axis).
struct Leg {
  bool arc = false;
  P2 e = P2::UnitX(), C = P2::Zero();
  double R = 0, turn = 1;
  // Signed angle from K to x about C (arcs).
  double angle(const P2& x, const P2& K) const {
    const P2 k = K - C, v = x - C;
    return std::atan2(k.x() * v.y() - k.y() * v.x(), k.dot(v));
  }
  // Distance from x to the face's side, the ray starting at K + u·e.
  double distance(const P2& x, const P2& K, double u) const {
    if (!arc) return ray_distance(x, K + u * e, e);
    return turn * angle(x, K) >= 0 ? std::abs((x - C).norm() - R) : (x - K).norm();
  }
};

// The corner polyline: face A's side from K + u·eA, the chamfer from there to K + v·eB, face B's
// side from there (u = v = 0 for arcs). Returns 0, 1 or 2 (A, chamfer, B) for the nearest piece.
int nearest_piece(const P2& x, const P2& K, const Leg& A, const Leg& B, double u, double v, double* dist) {
  const double da = A.distance(x, K, u), db = B.distance(x, K, v);
  const double dc = (u > 0 || v > 0) ? segment_distance(x, K + u * A.e, K + v * B.e) : std::numeric_limits<double>::infinity();
  int k = da <= db ? 0 : 2;
  double d = std::min(da, db);
  if (dc < d) k = 1, d = dc;
  if (dist) *dist = d;
  return k;
}

// The primitive whose profile is the line through c along d: in an axial frame a plane normal to
// the axis, a cylinder or a cone about it; else the plane seen edge-on. `facing`: the side the
// members' normals point to (a plane's normal sign).
Primitive line_primitive(const Frame& f, P2 c, P2 d, double facing) {
  Primitive q;
  q.type = PrimitiveType::plane;
  if (!f.axial) {
    q.origin = f.o + c.x() * f.e1 + c.y() * f.e2;
    q.axis = (-d.y() * f.e1 + d.x() * f.e2).normalized();
    return q;
  }
  const Vec3& o = f.o;
  const Vec3& a = f.a;
  if (d.y() < 0) d = -d;  // r grows along d
  const double tol = std::sin(1.0 * std::numbers::pi / 180);
  if (std::abs(d.x()) < tol) {  // r along the line: a plane h = c.x
    q.origin = o + c.x() * a;
    q.axis = facing < 0 ? Vec3(-a) : a;
    return q;
  }
  if (d.y() < tol) {  // h along the line: a cylinder r = c.y
    q.type = PrimitiveType::cylinder;
    q.origin = o + c.x() * a;
    q.axis = a;
    q.radius = c.y();
    return q;
  }
  // Cone: apex where the line meets r = 0, axis into the opening (the side where r grows).
  const double t0 = -c.y() / d.y();
  const double h_apex = c.x() + t0 * d.x();
  q.type = PrimitiveType::cone;
  q.origin = o + h_apex * a;
  q.axis = d.x() > 0 ? a : Vec3(-a);
  q.angle = std::atan2(d.y(), std::abs(d.x()));
  return q;
}

}  // namespace

int settle_profile_corners(const Problem& pb, Chromosome& ch, int rings, double max_angle, bool chamfers, bool planes,
                           bool spheres, const std::vector<int>& outline, int* inserted) {
  if (rings <= 0) return 0;
  // A thin wall's outline points stay where rim_normals put them (their rims are squared later).
  std::vector<char> held(pb.size(), 0);
  for (int i : outline) held[std::size_t(i)] = 1;
  const auto pairs = adjacent_pairs(pb, ch);
  const double s = pb.sigma, T = pb.truncation;
  const std::size_t m_chamfer = std::size_t(std::max(2 * pb.min_size, 24));
  const double cos_max = std::cos(max_angle);
  const double min_crease = pb.crease > 0 ? pb.crease : 15 * std::numbers::pi / 180;
  const std::size_t K0 = ch.patches.size();
  std::vector<int> depth(pb.size(), -1);
  int moved = 0;
  const std::vector<int> by_size = largest_first(ch);
  for (const auto& [ab, count] : pairs) {
    const auto [a, b] = ab;
    if (count < 4 || a >= int(K0) || b >= int(K0)) continue;
    const Primitive& A = ch.patches[std::size_t(a)].prim.primitive();
    const Primitive& B = ch.patches[std::size_t(b)].prim.primitive();
    // A face of revolution is a plane (axis = its normal), a cylinder or a cone.
    auto along = [&](const Primitive& p, const Vec3& axis) {
      return p.type != PrimitiveType::sphere && std::abs(p.axis.dot(axis)) >= cos_max;
    };
    // The zone: points of a and b within `rings` graph rings of their common boundary.
    std::size_t boundary = 0;
    const std::vector<int> zone = boundary_zone(pb, ch, a, b, rings, depth, &boundary);
    for (int i : zone) depth[std::size_t(i)] = -1;
    if (zone.size() < 16) continue;

    Frame fr;
    Line la, lb;
    auto leg = [&](int l) {  // a face's profile line, from (an even sample of) its members
      const auto& mem = ch.patches[std::size_t(l)].members;
      std::vector<P2> q;
      const std::size_t cap = 3000;
      const double stride = std::max(1.0, double(mem.size()) / double(cap));
      for (double t = 0; t < double(mem.size()); t += stride) {
        const int i = mem[std::size_t(t)];
        if (ch.label[std::size_t(i)] == l) q.push_back(fr.of(pb.points[std::size_t(i)]));
      }
      return profile_line(q, s);
    };
    auto straight = [&] { return la.valid && lb.valid && la.rms <= 1.5 * s && lb.rms <= 1.5 * s; };
    bool found = false;
    const bool sphere_a = A.type == PrimitiveType::sphere, sphere_b = B.type == PrimitiveType::sphere;
    int sphere = -1;  // the pair's sphere patch, centred on the other face's axis
    if (sphere_a && sphere_b) continue;
    if (sphere_a || sphere_b) {
      // A sphere and a plane, or a cylinder or cone whose axis passes through its centre: the axis
      // through the centre along the plane's normal or the other face's axis.
      const Primitive& S = sphere_a ? A : B;
      const Primitive& O = sphere_a ? B : A;
      if (!spheres) continue;
      fr.a = O.axis.normalized();
      if (O.type == PrimitiveType::plane) {
        fr.o = S.origin;
      } else {
        const Vec3 d = S.origin - O.origin;
        fr.o = O.origin + d.dot(fr.a) * fr.a;
        if ((S.origin - fr.o).norm() > 2 * s) continue;
      }
      sphere = sphere_a ? a : b;
      const int l = sphere_a ? b : a;
      Line& lo = sphere_a ? lb : la;
      lo = leg(l);
      double sq = 0;
      std::size_t n = 0;
      const PreparedPrimitive sp(S);
      for (int i : ch.patches[std::size_t(sphere)].members)
        if (ch.label[std::size_t(i)] == sphere) {
          const double d = sp.distance(pb.points[std::size_t(i)]);
          if (std::abs(d) < 3 * s) sq += d * d, ++n;
        }
      found = lo.valid && lo.rms <= 1.5 * s && n > 0 && std::sqrt(sq / double(n)) <= 1.5 * s;
    } else if (A.type == PrimitiveType::plane && B.type == PrimitiveType::plane) {
      // Two planes: the cross-section normal to their crease line, through the boundary.
      if (!planes || std::abs(A.axis.dot(B.axis)) > std::cos(min_crease)) continue;
      Vec3 c = Vec3::Zero();
      for (std::size_t z = 0; z < boundary; ++z) c += pb.points[std::size_t(zone[z])];
      c /= double(boundary);
      const Vec3 l = A.axis.cross(B.axis).normalized();
      Eigen::Matrix3d M;
      M.row(0) = A.axis.transpose(), M.row(1) = B.axis.transpose(), M.row(2) = l.transpose();
      fr.axial = false;
      fr.o = M.inverse() * Vec3(A.axis.dot(A.origin), B.axis.dot(B.origin), l.dot(c));
      fr.e1 = A.axis.normalized();
      fr.e2 = l.cross(fr.e1).normalized();
      la = leg(a), lb = leg(b);
      found = straight();
    } else {
      // Faces of revolution: the axis of the first of the three largest axial patches along which
      // both faces' profiles are straight lines (the pair's own cylinder or cone may be a chamfer
      // fitted tilted; the part's bore or shaft is not).
      if (!along(A, B.axis)) continue;
      // Then the pair's own (a bolt hole's cylinder, coaxial with no larger patch).
      std::vector<int> candidates;
      for (int k : by_size) {
        const Primitive& R = ch.patches[std::size_t(k)].prim.primitive();
        if (candidates.size() < 3 && is_axial(R) && along(A, R.axis) && along(B, R.axis)) candidates.push_back(k);
      }
      for (int k : {a, b})
        if (std::find(candidates.begin(), candidates.end(), k) == candidates.end()) candidates.push_back(k);
      for (int k : candidates) {
        const Primitive& R = ch.patches[std::size_t(k)].prim.primitive();
        if (!is_axial(R) || !along(A, R.axis) || !along(B, R.axis)) continue;
        fr.o = R.origin, fr.a = R.axis.normalized();
        la = leg(a), lb = leg(b);
        if ((found = straight())) break;
      }
    }
    if (!found) continue;
    std::vector<P2> q(zone.size());
    for (std::size_t z = 0; z < zone.size(); ++z) q[z] = fr.of(pb.points[std::size_t(zone[z])]);
    P2 mid = P2::Zero();
    for (std::size_t z = 0; z < boundary; ++z) mid += q[z];
    mid /= double(boundary);
    // The corner K where the two profiles meet (for a sphere, the crossing nearer the boundary)
    // and the angle they meet at.
    Leg LA, LB;
    P2 K;
    double sin_crease = 0;
    if (sphere < 0) {
      const double cross = la.d.x() * lb.d.y() - la.d.y() * lb.d.x();
      const P2 w = lb.c - la.c;
      K = la.c + (w.x() * lb.d.y() - w.y() * lb.d.x()) / cross * la.d;
      sin_crease = std::abs(cross);
      LA.e = la.d, LB.e = lb.d;
    } else {
      const Primitive& S = ch.patches[std::size_t(sphere)].prim.primitive();
      Leg& arc = sphere == a ? LA : LB;
      Leg& ray = sphere == a ? LB : LA;
      const Line& l = sphere == a ? lb : la;
      arc.arc = true;
      arc.C = P2(fr.of(S.origin).x(), 0.0);
      arc.R = S.radius;
      const P2 w = l.c - arc.C;
      const double bq = w.dot(l.d), disc = bq * bq - (w.squaredNorm() - arc.R * arc.R);
      if (disc < 0) continue;  // the line misses the circle: no corner
      const P2 k1 = l.c + (-bq - std::sqrt(disc)) * l.d, k2 = l.c + (-bq + std::sqrt(disc)) * l.d;
      K = (k1 - mid).norm() < (k2 - mid).norm() ? k1 : k2;
      const P2 r = (K - arc.C).normalized();
      sin_crease = std::abs(l.d.dot(r));  // the tangent is normal to r
      ray.e = l.d;
    }
    if (sin_crease < std::sin(min_crease)) continue;
    // The boundary must be at the corner (the faces meet there), and each face on one side of it.
    {
      std::vector<double> dk;
      for (std::size_t z = 0; z < boundary; ++z) dk.push_back((q[z] - K).norm());
      std::nth_element(dk.begin(), dk.begin() + std::ptrdiff_t(dk.size() / 2), dk.end());
      if (dk[dk.size() / 2] > 8 * s) continue;
    }
    auto side = [&](const Leg& L, const P2& x) { return L.arc ? L.angle(x, K) * L.R : (x - K).dot(L.e); };
    int on_a = 0, on_b = 0, n_a = 0, n_b = 0;
    double sum_a = 0, sum_b = 0;
    for (std::size_t z = 0; z < zone.size(); ++z) {
      if (ch.label[std::size_t(zone[z])] == a) sum_a += side(LA, q[z]), ++n_a;
      else sum_b += side(LB, q[z]), ++n_b;
    }
    auto flip = [](Leg& L) { L.arc ? void(L.turn = -1) : void(L.e = -L.e); };
    if (sum_a < 0) flip(LA);
    if (sum_b < 0) flip(LB);
    auto on = [&](const Leg& L, const P2& x) { return L.arc ? L.turn * side(L, x) : side(L, x); };
    for (std::size_t z = 0; z < zone.size(); ++z) {
      if (ch.label[std::size_t(zone[z])] == a) on_a += on(LA, q[z]) > -2 * s;
      else on_b += on(LB, q[z]) > -2 * s;
    }
    if (n_a == 0 || n_b == 0 || on_a < 0.7 * n_a || on_b < 0.7 * n_b) continue;

    // The corner cut (u, v) that minimises Σ min((d/σ)², T) over the zone, on a grid of σ/2.
    auto cost = [&](double u, double v) {
      double c = 0;
      for (const P2& x : q) {
        double d;
        nearest_piece(x, K, LA, LB, u, v, &d);
        c += std::min(d * d / (s * s), T);
      }
      return c;
    };
    const double sharp = cost(0, 0);
    double bu = 0, bv = 0, best = sharp;
    if (chamfers && sphere < 0) {
      for (int iu = 1; iu <= 24; ++iu)
        for (int iv = 1; iv <= 24; ++iv) {
          const double c = cost(0.5 * s * iu, 0.5 * s * iv);
          if (c < best) best = c, bu = 0.5 * s * iu, bv = 0.5 * s * iv;
        }
    }
    // A chamfer is a face of its own: it must save a patch's prior and the crease margin, hold
    // enough points, and meet both faces at a crease.
    bool chamfer = false;
    std::size_t n_c = 0;
    if (bu > 0) {
      for (const P2& x : q) n_c += nearest_piece(x, K, LA, LB, bu, bv, nullptr) == 1;
      const P2 dc = ((K + bv * LB.e) - (K + bu * LA.e)).normalized();
      const double sin_a = std::abs(dc.x() * LA.e.y() - dc.y() * LA.e.x()), sin_b = std::abs(dc.x() * LB.e.y() - dc.y() * LB.e.x());
      const double min_sin = std::sin(min_crease);
      chamfer = (sharp - best) / T > pb.patch_cost && n_c >= m_chamfer && sin_a >= min_sin &&
                sin_b >= min_sin;
    }
    if (!chamfer) bu = bv = 0;
    int c_label = -1;
    if (chamfer) {
      c_label = int(ch.patches.size());
      ch.patches.emplace_back();
      const P2 p1 = K + bu * LA.e, p2 = K + bv * LB.e;
      double facing = 0;
      for (int i : zone) facing += pb.normals[std::size_t(i)].dot(fr.a);
      ch.patches.back().prim = PreparedPrimitive(line_primitive(fr, 0.5 * (p1 + p2), (p2 - p1).normalized(), facing));
      ch.patches.back().fixed = true;
      if (inserted) ++*inserted;
    }
    // The Bayes rule on positions: each zone point to the nearest piece of the polyline.
    for (std::size_t z = 0; z < zone.size(); ++z) {
      if (held[std::size_t(zone[z])]) continue;
      const int k = nearest_piece(q[z], K, LA, LB, bu, bv, nullptr);
      const int l = k == 0 ? a : k == 2 ? b : c_label;
      if (ch.label[std::size_t(zone[z])] != l) ch.set(zone[z], l), ++moved;
    }
  }
  if (moved == 0) return 0;
  // The primitives stay; the costs follow the members.
  for (std::size_t k = 0; k < ch.patches.size(); ++k) ch.patches[k].fixed = true;
  refresh(pb, ch);
  for (Patch& p : ch.patches) p.fixed = false;
  return moved;
}

}  // namespace primrecon::seg
