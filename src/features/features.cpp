// SPDX-License-Identifier: GPL-3.0-or-later
#include "features/features.hpp"

#include "core/errors.hpp"
#include "core/parallel.hpp"
#include "core/statistics.hpp"
#include "features/intersection.hpp"
#include "spatial/kdtree.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numbers>
#include <optional>

namespace primrecon {

void FeatureParams::visit(ParamVisitor& v) {
  v.field("min_angle_deg", min_angle_deg, "smallest primitive-normal angle across a patch boundary (degrees)");
  v.field("max_angle_deg", max_angle_deg, "largest primitive-normal angle across a patch boundary (degrees)");
  v.field("max_projection", max_projection, "largest move of a point onto a feature curve (x delta)");
  v.field("spacing", spacing, "step between resampled feature points (x delta)");
  v.field("max_gap", max_gap, "gaps bridged along a feature curve (x delta)");
  v.field("end_support", end_support, "curve ends trimmed back to a projected point this close (x delta)");
  v.field("min_support", min_support, "fewest projected points that make a curve piece");
  v.field("pca_radius", pca_radius, "one-sided neighbourhood radius of the data dihedral test (x delta)");
  v.field("min_data_angle_deg", min_data_angle_deg, "median data normal angle a real edge needs (degrees)");
  v.field("max_rms_ratio", max_rms_ratio, "patch RMS / median RMS above which a patch is a free-form approximation");
  v.field("corner_radius", corner_radius, "corner seed merge radius and largest corner move (x delta)");
  v.field("support_rms", support_rms, "drop feature samples whose nearest points lie beyond the primitives' corner "
                                      "by more than this x the patches' RMS on average (0 = keep all)");
  v.field("support_k", support_k, "nearest points of the data support test");
  v.field("support_min_noise", support_min_noise, "the data support test uses at least this x delta as the patches' RMS");
  v.field("support_min_run", support_min_run, "fewest consecutive unsupported curve samples that are dropped");
  v.field("support_window", support_window, "data support scores are averaged over this many curve samples on "
                                            "either side");
  v.field("cut_margin", cut_margin, "drop feature samples lying this x delta beyond a third nearby patch's primitive "
                                    "on the missing-material side (0 = off)");
  v.field("cut_min_points", cut_min_points, "nearest points of a third patch that make it count for the cut");
  v.field("side_fraction", side_fraction, "drop feature samples where one patch's points lie on both sides of the "
                                          "other patch's primitive in more than this fraction (0 = off)");
  v.field("side_k", side_k, "nearest points of the two patches that the face-side test uses");
  v.field("side_margin", side_margin, "distance beyond the other primitive that counts as a side in the face-side "
                                      "test (x the patches' noise)");
  v.field("extend_min_side", extend_min_side, "march feature curves beyond their projected points while this many of "
                                              "the nearest points lie on each primitive only (0 = off)");
  v.field("extend_k", extend_k, "nearest input points the data extension of feature curves looks at");
  v.field("min_crossing_angle_deg", min_crossing_angle_deg, "drop curve samples where the two primitives cross at "
                                                            "a smaller angle (degrees; 0 = keep all)");
  v.field("fillet_min_samples", fillet_min_samples, "fewest curve samples of a patch pair for the fillet test (0 = off)");
  v.field("fillet_score", fillet_score, "a pair whose median data support score exceeds this x the patches' RMS is a "
                                        "fillet: its curves are dropped");
  v.field("fillet_min_noise", fillet_min_noise, "pairs whose larger patch RMS is below this x delta are not judged "
                                                "by the fillet test (clean input)");
  v.field("fillet_min_angle_deg", fillet_min_angle_deg, "smallest data dihedral angle of a pair the fillet test "
                                                        "judges (degrees)");
  v.field("delta", delta, "average spacing (length); 0 = computed from the points");
}

namespace {

using Pair = std::array<int, 2>;
using Triple = std::array<int, 3>;

double angle_between(const Vec3& a, const Vec3& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

// Normal of the points of segment `seg` around q (one side of a boundary): the data's own
// estimate, independent of the fitted primitives.
std::optional<Vec3> one_sided_normal(const KdTree& tree, std::span<const int> segment, const Vec3& q, double r,
                                     int seg, std::vector<int>& scratch) {
  tree.radius(q, r, scratch);
  Vec3 mean = Vec3::Zero();
  int n = 0;
  for (int j : scratch)
    if (segment[j] == seg) mean += tree.points()[j], ++n;
  if (n < 6) return std::nullopt;
  mean /= n;
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (int j : scratch)
    if (segment[j] == seg) {
      const Vec3 d = tree.points()[j] - mean;
      C += d * d.transpose();
    }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
  return Vec3(es.eigenvectors().col(0));
}

struct PairWork {
  Pair seg;
  std::vector<int> cand;        // candidate edge ids
  bool accepted = false;
  double data_angle = 0;
  std::vector<Vec3> projected;  // side points moved onto the curve
  std::size_t unsupported = 0;  // curve samples dropped for lack of data support
  std::size_t cut = 0;          // curve samples dropped by the third-patch cut
  std::size_t side = 0;         // curve samples dropped by the face-side test
  std::size_t extended = 0;     // curve samples marched on the data beyond the projected points
  std::size_t filleted = 0;     // curve samples dropped by the fillet test
};

struct Sample {
  Vec3 pos;
  bool supported = false;
  int corner = -1;  // index into the corner list
};

struct Curve {
  Pair seg;
  std::vector<Sample> samples;
  bool closed = false;
};

// The primitives cross at y at least at the smallest sharp-edge angle: two primitives fitted to
// faces that meet tangentially (a fillet and its plane) still intersect near their junction, but
// at a small angle, and the candidate edges' point normals cannot tell (the wide end of the range is
// the candidates' test; |cos| cannot tell 30° from 150°).
bool sharp_at(const Primitive& pa, const Primitive& pb, const Vec3& y, double cos_min) {
  return std::abs(normal_at(pa, y).dot(normal_at(pb, y))) <= cos_min;
}

double segment_distance(const Vec3& c, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double t = std::clamp((c - a).dot(ab) / std::max(ab.squaredNorm(), 1e-300), 0.0, 1.0);
  return (a + t * ab - c).norm();
}

// Whether the data near y shows the edge of primitives pa and pb: of the k nearest input points (any label), at
// least min_side within 2 × noise of each primitive and not of the other, and at most a quarter near neither.
bool data_shows_edge(const KdTree& tree, const Primitive& pa, const Primitive& pb, const Vec3& y, int k, double noise,
                     int min_side, std::vector<int>& idx, std::vector<double>& d2) {
  tree.knn(y, k, idx, d2);
  if (idx.empty() || std::sqrt(d2.front()) > 2 * noise) return false;
  int only_a = 0, only_b = 0, neither = 0;
  for (int j : idx) {
    const Vec3& x = tree.points()[std::size_t(j)];
    const bool na = std::abs(signed_distance(pa, x)) <= 2 * noise, nb = std::abs(signed_distance(pb, x)) <= 2 * noise;
    only_a += na && !nb;
    only_b += nb && !na;
    neither += !na && !nb;
  }
  return only_a >= min_side && only_b >= min_side && 4 * neither <= int(idx.size());
}

struct Marcher {
  const Primitive& pa;
  const Primitive& pb;
  const KdTree& support;             // projected points of the pair
  std::vector<char>& visited;
  const std::vector<std::pair<int, Vec3>>& corners;  // (corner id, position) on this pair's curve
  double h, max_gap, end_support;
  double cos_min;  // cos of the smallest primitive-normal angle of a sharp edge
  std::size_t max_steps;
  std::vector<int> scratch;
  std::size_t newly_visited = 0;
  const KdTree* data = nullptr;  // the input points, for the data extension (nullptr = off)
  int extend_k = 0, extend_min_side = 0;
  double noise = 0;
  std::size_t extended = 0;
  std::vector<double> scratch_d2 = {};

  void mark(const Vec3& y) {
    support.radius(y, h, scratch);
    for (int k : scratch)
      if (!visited[k]) visited[k] = 1, ++newly_visited;
  }

  // Walks from y0 along ±tangent; stops at a corner, a gap, a loop closure or a failed projection.
  std::vector<Sample> walk(const Vec3& y0, double dir, bool& closed) {
    std::vector<Sample> out;
    Vec3 t_prev = dir * intersection_tangent(pa, pb, y0);
    if (t_prev.isZero()) return out;
    Vec3 y = y0;
    double length = 0;
    int misses = 0;  // consecutive samples beyond the projected points where the data shows no edge
    for (std::size_t step = 0; step < max_steps; ++step) {
      Vec3 t = intersection_tangent(pa, pb, y);
      if (t.isZero()) break;
      if (t.dot(t_prev) < 0) t = -t;
      const auto yn = project_to_intersection(pa, pb, y + h * t);
      if (!yn) break;
      const double moved = (*yn - y).norm();
      if (moved > 2 * h || moved < 0.1 * h) break;  // jumped to another branch or stalled
      if (!sharp_at(pa, pb, *yn, cos_min)) break;
      for (const auto& [id, c] : corners)
        if (segment_distance(c, y, *yn) <= 0.25 * h || (c - *yn).norm() <= 0.5 * h) {
          out.push_back({c, true, id});
          support.radius(c, h + end_support, scratch);  // the rest near the corner belongs to this curve
          for (int k : scratch)
            if (!visited[k]) visited[k] = 1, ++newly_visited;
          return out;
        }
      double d2 = 0;
      support.nearest(*yn, &d2);
      const double ds = std::sqrt(d2);
      bool on_data = false;
      if (ds > max_gap) {
        if (!data) break;
        // On the data: gaps up to max_gap where it shows no edge are bridged, as between projected points; the
        // unsupported end is trimmed afterwards.
        if (data_shows_edge(*data, pa, pb, *yn, extend_k, noise, extend_min_side, scratch, scratch_d2)) on_data = true, misses = 0;
        else if (++misses * h > max_gap) break;
      }
      length += moved;
      if (length > 3 * h && (*yn - y0).norm() < 0.75 * h) {
        closed = true;
        return out;
      }
      mark(*yn);
      extended += on_data;
      out.push_back({*yn, ds <= end_support || on_data, -1});
      t_prev = (*yn - y) / moved;
      y = *yn;
    }
    return out;
  }
};

void trim_unsupported(std::vector<Sample>& s) {
  while (!s.empty() && s.back().corner < 0 && !s.back().supported) s.pop_back();
  std::size_t first = 0;
  while (first < s.size() && s[first].corner < 0 && !s[first].supported) ++first;
  s.erase(s.begin(), s.begin() + std::ptrdiff_t(first));
}

// How far the data near y lies on the missing-material side of the corner that primitives a and
// b form there (length; <= 0 when the data fills the corner). With outward-oriented signed
// distances d_a, d_b the solid near a convex edge is {max(d_a, d_b) <= 0} and near a concave one
// {min(d_a, d_b) <= 0}; on a real edge the nearest points are on that surface up to the noise, but
// where the patches' true junction is a band the GA absorbed (a chamfer, an end cap) the corner
// of the two extended primitives lies off the data by the band's depth.
double missing_support(const FeatureInput& in, const std::vector<double>& sign, const KdTree& tree, int a, int b,
                       const Vec3& y, int k, std::vector<int>& idx, std::vector<double>& d2) {
  // Only the two patches' own points: a third patch's near a corner lies inside both primitives
  // without any band, and the GA gives an absorbed band's points to the two patches.
  tree.knn(y, 2 * k, idx, d2);
  std::erase_if(idx, [&](int j) { return in.segment[std::size_t(j)] != a && in.segment[std::size_t(j)] != b; });
  if (idx.size() > std::size_t(k)) idx.resize(std::size_t(k));
  if (idx.empty()) return 0.0;
  const Primitive& pa = in.primitives[std::size_t(a)];
  const Primitive& pb = in.primitives[std::size_t(b)];
  Vec3 c = Vec3::Zero();
  for (int j : idx) c += in.points[std::size_t(j)];
  c /= double(idx.size());
  // Convex when the data's centroid is inside both primitives.
  const bool convex = sign[a] * signed_distance(pa, c) + sign[b] * signed_distance(pb, c) < 0;
  double sum = 0;
  for (int j : idx) {
    const Vec3& x = in.points[std::size_t(j)];
    const double da = sign[a] * signed_distance(pa, x), db = sign[b] * signed_distance(pb, x);
    sum += convex ? -std::max(da, db) : std::min(da, db);
  }
  return sum / double(idx.size());
}

// The median of missing_support over the own samples of a pair's curves, and their count. On a real sharp edge
// the noise gives it a negative bias: the support points nearest the edge on face a lie below b's primitive
// (d_b < 0), so max(d_a, d_b) >= d_a and its mean exceeds 0 by about 0.1-0.5 x the RMS at a right angle. Across
// a fillet (a torus blending a plane and a cylinder) that the GA split between its two neighbours, the data lies
// inside the corner by the fillet's sagitta, which cancels that bias even when the sagitta is below the noise.
std::pair<double, std::size_t> median_support(const FeatureInput& in, const std::vector<double>& sign,
                                              const KdTree& tree, int a, int b, const std::vector<Curve>& curves,
                                              int k) {
  std::vector<double> scores;
  std::vector<int> idx;
  std::vector<double> d2;
  for (const Curve& cv : curves)
    for (const Sample& q : cv.samples)
      if (q.corner < 0) scores.push_back(missing_support(in, sign, tree, a, b, q.pos, k, idx, d2));
  const std::size_t count = scores.size();
  return {median(std::move(scores)), count};
}

// How far y lies beyond the primitive of a third patch near it, on the missing-material side (length; <= 0 when
// no third patch is near or y is on the part's side of every one). Near a true corner the a-b curve runs inside
// the third face's solid up to the corner; across a band that the GA fitted as its own patch c but whose narrow
// stretches it gave to a and b, the corner of a and b lies beyond c's surface by the band's depth.
double third_patch_cut(const FeatureInput& in, const std::vector<double>& sign, const KdTree& tree, int a, int b,
                       const Vec3& y, int k, int min_points, std::vector<int>& idx, std::vector<double>& d2) {
  tree.knn(y, k, idx, d2);
  std::map<int, int> third;  // patch -> points among the k nearest
  Vec3 c = Vec3::Zero();
  int own = 0;
  for (int j : idx) {
    const int s = in.segment[std::size_t(j)];
    if (s == a || s == b) c += in.points[std::size_t(j)], ++own;
    else if (s >= 0) ++third[s];
  }
  if (own == 0 || third.empty()) return 0.0;
  c /= double(own);
  const Primitive& pa = in.primitives[std::size_t(a)];
  const Primitive& pb = in.primitives[std::size_t(b)];
  const bool convex = sign[a] * signed_distance(pa, c) + sign[b] * signed_distance(pb, c) < 0;
  double worst = 0.0;
  for (const auto& [s, count] : third) {
    if (count < min_points) continue;
    const double d = sign[s] * signed_distance(in.primitives[std::size_t(s)], y);
    worst = std::max(worst, convex ? d : -d);
  }
  return worst;
}

// How far a curve sample of the pair (a, b) runs through the middle of a face instead of along its border: for each
// of the two patches, the smaller of the fractions of its nearby points (on their own primitive within 2 × noise)
// that lie more than `margin` on either side of the other patch's primitive; the larger of the two (0 on a true
// edge, where each face lies on one side of the other's surface; up to 0.5 across a face).
double two_sided_fraction(const FeatureInput& in, const KdTree& tree, int a, int b, const Vec3& y, int k, double noise,
                          double margin, std::vector<int>& idx, std::vector<double>& d2) {
  tree.knn(y, 2 * k, idx, d2);
  std::erase_if(idx, [&](int j) { return in.segment[std::size_t(j)] != a && in.segment[std::size_t(j)] != b; });
  if (idx.size() > std::size_t(k)) idx.resize(std::size_t(k));
  double worst = 0.0;
  for (const auto [own, other] : {Pair{a, b}, Pair{b, a}}) {
    const Primitive& po = in.primitives[std::size_t(own)];
    const Primitive& pt = in.primitives[std::size_t(other)];
    int on = 0, above = 0, below = 0;
    for (int j : idx) {
      if (in.segment[std::size_t(j)] != own) continue;
      const Vec3& x = in.points[std::size_t(j)];
      if (std::abs(signed_distance(po, x)) > 2 * noise) continue;
      ++on;
      const double d = signed_distance(pt, x);
      above += d > margin;
      below += d < -margin;
    }
    if (on > 0) worst = std::max(worst, double(std::min(above, below)) / on);
  }
  return worst;
}

// The larger RMS of the pair's two patches (0 when stage 2 gave none): the noise scale of the tests below.
double pair_rms(const FeatureInput& in, int a, int b) {
  return in.segment_rms.empty() ? 0.0 : std::max(in.segment_rms[std::size_t(a)], in.segment_rms[std::size_t(b)]);
}

// keep[i] = 0 where the mean of score_of(position) over sample i's own neighbours (window samples either side,
// wrapping on a closed curve; corner samples skipped) exceeds limit; 1 elsewhere, corners included.
template <class ScoreOf>
std::vector<char> keep_below_windowed(const Curve& cv, int window, double limit, ScoreOf&& score_of) {
  const std::size_t ns = cv.samples.size();
  std::vector<double> score(ns, 0.0);
  std::vector<char> own(ns, 0);
  for (std::size_t i = 0; i < ns; ++i)
    if (cv.samples[i].corner < 0) own[i] = 1, score[i] = score_of(cv.samples[i].pos);
  std::vector<char> keep(ns, 1);
  const auto w = std::ptrdiff_t(std::max(0, window));
  for (std::size_t i = 0; i < ns; ++i) {
    if (!own[i]) continue;
    double sum = 0;
    int count = 0;
    for (std::ptrdiff_t o = -w; o <= w; ++o) {
      std::ptrdiff_t j = std::ptrdiff_t(i) + o;
      if (cv.closed) j = (j % std::ptrdiff_t(ns) + std::ptrdiff_t(ns)) % std::ptrdiff_t(ns);
      if (j < 0 || j >= std::ptrdiff_t(ns) || !own[std::size_t(j)]) continue;
      sum += score[std::size_t(j)], ++count;
    }
    if (sum / count > limit) keep[i] = 0;
  }
  return keep;
}

// Un-drops runs of fewer than min_run consecutive dropped samples (noise along a real edge; an
// absorbed band runs along the whole edge); returns how many stay dropped.
std::size_t keep_short_gaps(std::vector<char>& keep, bool closed, std::size_t min_run) {
  const std::size_t n = keep.size();
  if (n == 0) return 0;
  std::size_t start = 0;
  if (closed) {  // start at a kept sample so that a run across the seam is counted whole
    while (start < n && !keep[start]) ++start;
    if (start == n) return n;
  }
  std::size_t dropped = 0;
  for (std::size_t t = 0; t < n;) {
    if (keep[(start + t) % n]) {
      ++t;
      continue;
    }
    std::size_t len = 0;
    while (t + len < n && !keep[(start + t + len) % n]) ++len;
    if (len < min_run)
      for (std::size_t q = 0; q < len; ++q) keep[(start + t + q) % n] = 1;
    else
      dropped += len;
    t += len;
  }
  return dropped;
}

// Splits a curve at its samples without data support; pieces keep at least two own samples.
std::vector<Curve> split_unsupported(const Curve& cv, const std::vector<char>& keep) {
  const std::size_t n = cv.samples.size();
  if (std::all_of(keep.begin(), keep.end(), [](char k) { return k; })) return {cv};
  std::size_t start = 0;
  if (cv.closed)  // start right after a dropped sample so that the run across the seam stays whole
    while (keep[start]) ++start;
  std::vector<Curve> out;
  Curve piece{cv.seg, {}, false};
  auto flush = [&] {
    const auto own = std::count_if(piece.samples.begin(), piece.samples.end(), [](const Sample& q) { return q.corner < 0; });
    if (own >= 2) out.push_back(piece);
    piece.samples.clear();
  };
  for (std::size_t t = 0; t < n; ++t) {
    const std::size_t i = (start + t) % n;
    if (keep[i]) piece.samples.push_back(cv.samples[i]);
    else flush();
  }
  flush();
  return out;
}

// Replaces each curve by the pieces keep_of(curve) keeps (runs of fewer than min_run dropped samples are kept:
// noise along a real edge); returns how many samples were dropped.
template <class KeepOf>
std::size_t drop_sample_runs(std::vector<Curve>& curves, std::size_t min_run, KeepOf&& keep_of) {
  std::vector<Curve> kept;
  std::size_t dropped = 0;
  for (const Curve& cv : curves) {
    std::vector<char> keep = keep_of(cv);
    dropped += keep_short_gaps(keep, cv.closed, min_run);
    for (Curve& piece : split_unsupported(cv, keep)) kept.push_back(std::move(piece));
  }
  curves = std::move(kept);
  return dropped;
}

}  // namespace

void validate(const FeatureParams& params) {
  if (params.min_angle_deg <= 0 || params.max_angle_deg >= 180 || params.min_angle_deg >= params.max_angle_deg)
    throw UsageError("features: need 0 < min_angle_deg < max_angle_deg < 180");
  if (params.spacing <= 0 || params.max_gap <= 0) throw UsageError("features: spacing and max_gap must be > 0");
  if (!(params.cut_margin >= 0)) throw UsageError("features: cut_margin must be >= 0 (0 = off)");
  if (params.cut_min_points < 1) throw UsageError("features: cut_min_points must be >= 1");
  if (!(params.side_fraction >= 0 && params.side_fraction < 0.5))
    throw UsageError("features: side_fraction must be in [0, 0.5) (0 = off)");
  if (params.side_k < 4) throw UsageError("features: side_k must be >= 4");
  if (params.extend_min_side < 0) throw UsageError("features: extend_min_side must be >= 0 (0 = off)");
  if (params.extend_k < 4) throw UsageError("features: extend_k must be >= 4");
  if (!(params.side_margin > 0)) throw UsageError("features: side_margin must be > 0");
  if (params.fillet_min_samples < 0) throw UsageError("features: fillet_min_samples must be >= 0 (0 = off)");
  if (!(params.fillet_min_angle_deg >= 0 && params.fillet_min_angle_deg < 180))
    throw UsageError("features: fillet_min_angle_deg must be in [0, 180)");
  if (!std::isfinite(params.fillet_score)) throw UsageError("features: fillet_score must be finite");
  if (!(params.fillet_min_noise > 0)) throw UsageError("features: fillet_min_noise must be > 0");
  if (!(params.min_crossing_angle_deg >= 0 && params.min_crossing_angle_deg < 90))
    throw UsageError("features: min_crossing_angle_deg must be in [0, 90)");
}

FeatureResult detect_features(Context& ctx, const FeatureInput& in, const FeatureParams& params) {
  const std::size_t n = in.points.size();
  if (in.normals.size() != n || in.segment.size() != n)
    throw InputError("features: points, normals and segment ids must have the same length");
  if (!in.segment_rms.empty() && in.segment_rms.size() != in.primitives.size())
    throw InputError("features: segment_rms must have one entry per primitive");
  for (int s : in.segment)
    if (s >= int(in.primitives.size()))
      throw InputError("features: segment id " + std::to_string(s) + " has no primitive (" +
                       std::to_string(in.primitives.size()) + " given)");
  validate(params);

  FeatureResult res;
  std::vector<Vec3> pts(in.points.begin(), in.points.end());
  if (n < 2) return res;
  const double delta = params.delta > 0 ? params.delta : average_spacing(ctx, pts);
  res.diagnostics.delta = delta;
  ctx.report("features", 0.0);
  const KdTree tree(pts);
  const double diag = bounding_box(pts).diagonal();
  const double deg = std::numbers::pi / 180.0;
  // Off: above any |cos|, rounding included, so that main's curves are unchanged.
  const double cos_min = params.min_crossing_angle_deg > 0 ? std::cos(params.min_crossing_angle_deg * deg) : 2.0;

  // Orientation of each primitive's normal_at relative to the input normals of its patch.
  std::vector<double> sign(in.primitives.size(), 0.0);
  for (std::size_t i = 0; i < n; ++i)
    if (in.segment[i] >= 0) sign[in.segment[i]] += in.normals[i].dot(normal_at(in.primitives[in.segment[i]], in.points[i]));
  for (double& s : sign) s = s < 0 ? -1.0 : 1.0;

  // Candidate edges, grouped by patch pair.
  std::map<Pair, std::size_t> pair_index;
  std::vector<PairWork> pairs;
  for (std::size_t e = 0; e < in.edges.size(); ++e) {
    const auto [i, j] = in.edges[e];
    if (i < 0 || j < 0 || std::size_t(i) >= n || std::size_t(j) >= n)
      throw InputError("features: graph edge " + std::to_string(e) + " refers to a missing point");
    const int si = in.segment[i], sj = in.segment[j];
    if (si < 0 || sj < 0 || si == sj) continue;
    const double a = angle_between(in.normals[i], in.normals[j]);
    if (a < params.min_angle_deg * deg || a > params.max_angle_deg * deg) continue;
    const Pair key{std::min(si, sj), std::max(si, sj)};
    auto [it, fresh] = pair_index.emplace(key, pairs.size());
    if (fresh) pairs.push_back(PairWork{key, {}, false, 0, {}});
    pairs[it->second].cand.push_back(int(e));
    ++res.diagnostics.candidate_edges;
  }
  res.diagnostics.pairs = pairs.size();

  std::vector<double> rms_sorted;
  for (double r : in.segment_rms)
    if (r > 0) rms_sorted.push_back(r);
  std::sort(rms_sorted.begin(), rms_sorted.end());
  const double median_rms = rms_sorted.empty() ? 0.0 : rms_sorted[rms_sorted.size() / 2];

  // Validate each pair on the data and project its side points onto the intersection curve.
  parallel_for(ctx, pairs.size(), [&](std::size_t k) {
    PairWork& pw = pairs[k];
    const auto [a, b] = pw.seg;
    const Primitive& pa = in.primitives[a];
    const Primitive& pb = in.primitives[b];
    std::vector<int> scratch;
    std::vector<double> angles;
    const std::size_t stride = std::max<std::size_t>(1, pw.cand.size() / 64);
    for (std::size_t c = 0; c < pw.cand.size(); c += stride) {
      auto [i, j] = in.edges[pw.cand[c]];
      if (in.segment[i] != a) std::swap(i, j);
      const auto ni = one_sided_normal(tree, in.segment, in.points[i], params.pca_radius * delta, a, scratch);
      const auto nj = one_sided_normal(tree, in.segment, in.points[j], params.pca_radius * delta, b, scratch);
      if (ni && nj) angles.push_back(std::acos(std::min(1.0, std::abs(ni->dot(*nj)))));
    }
    if (angles.empty()) return;
    std::nth_element(angles.begin(), angles.begin() + std::ptrdiff_t(angles.size() / 2), angles.end());
    pw.data_angle = angles[angles.size() / 2];
    const bool free_form = !in.segment_rms.empty() && median_rms > 0 &&
                           (in.segment_rms[a] > params.max_rms_ratio * median_rms ||
                            in.segment_rms[b] > params.max_rms_ratio * median_rms);
    const double need = (free_form ? params.min_angle_deg : params.min_data_angle_deg) * deg;
    if (pw.data_angle < need) return;
    pw.accepted = true;
    // Noise moves side points off the curve too: allow 3 RMS on top of the δ-based reach.
    const double noise = pair_rms(in, a, b);
    const double reach = params.max_projection * delta + 3 * noise;
    for (int e : pw.cand)
      for (int v : in.edges[e]) {
        const auto y = project_to_intersection(pa, pb, in.points[v]);
        if (y && (*y - in.points[v]).norm() <= reach && sharp_at(pa, pb, *y, cos_min))
          pw.projected.push_back(*y);
      }
  });
  ctx.report("features", 0.3);
  std::map<Pair, bool> accepted;
  for (const PairWork& pw : pairs) {
    accepted[pw.seg] = pw.accepted;
    if (!pw.accepted) ++res.diagnostics.pairs_rejected;
    res.diagnostics.projected += pw.projected.size();
  }
  auto is_feature_pair = [&](int a, int b) {
    const auto it = accepted.find(Pair{std::min(a, b), std::max(a, b)});
    return it != accepted.end() && it->second;
  };

  // Corners: points whose graph neighbourhood touches three patches that pairwise form features.
  std::vector<std::vector<int>> adj(n);
  for (const Edge& e : in.edges) adj[e[0]].push_back(e[1]), adj[e[1]].push_back(e[0]);
  std::map<Triple, std::vector<int>> corner_seeds;
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<int> segs;
    if (in.segment[i] >= 0) segs.push_back(in.segment[i]);
    for (int j : adj[i])
      if (in.segment[j] >= 0) segs.push_back(in.segment[j]);
    std::sort(segs.begin(), segs.end());
    segs.erase(std::unique(segs.begin(), segs.end()), segs.end());
    if (segs.size() < 3) continue;
    for (std::size_t x = 0; x < segs.size(); ++x)
      for (std::size_t y = x + 1; y < segs.size(); ++y)
        for (std::size_t z = y + 1; z < segs.size(); ++z)
          if (is_feature_pair(segs[x], segs[y]) && is_feature_pair(segs[y], segs[z]) &&
              is_feature_pair(segs[x], segs[z]))
            corner_seeds[Triple{segs[x], segs[y], segs[z]}].push_back(int(i));
  }
  struct Corner {
    Triple seg;
    Vec3 pos;
  };
  std::vector<Corner> corners;
  const double corner_r = params.corner_radius * delta;
  for (const auto& [tri, seeds] : corner_seeds) {
    std::vector<char> used(seeds.size(), 0);
    for (std::size_t s = 0; s < seeds.size(); ++s) {
      if (used[s]) continue;
      Vec3 c = Vec3::Zero();
      int m = 0;
      for (std::size_t t = s; t < seeds.size(); ++t)
        if (!used[t] && (in.points[seeds[t]] - in.points[seeds[s]]).norm() <= 2 * corner_r)
          used[t] = 1, c += in.points[seeds[t]], ++m;
      c /= m;
      const auto y = project_to_corner(in.primitives[tri[0]], in.primitives[tri[1]], in.primitives[tri[2]], c);
      if (!y || (*y - c).norm() > corner_r) continue;
      bool dup = false;
      for (const Corner& o : corners) dup |= o.seg == tri && (o.pos - *y).norm() <= corner_r;
      if (!dup) corners.push_back({tri, *y});
    }
  }

  // March along each accepted pair's curve from its projected points, resampling at spacing h.
  const double h = params.spacing * delta;
  std::vector<std::vector<Curve>> pair_curves(pairs.size());
  parallel_for(ctx, pairs.size(), [&](std::size_t k) {
    PairWork& pw = pairs[k];
    if (!pw.accepted || pw.projected.empty()) return;
    const auto [a, b] = pw.seg;
    // Drop projections past a corner: beyond it the edge belongs to the third patch.
    std::vector<std::pair<int, Vec3>> my_corners;
    for (std::size_t c = 0; c < corners.size(); ++c) {
      const Triple& t = corners[c].seg;
      if (std::count(t.begin(), t.end(), a) == 0 || std::count(t.begin(), t.end(), b) == 0) continue;
      my_corners.emplace_back(int(c), corners[c].pos);
      const int third = t[0] != a && t[0] != b ? t[0] : (t[1] != a && t[1] != b ? t[1] : t[2]);
      const Primitive& pc = in.primitives[third];
      double side = 0;
      for (int e : pw.cand)
        for (int v : in.edges[e])
          if ((in.points[v] - corners[c].pos).norm() <= 4 * corner_r) side += signed_distance(pc, in.points[v]);
      if (side == 0) continue;
      std::erase_if(pw.projected, [&](const Vec3& y) {
        return (y - corners[c].pos).norm() <= 4 * corner_r && signed_distance(pc, y) * side < 0;
      });
    }
    if (pw.projected.empty()) return;
    const KdTree support(pw.projected);
    std::vector<char> visited(pw.projected.size(), 0);
    const double noise = pair_rms(in, a, b);
    Marcher m{in.primitives[a], in.primitives[b], support, visited, my_corners, h, params.max_gap * delta + 3 * noise,
              params.end_support * delta, cos_min, std::size_t(8 * diag / h) + 16, {}, 0};
    if (params.extend_min_side > 0) {
      m.data = &tree;
      m.extend_k = params.extend_k;
      m.extend_min_side = params.extend_min_side;
      m.noise = std::max(noise, params.support_min_noise * delta);
    }
    for (std::size_t s = 0; s < pw.projected.size(); ++s) {
      if (visited[s]) continue;
      m.newly_visited = 0;
      const Vec3 y0 = pw.projected[s];
      m.mark(y0);
      if (!visited[s]) visited[s] = 1, ++m.newly_visited;
      Curve cv{pw.seg, {}, false};
      std::vector<Sample> fwd = m.walk(y0, 1.0, cv.closed);
      std::vector<Sample> bwd;
      if (!cv.closed) bwd = m.walk(y0, -1.0, cv.closed);
      cv.closed = cv.closed && bwd.empty();
      cv.samples.assign(bwd.rbegin(), bwd.rend());
      cv.samples.push_back({y0, true, -1});
      cv.samples.insert(cv.samples.end(), fwd.begin(), fwd.end());
      if (!cv.closed) trim_unsupported(cv.samples);
      const auto own = std::count_if(cv.samples.begin(), cv.samples.end(), [](const Sample& q) { return q.corner < 0; });
      if (m.newly_visited < std::size_t(params.min_support) || own < 2) continue;
      pair_curves[k].push_back(std::move(cv));
    }
    pw.extended = m.extended;
  });
  ctx.report("features", 0.9);

  for (const PairWork& pw : pairs) res.diagnostics.extended_samples += pw.extended;
  // Fillet test: drop every curve of a pair whose data fills the primitives' corner along its whole length.
  if (params.fillet_min_samples > 0)
    parallel_for(ctx, pairs.size(), [&](std::size_t k) {
      if (pair_curves[k].empty() || pairs[k].data_angle < params.fillet_min_angle_deg * deg) return;
      const auto [a, b] = pairs[k].seg;
      const double noise = pair_rms(in, a, b);
      // The real edge's negative bias is the noise's: on clean input both scores are about 0.
      if (noise < params.fillet_min_noise * delta) return;
      std::size_t own = 0;
      for (const Curve& cv : pair_curves[k])
        own += std::size_t(std::count_if(cv.samples.begin(), cv.samples.end(), [](const Sample& q) { return q.corner < 0; }));
      if (own < std::size_t(params.fillet_min_samples)) return;
      const auto [median, count] = median_support(in, sign, tree, a, b, pair_curves[k], params.support_k);
      if (median <= params.fillet_score * noise) return;
      pairs[k].filleted = count;
      pair_curves[k].clear();
    });
  for (const PairWork& pw : pairs) res.diagnostics.fillet_samples += pw.filleted;

  const std::size_t min_run = std::size_t(std::max(1, params.support_min_run));
  // Data support: drop the samples of curves that run where the data does not (the corner of two
  // extended primitives across a band the GA absorbed into them). Scores are averaged over a window
  // along the curve: a band the GA absorbed runs along the edge, the noise of one sample's
  // neighbourhood does not.
  if (params.support_rms > 0) {
    parallel_for(ctx, pairs.size(), [&](std::size_t k) {
      if (pair_curves[k].empty()) return;
      const auto [a, b] = pairs[k].seg;
      // On clean input the patches' RMS is their primitives' approximation error, not noise: the
      // floor keeps the test from cutting curves between primitives that approximate a fillet.
      const double limit = params.support_rms * std::max(pair_rms(in, a, b), params.support_min_noise * delta);
      std::vector<int> idx;
      std::vector<double> d2;
      pairs[k].unsupported = drop_sample_runs(pair_curves[k], min_run, [&](const Curve& cv) {
        return keep_below_windowed(cv, params.support_window, limit, [&](const Vec3& y) {
          return missing_support(in, sign, tree, a, b, y, params.support_k, idx, d2);
        });
      });
    });
    for (const PairWork& pw : pairs) res.diagnostics.unsupported_samples += pw.unsupported;
  }

  // Third-patch cut: drop the runs of samples that lie beyond a nearby third patch's surface.
  if (params.cut_margin > 0) {
    const double margin = params.cut_margin * delta;
    parallel_for(ctx, pairs.size(), [&](std::size_t k) {
      if (pair_curves[k].empty()) return;
      const auto [a, b] = pairs[k].seg;
      std::vector<int> idx;
      std::vector<double> d2;
      pairs[k].cut = drop_sample_runs(pair_curves[k], min_run, [&](const Curve& cv) {
        std::vector<char> keep(cv.samples.size(), 1);
        for (std::size_t i = 0; i < cv.samples.size(); ++i)
          if (cv.samples[i].corner < 0 &&
              third_patch_cut(in, sign, tree, a, b, cv.samples[i].pos, params.support_k, params.cut_min_points, idx,
                              d2) > margin)
            keep[i] = 0;
        return keep;
      });
    });
    for (const PairWork& pw : pairs) res.diagnostics.cut_samples += pw.cut;
  }

  // Face-side test: drop the runs of samples where one patch's points lie on both sides of the other's primitive.
  if (params.side_fraction > 0) {
    parallel_for(ctx, pairs.size(), [&](std::size_t k) {
      if (pair_curves[k].empty()) return;
      const auto [a, b] = pairs[k].seg;
      const double noise = std::max(pair_rms(in, a, b), params.support_min_noise * delta);
      std::vector<int> idx;
      std::vector<double> d2;
      pairs[k].side = drop_sample_runs(pair_curves[k], min_run, [&](const Curve& cv) {
        return keep_below_windowed(cv, params.support_window, params.side_fraction, [&](const Vec3& y) {
          return two_sided_fraction(in, tree, a, b, y, params.side_k, noise, params.side_margin * noise, idx, d2);
        });
      });
    });
    for (const PairWork& pw : pairs) res.diagnostics.side_samples += pw.side;
  }

  // Assemble: corners first, then the curves' own samples, in pair order (deterministic).
  auto add_point = [&](const Vec3& p, int sa, int sb, int sc, int curve) {
    Vec3 na = sign[sa] * normal_at(in.primitives[sa], p);
    Vec3 nb = sign[sb] * normal_at(in.primitives[sb], p);
    Vec3 nsum = na + nb;
    if (sc >= 0) nsum += sign[sc] * normal_at(in.primitives[sc], p);
    res.positions.push_back(p);
    res.normal_a.push_back(na);
    res.normal_b.push_back(nb);
    res.normal.push_back(nsum.norm() > 1e-12 ? Vec3(nsum.normalized()) : na);
    res.segment_a.push_back(sa);
    res.segment_b.push_back(sb);
    res.segment_c.push_back(sc);
    res.curve.push_back(curve);
    return int(res.positions.size() - 1);
  };
  for (const Corner& c : corners) res.corners.push_back(add_point(c.pos, c.seg[0], c.seg[1], c.seg[2], -1));
  int curve_id = 0;
  for (const auto& list : pair_curves)
    for (const Curve& cv : list) {
      std::vector<int> ids;
      for (const Sample& s : cv.samples)
        ids.push_back(s.corner >= 0 ? res.corners[s.corner] : add_point(s.pos, cv.seg[0], cv.seg[1], -1, curve_id));
      for (std::size_t q = 0; q + 1 < ids.size(); ++q) res.curves.edges.push_back({ids[q], ids[q + 1]});
      std::size_t edges_of_curve = ids.size() - 1;
      if (cv.closed && ids.size() > 2) res.curves.edges.push_back({ids.back(), ids.front()}), ++edges_of_curve;
      res.curves.edge_labels["curve"].insert(res.curves.edge_labels["curve"].end(), edges_of_curve, curve_id);
      ++curve_id;
    }
  res.curves.vertices = res.positions;
  res.diagnostics.curve_count = std::size_t(curve_id);
  res.diagnostics.corner_count = corners.size();
  ctx.report("features", 1.0);
  return res;
}

PointCloud augment_with_features(const PointCloud& cloud, const FeatureResult& f) {
  cloud.check_consistent();
  PointCloud out = cloud;
  const std::size_t n0 = cloud.size(), m = f.size();
  out.positions.insert(out.positions.end(), f.positions.begin(), f.positions.end());
  if (!out.normals.empty() || n0 == 0) out.normals.insert(out.normals.end(), f.normal.begin(), f.normal.end());
  if (!out.colors.empty()) out.colors.resize(n0 + m, Rgb{255, 0, 0});
  for (auto& [name, v] : out.labels) v.resize(n0 + m, -1);
  for (auto& [name, v] : out.scalars) v.resize(n0 + m, 0.0);
  auto& seg = out.labels["segment"];
  seg.resize(n0, -1);
  seg.insert(seg.end(), f.segment_a.begin(), f.segment_a.end());
  auto& flag = out.labels["is_feature"];
  flag.resize(n0, 0);
  flag.resize(n0 + m, 1);
  std::fill(flag.begin() + std::ptrdiff_t(n0), flag.end(), 1);
  return out;
}

std::size_t keep_features(FeatureResult& f, const std::vector<char>& keep) {
  const std::size_t m = f.size();
  if (keep.size() != m)
    throw InternalError("keep_features: " + std::to_string(keep.size()) + " flags for " + std::to_string(m) + " points");
  std::vector<int> new_index(m, -1);
  FeatureResult out;
  out.diagnostics = f.diagnostics;
  for (std::size_t i = 0; i < m; ++i) {
    if (!keep[i]) continue;
    new_index[i] = int(out.positions.size());
    out.positions.push_back(f.positions[i]);
    out.normal.push_back(f.normal[i]);
    out.normal_a.push_back(f.normal_a[i]);
    out.normal_b.push_back(f.normal_b[i]);
    out.segment_a.push_back(f.segment_a[i]);
    out.segment_b.push_back(f.segment_b[i]);
    out.segment_c.push_back(f.segment_c[i]);
    out.curve.push_back(f.curve[i]);
  }
  const std::size_t removed = m - out.positions.size();
  if (removed == 0) return 0;
  for (int c : f.corners)
    if (new_index[std::size_t(c)] >= 0) out.corners.push_back(new_index[std::size_t(c)]);
  const std::vector<int>* label = nullptr;
  if (auto it = f.curves.edge_labels.find("curve"); it != f.curves.edge_labels.end()) label = &it->second;
  std::vector<int>& out_label = out.curves.edge_labels["curve"];
  for (std::size_t e = 0; e < f.curves.edges.size(); ++e) {
    const int a = new_index[std::size_t(f.curves.edges[e][0])], b = new_index[std::size_t(f.curves.edges[e][1])];
    if (a < 0 || b < 0) continue;
    out.curves.edges.push_back({a, b});
    out_label.push_back(label && e < label->size() ? (*label)[e] : -1);
  }
  out.curves.vertices = out.positions;
  out.diagnostics.corner_count = out.corners.size();
  f = std::move(out);
  return removed;
}

}  // namespace primrecon
