// Test and benchmark parts built in code with exact primitives, labels and sharp edges: a box,
// a capped cylinder, a cylinder with a cone frustum and a sphere zone (geometry in the paper's
// normalised frame: longest side 1). Shared by tests/test_features*.cpp, tests/test_denoise*.cpp
// and bench/bench_features*.cpp, bench/bench_denoise*.cpp.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/random.hpp"
#include "core/types.hpp"
#include "primitives/primitive.hpp"
#include "spatial/kdtree.hpp"

#include <Eigen/Dense>

#include <cmath>
#include <functional>
#include <numbers>
#include <string>
#include <vector>

namespace primrecon::testshapes {

struct Face {
  Primitive prim;
  double orient = 1;  // outward normal = orient * normal_at(prim, x)
  double area = 0;
  std::function<Vec3(Rng&)> sample;
};

struct EdgeCurve {
  double length = 0;
  std::function<Vec3(double)> at;  // t in [0, 1]
};

struct Shape {
  std::string name;
  std::vector<Face> faces;
  std::vector<EdgeCurve> edges;
  int corners = 0;
};

inline constexpr double kPi = std::numbers::pi;

inline Primitive make_plane(Vec3 o, Vec3 n) { return {PrimitiveType::plane, o, n.normalized(), 0, 0}; }

inline Vec3 circle(const Vec3& c, double r, double t) {
  return c + r * Vec3(std::cos(2 * kPi * t), std::sin(2 * kPi * t), 0);
}

inline EdgeCurve circle_edge(double z, double r) {
  return {2 * kPi * r, [z, r](double t) { return circle(Vec3(0, 0, z), r, t); }};
}

inline Face disc(double z, double r, double up) {
  return {make_plane(Vec3(0, 0, z), Vec3(0, 0, up)), 1, kPi * r * r, [z, r](Rng& g) {
            const double rr = r * std::sqrt(uniform01(g)), t = uniform01(g);
            return Vec3(circle(Vec3(0, 0, z), rr, t));
          }};
}

inline Face cylinder_band(double r, double z0, double z1) {
  return {{PrimitiveType::cylinder, Vec3::Zero(), Vec3::UnitZ(), r, 0}, 1, 2 * kPi * r * (z1 - z0),
          [=](Rng& g) {
            const double t = uniform01(g), z = z0 + (z1 - z0) * uniform01(g);
            return Vec3(circle(Vec3(0, 0, z), r, t));
          }};
}

// Box with half extents e; 6 faces, 12 edges, 8 corners.
inline Shape box(Vec3 e = Vec3(0.5, 0.4, 0.3)) {
  Shape s{"box", {}, {}, 8};
  for (int ax = 0; ax < 3; ++ax)
    for (double sg : {-1.0, 1.0}) {
      const int u = (ax + 1) % 3, v = (ax + 2) % 3;
      Vec3 o = Vec3::Zero(), nrm = Vec3::Zero();
      o[ax] = sg * e[ax];
      nrm[ax] = sg;
      s.faces.push_back({make_plane(o, nrm), 1, 4 * e[u] * e[v], [=](Rng& g) {
                           Vec3 p = o;
                           p[u] = e[u] * (2 * uniform01(g) - 1);
                           p[v] = e[v] * (2 * uniform01(g) - 1);
                           return p;
                         }});
    }
  for (int ax = 0; ax < 3; ++ax)  // edges parallel to axis ax
    for (double su : {-1.0, 1.0})
      for (double sv : {-1.0, 1.0}) {
        const int u = (ax + 1) % 3, v = (ax + 2) % 3;
        s.edges.push_back({2 * e[ax], [=](double t) {
                             Vec3 p;
                             p[ax] = e[ax] * (2 * t - 1);
                             p[u] = su * e[u];
                             p[v] = sv * e[v];
                             return p;
                           }});
      }
  return s;
}

// Cylinder of radius 0.3, z in [-0.5, 0.5], with both caps: two plane–cylinder circles.
inline Shape capped_cylinder() {
  Shape s{"capped_cylinder", {}, {}, 0};
  s.faces = {cylinder_band(0.3, -0.5, 0.5), disc(-0.5, 0.3, -1), disc(0.5, 0.3, 1)};
  s.edges = {circle_edge(-0.5, 0.3), circle_edge(0.5, 0.3)};
  return s;
}

// Cylinder r = 0.5, z in [-0.4, 0], under a 45° cone frustum up to z = 0.3 (radius 0.2), both
// capped: plane–cylinder, cylinder–cone and cone–plane edges.
inline Shape cone_on_cylinder() {
  Shape s{"cone_on_cylinder", {}, {}, 0};
  const double r = 0.5, apex = 0.5, top = 0.3, alpha = kPi / 4;
  const double L1 = (apex - top) / std::cos(alpha), L2 = apex / std::cos(alpha);
  Face cone{{PrimitiveType::cone, Vec3(0, 0, apex), -Vec3::UnitZ(), 0, alpha}, 1,
            kPi * std::sin(alpha) * (L2 * L2 - L1 * L1), [=](Rng& g) {
              const double L = std::sqrt(L1 * L1 + uniform01(g) * (L2 * L2 - L1 * L1)), t = uniform01(g);
              const double z = apex - L * std::cos(alpha), rr = L * std::sin(alpha);
              return Vec3(circle(Vec3(0, 0, z), rr, t));
            }};
  s.faces = {cylinder_band(r, -0.4, 0.0), cone, disc(-0.4, r, -1), disc(top, 0.2, 1)};
  s.edges = {circle_edge(-0.4, r), circle_edge(0.0, r), circle_edge(top, 0.2)};
  return s;
}

// Sphere r = 0.5 cut by z = ±0.3: two plane–sphere circles of radius 0.4 (53° dihedral).
inline Shape sphere_zone() {
  Shape s{"sphere_zone", {}, {}, 0};
  const double R = 0.5, h = 0.3;
  Face sph{{PrimitiveType::sphere, Vec3::Zero(), Vec3::UnitZ(), R, 0}, 1, 2 * kPi * R * 2 * h, [=](Rng& g) {
             const double z = -h + 2 * h * uniform01(g), t = uniform01(g);
             return Vec3(circle(Vec3(0, 0, z), std::sqrt(R * R - z * z), t));
           }};
  s.faces = {sph, disc(-h, 0.4, -1), disc(h, 0.4, 1)};
  s.edges = {circle_edge(-h, 0.4), circle_edge(h, 0.4)};
  return s;
}

inline std::vector<Shape> all_shapes() { return {box(), capped_cylinder(), cone_on_cylinder(), sphere_zone()}; }

struct Sampled {
  std::vector<Vec3> clean, points, normals;  // normals: exact outward normals at the clean points
  std::vector<int> segment;
};

// n area-uniform samples, plus isotropic Gaussian noise of sigma = noise × bbox diagonal.
inline Sampled sample(const Shape& s, std::size_t n, double noise, std::uint64_t seed) {
  Sampled out;
  double total = 0;
  for (const Face& f : s.faces) total += f.area;
  Rng g = make_rng(seed, 7);
  std::vector<double> cdf;
  double acc = 0;
  for (const Face& f : s.faces) cdf.push_back(acc += f.area / total);
  for (std::size_t i = 0; i < n; ++i) {
    const double u = uniform01(g);
    int f = 0;
    while (f + 1 < int(cdf.size()) && u > cdf[f]) ++f;
    const Vec3 p = s.faces[f].sample(g);
    out.clean.push_back(p);
    out.normals.push_back(s.faces[f].orient * normal_at(s.faces[f].prim, p));
    out.segment.push_back(f);
  }
  const double sigma = noise * bounding_box(out.clean).diagonal();
  for (const Vec3& p : out.clean)
    out.points.push_back(p + sigma * Vec3(standard_normal(g), standard_normal(g), standard_normal(g)));
  return out;
}

// n points uniform along the sharp edges.
inline std::vector<Vec3> sample_edges(const Shape& s, std::size_t n, std::uint64_t seed = 3) {
  double total = 0;
  for (const EdgeCurve& e : s.edges) total += e.length;
  Rng g = make_rng(seed, 11);
  std::vector<Vec3> out;
  for (std::size_t i = 0; i < n; ++i) {
    double u = uniform01(g) * total;
    std::size_t k = 0;
    while (k + 1 < s.edges.size() && u > s.edges[k].length) u -= s.edges[k++].length;
    out.push_back(s.edges[k].at(std::min(1.0, u / s.edges[k].length)));
  }
  return out;
}

// Distance to the true surface: the primitive distance of the face of the nearest dense sample.
class SurfaceDistance {
 public:
  SurfaceDistance(const Shape& s, std::size_t dense = 200000) : shape_(s), ref_(sample(s, dense, 0, 99)), tree_(ref_.clean) {}
  double operator()(const Vec3& x) const {
    const int k = tree_.nearest(x);
    return std::abs(signed_distance(shape_.faces[ref_.segment[k]].prim, x));
  }

 private:
  Shape shape_;
  Sampled ref_;
  KdTree tree_;
};

// Least-squares refit of a primitive to noisy points (Levenberg–Marquardt on the signed distance,
// numeric Jacobian, started from the exact primitive): what stage 2 would hand over. rms gets the
// RMS residual.
inline Primitive refit(const Primitive& start, const std::vector<Vec3>& pts, double* rms = nullptr) {
  auto unpack = [&](const Eigen::VectorXd& q) {
    Primitive p = start;
    p.origin = q.segment<3>(0);
    p.axis = q.segment<3>(3).normalized();
    p.radius = q[6];
    p.angle = q[7];
    return p;
  };
  Eigen::VectorXd q(8);
  q << start.origin, start.axis, start.radius, start.angle;
  const std::size_t stride = std::max<std::size_t>(1, pts.size() / 3000);
  auto residuals = [&](const Eigen::VectorXd& x) {
    const Primitive p = unpack(x);
    std::vector<double> r;
    for (std::size_t i = 0; i < pts.size(); i += stride) r.push_back(signed_distance(p, pts[i]));
    return Eigen::Map<Eigen::VectorXd>(r.data(), Eigen::Index(r.size())).eval();
  };
  double lambda = 1e-3;
  Eigen::VectorXd r = residuals(q);
  for (int it = 0; it < 30; ++it) {
    Eigen::MatrixXd J(r.size(), 8);
    for (int k = 0; k < 8; ++k) {
      Eigen::VectorXd qk = q;
      qk[k] += 1e-7;
      J.col(k) = (residuals(qk) - r) / 1e-7;
    }
    const Eigen::MatrixXd A = J.transpose() * J;
    const Eigen::VectorXd b = J.transpose() * r;
    Eigen::MatrixXd Ad = A;
    Ad.diagonal().array() += lambda * (A.diagonal().array() + 1e-9);
    const Eigen::VectorXd step = Ad.ldlt().solve(-b);
    Eigen::VectorXd qn = q + step;
    qn.segment<3>(3).normalize();
    const Eigen::VectorXd rn = residuals(qn);
    if (rn.squaredNorm() < r.squaredNorm()) {
      q = qn, r = rn, lambda *= 0.3;
      if (step.norm() < 1e-12) break;
    } else {
      lambda *= 10;
    }
  }
  if (rms) *rms = std::sqrt(r.squaredNorm() / double(std::max<Eigen::Index>(1, r.size())));
  return unpack(q);
}

// Refits every face of the shape to its noisy points; rms per face.
inline std::vector<Primitive> refit_all(const Shape& s, const Sampled& d, std::vector<double>& rms) {
  std::vector<Primitive> out;
  rms.assign(s.faces.size(), 0.0);
  for (std::size_t f = 0; f < s.faces.size(); ++f) {
    std::vector<Vec3> pts;
    for (std::size_t i = 0; i < d.points.size(); ++i)
      if (d.segment[i] == int(f)) pts.push_back(d.points[i]);
    out.push_back(refit(s.faces[f].prim, pts, &rms[f]));
  }
  return out;
}

// Primitive normals of the noisy points, oriented like the true outward normals.
inline std::vector<Vec3> primitive_normals(const Sampled& d, const std::vector<Primitive>& prims) {
  std::vector<Vec3> n;
  for (std::size_t i = 0; i < d.points.size(); ++i) {
    Vec3 v = normal_at(prims[d.segment[i]], d.points[i]);
    n.push_back(v.dot(d.normals[i]) < 0 ? Vec3(-v) : v);
  }
  return n;
}

// A symmetric kNN graph as edge list (i < j, each once).
inline std::vector<Edge> knn_graph(Context& ctx, const std::vector<Vec3>& pts, int k = 8) {
  const KdTree tree(pts);
  const KnnTable t = tree.knn_self(ctx, k);
  std::vector<Edge> e;
  for (std::size_t i = 0; i < pts.size(); ++i)
    for (int c = 0; c < k; ++c) {
      const int j = t.row(i)[c];
      if (j >= 0 && int(i) != j) e.push_back({std::min(int(i), j), std::max(int(i), j)});
    }
  std::sort(e.begin(), e.end());
  e.erase(std::unique(e.begin(), e.end()), e.end());
  return e;
}

}  // namespace primrecon::testshapes
