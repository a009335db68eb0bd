// Internal to src/rpd: symbolic vertices of clipped cell polygons and the exact, symbolically
// perturbed predicate that decides on which side of a power bisector such a vertex lies.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/types.hpp"

#include <cmath>
#include <cstddef>
#include <limits>

namespace primrecon::rpd_detail {

// A double with a running bound on its rounding error: |value - exact| <= err_bound(). Inputs
// are exact doubles; `mag` evaluates the same expression on absolute values and `depth` counts
// the rounding steps along the longest multiplicative path, which bounds the relative error of
// `mag` (Higham's gamma_n). Cheap enough to run on every test, decisive almost always.
struct FNum {
  double v = 0.0, mag = 0.0;
  int depth = 0;

  FNum() = default;
  FNum(double x) : v(x), mag(std::fabs(x)), depth(0) {}  // NOLINT: exact input
  FNum(double value, double m, int d) : v(value), mag(m), depth(d) {}

  double err_bound() const {
    constexpr double u = std::numeric_limits<double>::epsilon() * 0.5;
    // 2x safety covers the rounding of `mag` itself; the floor catches underflow.
    return mag * (2.0 * depth + 4.0) * u + 1e-290;
  }
  // +1 / -1 when certain, 0 when the filter cannot decide (or on overflow / NaN).
  int certain_sign() const {
    if (!std::isfinite(v) || !std::isfinite(mag)) return 0;
    const double e = err_bound();
    if (v > e) return 1;
    if (v < -e) return -1;
    return 0;
  }
};
inline FNum operator+(const FNum& a, const FNum& b) {
  return {a.v + b.v, a.mag + b.mag, (a.depth > b.depth ? a.depth : b.depth) + 1};
}
inline FNum operator-(const FNum& a, const FNum& b) {
  return {a.v - b.v, a.mag + b.mag, (a.depth > b.depth ? a.depth : b.depth) + 1};
}
inline FNum operator-(const FNum& a) { return {-a.v, a.mag, a.depth}; }
inline FNum operator*(const FNum& a, const FNum& b) { return {a.v * b.v, a.mag * b.mag, a.depth + b.depth + 1}; }

// a - b for exact inputs a, b: one rounding, relative error <= u, so the bound is relative to the
// (small) result rather than to |a| + |b|. This is what keeps the filter sharp once every
// expression is written in differences of inputs.
template <class NT>
NT diff(double a, double b) {
  return NT(a) - NT(b);
}
template <>
inline FNum diff<FNum>(double a, double b) {
  const double v = a - b;
  return {v, std::fabs(v), 1};
}

// The exact data the predicates read: one surface triangle and the seeds.
struct ClipInput {
  Vec3 corner[3];                   // the surface triangle, counter-clockwise about its normal
  const Vec3* seeds = nullptr;      // projected seed positions
  const double* weights = nullptr;  // nullptr: all weights 0
};

// Which weights a predicate evaluation uses: the real ones, or the coefficients of the symbolic
// perturbation w_m - eps*m - eps^2*m^2 (index: m, index_sq: m^2, zero: 0).
enum class WeightMode { actual, index, index_sq, zero };

// Support of a polygon edge: a seed index j >= 0 for the bisector (i, j), or -1 - e for edge e
// of the surface triangle (from corner e to corner e + 1).
inline bool is_bisector(int support) { return support >= 0; }
inline int edge_of(int support) { return -1 - support; }

// A vertex of the polygon being clipped for seed i: the meeting point of the supports of its
// incoming (`prev`) and outgoing (`next`) edges. N / D are its homogeneous coordinates with
// error bounds, computed once; `x` is the rounded position (for output and radius bounds only).
struct PolyVertex {
  int prev = 0, next = 0;
  FNum n[3], d;
  Vec3 x;
  bool well_conditioned = true;  // x is accurate to many digits
};

inline double weight_value(const ClipInput& in, int m, WeightMode mode) {
  switch (mode) {
    case WeightMode::actual: return in.weights ? in.weights[m] : 0.0;
    case WeightMode::index: return double(m);
    case WeightMode::index_sq: return double(m) * double(m);
    case WeightMode::zero: break;
  }
  return 0.0;
}

template <class NT>
NT dot3(const NT a[3], const NT b[3]) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
template <class NT>
void cross3(const NT a[3], const NT b[3], NT out[3]) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}
// p - o, coordinate-wise, as leaf differences.
template <class NT>
void rel(const Vec3& p, const Vec3& o, NT out[3]) {
  for (int k = 0; k < 3; ++k) out[k] = diff<NT>(p[k], o[k]);
}

// Everything below is written in the frame centred on seed i (an exact input), so that the
// large common parts of the coordinates cancel in the leaves. With x' = x - p_i and
// q = p_l - p_i, f_il(x) = pow_i(x) - pow_l(x) = 2 q.x' - |q|^2 + (w_l - w_i); positive when l is
// closer. This returns q and h = |q|^2 - (w_l - w_i), so that f_il(x) = 2 q.x' - h.
template <class NT>
void bisector(const ClipInput& in, int i, int l, WeightMode mode, NT q[3], NT& h) {
  rel<NT>(in.seeds[l], in.seeds[i], q);
  h = dot3(q, q) - diff<NT>(weight_value(in, l, mode), weight_value(in, i, mode));
}

// Homogeneous coordinates (N, D), x' = N / D, of the vertex (prev, next) of seed i's polygon.
template <class NT>
void vertex_hom(const ClipInput& in, int i, int prev, int next, WeightMode mode, NT n[3], NT& d) {
  const Vec3& o = in.seeds[i];
  if (!is_bisector(prev) && !is_bisector(next)) {
    rel<NT>(in.corner[edge_of(next)], o, n);  // the outgoing edge starts at the shared corner
    d = NT(1.0);
    return;
  }
  if (is_bisector(prev) != is_bisector(next)) {
    const int e = edge_of(is_bisector(prev) ? next : prev);
    const int j = is_bisector(prev) ? prev : next;
    const Vec3& ca = in.corner[e];
    const Vec3& cb = in.corner[(e + 1) % 3];
    NT a[3], b[3], ab[3], q[3], h;
    rel<NT>(ca, o, a);
    rel<NT>(cb, o, b);
    rel<NT>(ca, cb, ab);
    bisector<NT>(in, i, j, mode, q, h);
    const NT two(2.0);
    const NT fa = two * dot3(q, a) - h;
    const NT fb = two * dot3(q, b) - h;
    for (int k = 0; k < 3; ++k) n[k] = fa * b[k] - fb * a[k];
    d = two * dot3(q, ab);  // = fa - fb
    return;
  }
  // Two bisectors and the triangle's plane: Cramer's rule on rows (normal, 2 q_j, 2 q_k).
  NT a[3], ab[3], ac[3], nrm[3];
  rel<NT>(in.corner[0], o, a);
  rel<NT>(in.corner[1], in.corner[0], ab);
  rel<NT>(in.corner[2], in.corner[0], ac);
  cross3(ab, ac, nrm);
  NT gj[3], gk[3], hj, hk;
  bisector<NT>(in, i, prev, mode, gj, hj);
  bisector<NT>(in, i, next, mode, gk, hk);
  for (int k = 0; k < 3; ++k) {
    gj[k] = NT(2.0) * gj[k];
    gk[k] = NT(2.0) * gk[k];
  }
  const NT r0 = dot3(nrm, a);
  NT c_jk[3], c_kn[3], c_nj[3];
  cross3(gj, gk, c_jk);
  cross3(gk, nrm, c_kn);
  cross3(nrm, gj, c_nj);
  d = dot3(nrm, c_jk);
  // rows: nrm.x' = r0, 2 q_j.x' = h_j, 2 q_k.x' = h_k
  for (int k = 0; k < 3; ++k) n[k] = r0 * c_jk[k] + hj * c_kn[k] + hk * c_nj[k];
}

// D * f_il(x) for the vertex x' = N / D: its sign times sign(D) says whether seed l is closer.
template <class NT>
NT side_numerator(const ClipInput& in, int i, int l, const NT n[3], const NT& d, WeightMode mode) {
  NT q[3], h;
  bisector<NT>(in, i, l, mode, q, h);
  return NT(2.0) * dot3(q, n) - h * d;
}

struct PredicateStats {
  std::size_t exact = 0;
  std::size_t ties = 0;
};

// True when seed l is strictly closer (in perturbed power distance) than seed i to vertex v of
// seed i's polygon, i.e. when the bisector (i, l) cuts v away.
bool clipped_by(const ClipInput& in, int i, int l, const PolyVertex& v, PredicateStats& stats);

// True when the surface triangle has exactly zero area (its cells would all be empty).
bool triangle_degenerate(const ClipInput& in);

// Fills n, d, x of v from its supports.
void make_vertex(const ClipInput& in, int i, PolyVertex& v);

}  // namespace primrecon::rpd_detail
