// SPDX-License-Identifier: GPL-3.0-or-later
// resolve_wall_sheets: a thin wall's two sheets recovered from its points' offsets (docs/method.md
// "Wall sheets").
#include "segmentation/chromosome.hpp"
#include "spatial/kdtree.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace primrecon::seg {

namespace {

// Two Gaussians with one shared σ fitted to 1D offsets by EM, started from the halves about the
// median. At 1 % noise thin_plate's sheets are 1.7σ apart: their mixture is unimodal, so no split of
// the offsets finds them (each half's mean lies ~0.6σ outside its sheet), but the mixture's
// likelihood does.
struct TwoSheets {
  double lo = 0, hi = 0, sigma = 0, w_lo = 0.5;
};

TwoSheets fit_two_sheets(const std::vector<double>& t) {
  std::vector<double> s = t;
  const std::size_t n = s.size();
  std::nth_element(s.begin(), s.begin() + std::ptrdiff_t(n / 2), s.end());
  const double med = s[n / 2];
  double sl = 0, sh = 0, nl = 0, nh = 0, var = 0, mean = 0;
  for (double x : t) (x < med ? (sl += x, nl += 1) : (sh += x, nh += 1)), mean += x;
  mean /= double(n);
  for (double x : t) var += (x - mean) * (x - mean);
  var /= double(n);
  TwoSheets f{sl / std::max(nl, 1.0), sh / std::max(nh, 1.0), std::sqrt(var), 0.5};
  f.sigma = std::sqrt(std::max(var - 0.25 * (f.hi - f.lo) * (f.hi - f.lo), 0.05 * var));
  // Overlapping components converge slowly; 400 iterations over 40k offsets cost ~0.1 s.
  for (int it = 0; it < 400; ++it) {
    double r_sum = 0, rl = 0, rh = 0, ss = 0;
    const double inv = 1 / (2 * f.sigma * f.sigma);
    double num_lo = 0, num_hi = 0;
    for (double x : t) {
      const double a = f.w_lo * std::exp(-(x - f.lo) * (x - f.lo) * inv);
      const double b = (1 - f.w_lo) * std::exp(-(x - f.hi) * (x - f.hi) * inv);
      const double r = a + b > 0 ? a / (a + b) : 0.5;  // responsibility of the low sheet
      r_sum += r;
      num_lo += r * x;
      num_hi += (1 - r) * x;
      rl += r, rh += 1 - r;
    }
    TwoSheets g = f;
    g.lo = num_lo / std::max(rl, 1e-12);
    g.hi = num_hi / std::max(rh, 1e-12);
    g.w_lo = r_sum / double(n);
    for (double x : t) {
      const double a = f.w_lo * std::exp(-(x - f.lo) * (x - f.lo) * inv);
      const double b = (1 - f.w_lo) * std::exp(-(x - f.hi) * (x - f.hi) * inv);
      const double r = a + b > 0 ? a / (a + b) : 0.5;
      ss += r * (x - g.lo) * (x - g.lo) + (1 - r) * (x - g.hi) * (x - g.hi);
    }
    g.sigma = std::sqrt(std::max(ss / double(n), 1e-24));
    const bool settled = std::abs(g.lo - f.lo) + std::abs(g.hi - f.hi) < 1e-6 * g.sigma;
    f = g;
    if (settled) break;
  }
  if (f.lo > f.hi) std::swap(f.lo, f.hi), f.w_lo = 1 - f.w_lo;
  return f;
}

}  // namespace

int resolve_wall_sheets(std::span<const Vec3> points, const std::vector<ThinWall>& walls,
                        const std::vector<int>& outline, std::span<const Vec3> stage1, double spacing, const WallSheetParams& wp,
                        std::vector<int>& segment, std::vector<Primitive>& primitives, std::vector<Vec3>& normals,
                        std::vector<char>& wall_sheet) {
  const std::size_t K = primitives.size();
  const double cos_tilt = std::cos(wp.max_tilt_deg * std::numbers::pi / 180);
  std::vector<char> is_outline(points.size(), 0);
  for (int i : outline) is_outline[std::size_t(i)] = 1;
  std::vector<std::vector<int>> members(K);
  for (std::size_t i = 0; i < points.size(); ++i)
    if (segment[i] >= 0) members[std::size_t(segment[i])].push_back(int(i));
  std::vector<char> taken(K, 0);
  std::vector<int> relabel(K, -1);  // segment -> the new sheet segment it joins (-2: dissolved)
  std::vector<Primitive> added;
  std::vector<char> sheet_kind;  // per added sheet: 1 stage 1 agreed with its side, 2 not
  int resolved = 0;
  for (const ThinWall& w : walls) {
    const Vec3 n0 = w.normal.normalized();
    // The wall's segments: faces of any type whose members lie in the slab (median |offset| below
    // the wall's separation h) with their normals within max_tilt of the wall's: its sheets and the
    // GA's pieces between and beside them (at 1 % thin_plate's one has planes at ±0.016 and 0, and
    // a few flat cones and spheres); a rim (normal across the wall) is not one.
    std::vector<int> cand;
    for (std::size_t k = 0; k < K; ++k) {
      if (taken[k] || members[k].size() < 3) continue;
      std::vector<double> off, along;
      for (int i : members[k]) {
        const Vec3& p = points[std::size_t(i)];
        off.push_back(std::abs(n0.dot(p - w.mid)));
        along.push_back(std::abs(normal_at(primitives[k], p).dot(n0)));
      }
      const auto mid_of = [](std::vector<double>& v) {
        std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
        return v[v.size() / 2];
      };
      if (mid_of(off) <= wp.slab * w.h && mid_of(along) >= cos_tilt) cand.push_back(int(k));
    }
    if (cand.empty()) continue;
    // (h is the probe's estimate of the separation: at 1 % on thin_plate 0.0117, with the GA's
    // outer planes at ±0.029.)
    // Only the pieces on the wall's footprint: grown from the largest, a segment joins when a
    // third of its members project (into the mid-plane) within 2δ of those already in (a coplanar
    // face elsewhere does not).
    std::sort(cand.begin(), cand.end(), [&](int a, int b) { return members[std::size_t(a)].size() > members[std::size_t(b)].size(); });
    auto flat = [&](int i) {
      const Vec3& p = points[std::size_t(i)];
      return Vec3(p - n0.dot(p - w.mid) * n0);
    };
    std::vector<int> wall_segments{cand[0]};
    std::vector<char> in(cand.size(), 0);
    in[0] = 1;
    for (bool grew = true; grew;) {
      grew = false;
      std::vector<Vec3> base;
      for (int k : wall_segments)
        for (int i : members[std::size_t(k)]) base.push_back(flat(i));
      const KdTree tree(std::move(base));
      for (std::size_t c = 1; c < cand.size(); ++c) {
        if (in[c]) continue;
        const std::vector<int>& m = members[std::size_t(cand[c])];
        const std::size_t step = std::max<std::size_t>(1, m.size() / 200);
        std::size_t near = 0, tried = 0;
        for (std::size_t s = 0; s < m.size(); s += step, ++tried) {
          double d2 = 0;
          tree.nearest(flat(m[s]), &d2);
          near += d2 < 4 * spacing * spacing;
        }
        if (3 * near >= tried) in[c] = 1, wall_segments.push_back(cand[c]), grew = true;
      }
    }
    std::vector<char> in_wall(K, 0);
    for (int k : wall_segments) in_wall[std::size_t(k)] = 1;
    // The mid-plane fitted to the segments' members (PCA: the footprint is much wider than thick).
    std::vector<int> pts;
    for (int k : wall_segments) pts.insert(pts.end(), members[std::size_t(k)].begin(), members[std::size_t(k)].end());
    const std::size_t assigned = pts.size();
    if (assigned < std::size_t(wp.min_points)) continue;
    Vec3 c = Vec3::Zero();
    for (int i : pts) c += points[std::size_t(i)];
    c /= double(assigned);
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (int i : pts) {
      const Vec3 d = points[std::size_t(i)] - c;
      cov += d * d.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
    Vec3 n = eig.eigenvectors().col(0).normalized();
    if (n.dot(n0) < 0) n = -n;
    double spread = 0;
    for (int i : pts) spread += std::pow(n.dot(points[std::size_t(i)] - c), 2);
    spread = std::sqrt(spread / double(assigned));
    // The fit needs the wall's offsets untruncated: the GA leaves the points beyond ~3 of its σ
    // unassigned, and a truncated single sheet looks like two (flange's disc face at 1 %, 1.0 of
    // their σ apart). So the unassigned points on the footprint within 4 spreads join, but not the
    // footprint's outline points (the rims').
    std::vector<Vec3> flat_members;
    for (int i : pts) flat_members.push_back(flat(i));
    const KdTree footprint(std::move(flat_members));
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (segment[i] >= 0 || is_outline[i] || std::abs(n.dot(points[i] - c)) > 4 * spread) continue;
      double d2 = 0;
      footprint.nearest(flat(int(i)), &d2);
      if (d2 < 4 * spacing * spacing) pts.push_back(int(i));
    }
    std::vector<double> t;
    t.reserve(pts.size());
    for (int i : pts) t.push_back(n.dot(points[std::size_t(i)] - c));
    const TwoSheets f = fit_two_sheets(t);
    // Two sheets the mixture can tell apart, each a real share of the wall.
    if (!(f.hi - f.lo >= wp.min_separation * f.sigma) || std::min(f.w_lo, 1 - f.w_lo) < wp.min_share) continue;
    // Solid between the sheets (a wall, as rim_normals' outline directions assume): each sheet
    // faces away from the other. The points split where the two weighted densities cross.
    const double cut = 0.5 * (f.lo + f.hi) + f.sigma * f.sigma * std::log(f.w_lo / (1 - f.w_lo)) / (f.hi - f.lo);
    const int lo_id = int(K + added.size()), hi_id = lo_id + 1;
    Primitive lo_plane, hi_plane;
    lo_plane.type = hi_plane.type = PrimitiveType::plane;
    lo_plane.origin = c + f.lo * n;
    lo_plane.axis = -n;
    hi_plane.origin = c + f.hi * n;
    hi_plane.axis = n;
    added.push_back(lo_plane);
    added.push_back(hi_plane);
    for (int k : wall_segments) taken[std::size_t(k)] = 1, relabel[std::size_t(k)] = -2;
    std::size_t agree = 0;
    for (int i : pts) {
      const bool high = n.dot(points[std::size_t(i)] - c) > cut;
      segment[std::size_t(i)] = high ? hi_id : lo_id;
      const Vec3 out = high ? n : Vec3(-n);
      agree += stage1[std::size_t(i)].dot(out) > 0;
      normals[std::size_t(i)] = out;
    }
    // Where stage 1 had the sheets' signs mostly right (thin_plate at 0.5 %: 0.95) what was built
    // from them (the base surface) holds; where it had not (1 %: ~0.5) it does not.
    const char trust = double(agree) >= wp.min_stage1_agreement * double(pts.size()) ? 1 : 2;
    sheet_kind.push_back(trust);
    sheet_kind.push_back(trust);
    ++resolved;
  }
  if (!resolved) return 0;
  // Compact: the wall segments' ids go, the new sheets come after the others.
  std::vector<int> new_id(K + added.size(), -1);
  std::vector<Primitive> out;
  for (std::size_t k = 0; k < K; ++k)
    if (relabel[k] != -2) new_id[k] = int(out.size()), out.push_back(primitives[k]);
  for (std::size_t a = 0; a < added.size(); ++a) new_id[K + a] = int(out.size()), out.push_back(added[a]);
  for (int& l : segment)
    if (l >= 0) l = new_id[std::size_t(l)];
  primitives = std::move(out);
  wall_sheet.assign(primitives.size(), 0);
  for (std::size_t a = 0; a < added.size(); ++a) wall_sheet[std::size_t(new_id[K + a])] = sheet_kind[a];
  return resolved;
}

}  // namespace primrecon::seg
