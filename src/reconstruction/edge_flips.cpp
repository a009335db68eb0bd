// SPDX-License-Identifier: GPL-3.0-or-later
#include "reconstruction/edge_flips.hpp"

#include "core/errors.hpp"
#include "core/mesh_topology.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>

namespace primrecon {

namespace {

struct EdgeFaces {
  int f[2] = {-1, -1};
  void replace(int from, int to) { f[f[0] == from ? 0 : 1] = to; }
};

class FlipMesh {
 public:
  explicit FlipMesh(TriangleMesh& m, const std::vector<Vec3>* normals = nullptr, double min_cos = -1.0)
      : m_(m), normals_(normals), min_cos_(min_cos) {
    edges_.reserve(m.faces.size() * 2);
    for (std::size_t fi = 0; fi < m.faces.size(); ++fi)
      for (int c = 0; c < 3; ++c) {
        EdgeFaces& e = edges_[undirected_edge_key(m.faces[fi][c], m.faces[fi][(c + 1) % 3])];
        e.f[e.f[0] < 0 ? 0 : 1] = int(fi);
      }
  }

  Vec3 normal(const Triangle& t) const {
    const Vec3 n = (v(t[1]) - v(t[0])).cross(v(t[2]) - v(t[0]));
    const double len = n.norm();
    return len > 0 ? Vec3(n / len) : Vec3::Zero();
  }
  static double angle(const Vec3& a, const Vec3& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); }
  // Twice the area over the squared longest edge: 0.87 for an equilateral triangle, 0 for a needle.
  double shape(const Triangle& t) const {
    const Vec3 e0 = v(t[1]) - v(t[0]), e1 = v(t[2]) - v(t[1]), e2 = v(t[0]) - v(t[2]);
    const double longest = std::max({e0.squaredNorm(), e1.squaredNorm(), e2.squaredNorm()});
    return longest > 0 ? e0.cross(e2).norm() / longest : 0.0;
  }

  // Dihedral angle at edge (a, b) when the face on one side is replaced by `n_here` (face `here`).
  double dihedral(int a, int b, int here, const Vec3& n_here) const {
    const auto it = edges_.find(undirected_edge_key(a, b));
    if (it == edges_.end()) return 0;
    const int other = it->second.f[0] == here ? it->second.f[1] : it->second.f[0];
    return other < 0 ? 0 : angle(n_here, normal(m_.faces[std::size_t(other)]));
  }

  // Tries to flip the edge (a, b); returns the gain (0 when not flipped).
  double try_flip(int a, int b, double min_gain, double min_shape) {
    const auto it = edges_.find(undirected_edge_key(a, b));
    if (it == edges_.end() || it->second.f[1] < 0) return 0;
    int f1 = it->second.f[0], f2 = it->second.f[1];
    // Orient so that f1 = (a, b, c) and f2 = (b, a, d).
    int c = -1, d = -1;
    if (!opposite(f1, a, b, c)) {
      std::swap(f1, f2);
      if (!opposite(f1, a, b, c)) return 0;
    }
    if (!opposite(f2, b, a, d) || c == d || edges_.count(undirected_edge_key(c, d)) || bridges(c, d)) return 0;
    const Triangle n1{c, a, d}, n2{d, b, c};
    const Vec3 o1 = normal(m_.faces[std::size_t(f1)]), o2 = normal(m_.faces[std::size_t(f2)]);
    const Vec3 q1 = normal(n1), q2 = normal(n2);
    // A flip across a quad that is not convex seen along its mean normal folds one new face over
    // its neighbours (a self-intersection); both new faces must face the old ones' way.
    const Vec3 mean = o1 + o2;
    if (q1.isZero() || q2.isZero() || q1.dot(mean) <= 0 || q2.dot(mean) <= 0) return 0;
    // Nor may a new face be a needle: a feature point lying on the new diagonal would touch it.
    if (shape(n1) < min_shape || shape(n2) < min_shape) return 0;
    // Quad edges: c-a and b-c were in f1, a-d and d-b in f2.
    const double before = angle(o1, o2) + dihedral(c, a, f1, o1) + dihedral(b, c, f1, o1) +
                          dihedral(a, d, f2, o2) + dihedral(d, b, f2, o2);
    const double after = angle(q1, q2) + dihedral(c, a, f1, q1) + dihedral(b, c, f1, q2) +
                         dihedral(a, d, f2, q1) + dihedral(d, b, f2, q2);
    const double gain = before - after;
    if (!(gain >= min_gain)) return 0;
    apply(a, b, c, d, f1, f2);
    return gain;
  }

  // A needle face along a feature curve (three consecutive feature points, or a chord that skips
  // one) overlaps its neighbours. Flipping its longest edge removes it when both new faces are
  // better shaped and face the way the neighbour across that edge does (the needle's own normal
  // means nothing). Returns whether it flipped.
  bool try_needle_flip(int f1, double min_shape) {
    const Triangle t = m_.faces[std::size_t(f1)];
    const double old_shape = shape(t);
    if (old_shape >= min_shape) return false;
    int longest = 0;
    double len = -1;
    for (int k = 0; k < 3; ++k) {
      const double l = (v(t[(k + 1) % 3]) - v(t[k])).squaredNorm();
      if (l > len) {
        len = l;
        longest = k;
      }
    }
    const int a = t[longest], b = t[(longest + 1) % 3], c = t[(longest + 2) % 3];
    const auto it = edges_.find(undirected_edge_key(a, b));
    if (it == edges_.end() || it->second.f[1] < 0) return false;
    const int f2 = it->second.f[0] == f1 ? it->second.f[1] : it->second.f[0];
    int d = -1;
    if (!opposite(f2, b, a, d) || c == d || edges_.count(undirected_edge_key(c, d)) || bridges(c, d)) return false;
    const Triangle n1{c, a, d}, n2{d, b, c};
    const Vec3 ref = normal(m_.faces[std::size_t(f2)]);
    if (shape(m_.faces[std::size_t(f2)]) < min_shape || normal(n1).dot(ref) <= 0 || normal(n2).dot(ref) <= 0)
      return false;
    if (std::min(shape(n1), shape(n2)) <= old_shape) return false;
    apply(a, b, c, d, f1, f2);
    return true;
  }

  // A face turned against its own vertices' normals is a fold (the dual's connectivity on vertices
  // that moved from where the diagram saw them). Flips one of its edges when both new faces agree
  // with their vertices' normals. Returns whether it flipped.
  bool try_unfold(int f1, const std::vector<Vec3>& vertex_normals) {
    auto agrees = [&](const Triangle& t) {
      const Vec3 m = vertex_normals[std::size_t(t[0])] + vertex_normals[std::size_t(t[1])] +
                     vertex_normals[std::size_t(t[2])];
      return normal(t).dot(m) > 0;
    };
    const Triangle t = m_.faces[std::size_t(f1)];
    if (agrees(t)) return false;
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3], c = t[(k + 2) % 3];
      const auto it = edges_.find(undirected_edge_key(a, b));
      if (it == edges_.end() || it->second.f[1] < 0) continue;
      const int f2 = it->second.f[0] == f1 ? it->second.f[1] : it->second.f[0];
      int d = -1;
      if (!opposite(f2, b, a, d) || c == d || edges_.count(undirected_edge_key(c, d))) continue;
      const Triangle n1{c, a, d}, n2{d, b, c};
      if (!agrees(n1) || !agrees(n2) || shape(n1) <= 0 || shape(n2) <= 0) continue;
      apply(a, b, c, d, f1, f2);
      return true;
    }
    return false;
  }

 private:
  const Vec3& v(int i) const { return m_.vertices[std::size_t(i)]; }
  // The vertex of face f opposite the directed edge (a, b), when f contains a -> b.
  bool opposite(int f, int a, int b, int& out) const {
    const Triangle& t = m_.faces[std::size_t(f)];
    for (int k = 0; k < 3; ++k)
      if (t[k] == a && t[(k + 1) % 3] == b) {
        out = t[(k + 2) % 3];
        return true;
      }
    return false;
  }

  // f1 = (a, b, c) and f2 = (b, a, d) become (c, a, d) and (d, b, c).
  void apply(int a, int b, int c, int d, int f1, int f2) {
    edges_.erase(undirected_edge_key(a, b));
    edges_[undirected_edge_key(a, d)].replace(f2, f1);
    edges_[undirected_edge_key(b, c)].replace(f1, f2);
    EdgeFaces& cd = edges_[undirected_edge_key(c, d)];
    cd.f[0] = f1;
    cd.f[1] = f2;
    m_.faces[std::size_t(f1)] = {c, a, d};
    m_.faces[std::size_t(f2)] = {d, b, c};
  }

  // Whether an edge c-d would join two sheets (vertex normals too far apart).
  bool bridges(int c, int d) const {
    if (!normals_ || min_cos_ <= -1.0) return false;
    const Vec3& nc = (*normals_)[std::size_t(c)];
    const Vec3& nd = (*normals_)[std::size_t(d)];
    return nc.dot(nd) < min_cos_ * nc.norm() * nd.norm();
  }

  TriangleMesh& m_;
  const std::vector<Vec3>* normals_;
  double min_cos_;
  std::unordered_map<std::uint64_t, EdgeFaces> edges_;
};

}  // namespace

void validate(const EdgeFlipParams& params) {
  if (!(params.max_normal_angle > 0 && params.max_normal_angle <= 180))
    throw UsageError("flips max_normal_angle must be in (0, 180] degrees (got " + std::to_string(params.max_normal_angle) + ")");
  if (params.max_passes < 0)
    throw UsageError("flips max_passes must be >= 0 (got " + std::to_string(params.max_passes) + ")");
}

EdgeFlipResult flip_edges_to_features(TriangleMesh& mesh, const std::vector<char>& zone, const EdgeFlipParams& params,
                                      const std::vector<Vec3>& vertex_normals) {
  validate(params);
  EdgeFlipResult r;
  if (mesh.faces.empty()) return r;
  const bool with_normals = vertex_normals.size() == mesh.vertices.size();
  FlipMesh fm(mesh, with_normals ? &vertex_normals : nullptr,
              params.max_normal_angle >= 180 ? -1.0 : std::cos(params.max_normal_angle * M_PI / 180));
  if (with_normals) {
    for (int pass = 0; pass < params.max_passes; ++pass) {
      std::size_t flipped = 0;
      for (std::size_t fi = 0; fi < mesh.faces.size(); ++fi) flipped += fm.try_unfold(int(fi), vertex_normals);
      r.fold_flips += flipped;
      if (flipped == 0) break;
    }
  }
  if (params.min_gain <= 0) return r;
  for (r.passes = 0; r.passes < params.max_passes;) {
    ++r.passes;
    std::size_t flipped = 0;
    // Faces are visited by index and their edges in order: the same mesh always flips the same way.
    for (std::size_t fi = 0; fi < mesh.faces.size(); ++fi) {
      for (int c = 0; c < 3; ++c) {
        const Triangle t = mesh.faces[fi];
        const int a = t[c], b = t[(c + 1) % 3];
        if (a > b) continue;  // each interior edge once per visit of its lower-index side
        if (!zone[std::size_t(a)] && !zone[std::size_t(b)] && !zone[std::size_t(t[(c + 2) % 3])]) continue;
        const double gain = fm.try_flip(a, b, params.min_gain, params.min_shape);
        if (gain > 0) {
          ++flipped;
          r.gain += gain;
        }
      }
    }
    r.flips += flipped;
    if (flipped == 0) break;
  }
  for (int pass = 0; pass < params.max_passes; ++pass) {
    std::size_t flipped = 0;
    for (std::size_t fi = 0; fi < mesh.faces.size(); ++fi) {
      const Triangle& t = mesh.faces[fi];
      if (zone[std::size_t(t[0])] || zone[std::size_t(t[1])] || zone[std::size_t(t[2])])
        flipped += fm.try_needle_flip(int(fi), params.min_shape);
    }
    r.needle_flips += flipped;
    if (flipped == 0) break;
  }
  return r;
}

}  // namespace primrecon
