// Exact fallback of the power predicates (CGAL::Mpzf: exact +, -, * on doubles) and the
// symbolic perturbation that decides exact ties.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "rpd/power_predicates.hpp"

#include <CGAL/Mpzf.h>

namespace primrecon::rpd_detail {
namespace {

using Exact = CGAL::Mpzf;

int sign_of(const Exact& x) {
  if (x.is_zero()) return 0;
  return x < Exact(0.0) ? -1 : 1;
}

int exact_side_sign(const ClipInput& in, int i, int l, const PolyVertex& v, WeightMode mode, int& d_sign) {
  Exact n[3], d;
  vertex_hom<Exact>(in, i, v.prev, v.next, mode, n, d);
  d_sign = sign_of(d);
  return sign_of(side_numerator<Exact>(in, i, l, n, d, mode));
}

}  // namespace

bool clipped_by(const ClipInput& in, int i, int l, const PolyVertex& v, PredicateStats& stats) {
  if (v.prev == l || v.next == l) return false;  // on the bisector (i, l) by construction
  const FNum t = side_numerator<FNum>(in, i, l, v.n, v.d, WeightMode::actual);
  const int st = t.certain_sign();
  const int sd = v.d.certain_sign();
  if (st != 0 && sd != 0) return st * sd > 0;

  ++stats.exact;
  int d_sign = 0;
  int s = exact_side_sign(in, i, l, v, WeightMode::actual, d_sign);
  if (s == 0) {
    // Tie: weights w_m - eps*m - eps^2*m^2. The numerator is affine in the weights and D does not
    // depend on them, so the eps coefficient is N(index) - N(zero), and likewise for eps^2.
    ++stats.ties;
    Exact n0[3], d0;
    vertex_hom<Exact>(in, i, v.prev, v.next, WeightMode::zero, n0, d0);
    const Exact zero_n = side_numerator<Exact>(in, i, l, n0, d0, WeightMode::zero);
    for (WeightMode mode : {WeightMode::index, WeightMode::index_sq}) {
      Exact n[3], d;
      vertex_hom<Exact>(in, i, v.prev, v.next, mode, n, d);
      const int lin = sign_of(side_numerator<Exact>(in, i, l, n, d, mode) - zero_n);
      if (lin != 0) {
        s = -lin;
        break;
      }
    }
    if (s == 0) s = l < i ? 1 : -1;  // unreachable for distinct seeds in general position of indices
  }
  if (d_sign == 0) return false;  // a vertex that cannot exist; keep it rather than guess
  return s * d_sign > 0;
}

bool triangle_degenerate(const ClipInput& in) {
  FNum fab[3], fac[3], fn[3];
  rel<FNum>(in.corner[1], in.corner[0], fab);
  rel<FNum>(in.corner[2], in.corner[0], fac);
  cross3(fab, fac, fn);
  if (fn[0].certain_sign() != 0 || fn[1].certain_sign() != 0 || fn[2].certain_sign() != 0) return false;
  Exact ab[3], ac[3], n[3];
  rel<Exact>(in.corner[1], in.corner[0], ab);
  rel<Exact>(in.corner[2], in.corner[0], ac);
  cross3(ab, ac, n);
  return n[0].is_zero() && n[1].is_zero() && n[2].is_zero();
}

void make_vertex(const ClipInput& in, int i, PolyVertex& v) {
  vertex_hom<FNum>(in, i, v.prev, v.next, WeightMode::actual, v.n, v.d);
  const double inv = 1.0 / v.d.v;
  v.x = in.seeds[i] + Vec3(v.n[0].v * inv, v.n[1].v * inv, v.n[2].v * inv);
  // Relative accuracy of x is about err(D)/|D| + err(N)/|N|; ask for ~1e-6 before trusting it.
  const double ed = v.d.err_bound();
  v.well_conditioned = std::isfinite(inv) && std::fabs(v.d.v) > 1e6 * ed;
}

}  // namespace primrecon::rpd_detail
