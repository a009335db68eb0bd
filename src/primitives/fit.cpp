// SPDX-License-Identifier: GPL-3.0-or-later
#include "primitives/fit.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace primrecon {

namespace {

// The patch copied into contiguous arrays, evenly subsampled to params.max_points.
struct Patch {
  std::vector<Vec3> p, n;
  Vec3 centroid = Vec3::Zero();
  double diagonal = 0.0;
};

Patch gather(const FitData& data, const FitParams& params) {
  Patch patch;
  const std::size_t m = data.size();
  const std::size_t cap = std::size_t(std::max(params.max_points, 16));
  const double stride = m > cap ? double(m) / double(cap) : 1.0;
  const std::size_t count = m > cap ? cap : m;
  patch.p.reserve(count);
  if (data.has_normals()) patch.n.reserve(count);
  Box3 box;
  for (std::size_t k = 0; k < count; ++k) {
    const std::size_t i = std::min(m - 1, std::size_t(double(k) * stride));
    patch.p.push_back(data.point(i));
    if (data.has_normals()) patch.n.push_back(data.normal(i));
    box.extend(patch.p.back());
    patch.centroid += patch.p.back();
  }
  if (count) patch.centroid /= double(count);
  patch.diagonal = box.diagonal();
  return patch;
}

Vec3 perpendicular(const Vec3& a) {
  const Vec3 t = std::abs(a.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  return a.cross(t).normalized();
}

Fit evaluate(const Patch& patch, const Primitive& prim) {
  Fit f;
  f.primitive = prim;
  double sd = 0, sa = 0;
  const PreparedPrimitive pp(prim);
  for (std::size_t i = 0; i < patch.p.size(); ++i) {
    Vec3 m;
    const double d = pp.distance(patch.p[i], &m);
    sd += d * d;
    if (!patch.n.empty()) {
      const double c = std::min(1.0, std::abs(patch.n[i].dot(m)));
      const double a = std::acos(c);
      sa += a * a;
    }
  }
  const double m = double(std::max<std::size_t>(1, patch.p.size()));
  f.rms = std::sqrt(sd / m);
  f.normal_rms = patch.n.empty() ? 0.0 : std::sqrt(sa / m);
  f.valid = std::isfinite(f.rms);
  return f;
}

int parameter_count(PrimitiveType t) {
  switch (t) {
    case PrimitiveType::plane: return 3;
    case PrimitiveType::sphere: return 4;
    case PrimitiveType::cylinder: return 5;
    case PrimitiveType::cone: return 6;
  }
  return 3;
}

// Local parametrisation around `base`: d = 0 is base itself; directions move in the tangent
// plane of the unit sphere, so no constraint is needed.
Primitive perturb(const Primitive& base, const Vec3& e1, const Vec3& e2, const Eigen::VectorXd& d) {
  Primitive p = base;
  switch (base.type) {
    case PrimitiveType::plane:
      p.axis = (base.axis + d[0] * e1 + d[1] * e2).normalized();
      p.origin = base.origin + d[2] * base.axis;
      break;
    case PrimitiveType::sphere:
      p.origin = base.origin + Vec3(d[0], d[1], d[2]);
      p.radius = base.radius + d[3];
      break;
    case PrimitiveType::cylinder:
      p.axis = (base.axis + d[0] * e1 + d[1] * e2).normalized();
      p.origin = base.origin + d[2] * e1 + d[3] * e2;
      p.radius = base.radius + d[4];
      break;
    case PrimitiveType::cone:
      p.origin = base.origin + Vec3(d[0], d[1], d[2]);
      p.axis = (base.axis + d[3] * e1 + d[4] * e2).normalized();
      p.angle = base.angle + d[5];
      break;
  }
  return p;
}

double cost_of(const Patch& patch, const Primitive& prim, Eigen::VectorXd* r = nullptr) {
  double c = 0;
  const PreparedPrimitive pp(prim);
  for (std::size_t i = 0; i < patch.p.size(); ++i) {
    const double d = pp.distance(patch.p[i]);
    if (r) (*r)[Eigen::Index(i)] = d;
    c += d * d;
  }
  return c;
}

// The normal equations A = JᵀJ, g = Jᵀr of the residuals r (signed distances) and their analytic
// Jacobian J with respect to the local parameters of perturb() at d = 0 (e1, e2 as given to
// perturb; the derivatives of the unit axis along e1/e2 are e1/e2 themselves, the tangent plane of
// the unit sphere). Returns Σ r². Measured (docs/method.md, Stage 2): a forward-difference
// Jacobian cost k extra distance passes per iteration, and a dynamic GEMM on the m × k Jacobian a
// fifth of the GA's time; fixed 6 × 6 accumulation costs neither.
using Normal6 = Eigen::Matrix<double, 6, 6>;
using Vector6 = Eigen::Matrix<double, 6, 1>;
double normal_equations(const Patch& patch, const Primitive& cur, const Vec3& e1, const Vec3& e2, int k, Normal6& A,
                        Vector6& g) {
  A.setZero();
  g.setZero();
  Vector6 J = Vector6::Zero();
  const Vec3& a = cur.axis;
  const double c = std::cos(cur.angle), s = std::sin(cur.angle);
  double cost = 0;
  for (std::size_t i = 0; i < patch.p.size(); ++i) {
    const Vec3 v = patch.p[i] - cur.origin;
    double d = 0;
    switch (cur.type) {
      case PrimitiveType::plane:
        d = v.dot(a);
        J[0] = v.dot(e1);
        J[1] = v.dot(e2);
        J[2] = -1.0;
        break;
      case PrimitiveType::sphere: {
        const double len = v.norm();
        const Vec3 u = len > 0 ? Vec3(v / len) : Vec3::UnitZ();
        d = len - cur.radius;
        J[0] = -u.x();
        J[1] = -u.y();
        J[2] = -u.z();
        J[3] = -1.0;
        break;
      }
      case PrimitiveType::cylinder:
      case PrimitiveType::cone: {
        const double h = v.dot(a);
        const Vec3 w = v - h * a;
        const double rho = w.norm();
        const Vec3 u = rho > 0 ? Vec3(w / rho) : e1;
        const double ue1 = u.dot(e1), ue2 = u.dot(e2);
        if (cur.type == PrimitiveType::cylinder) {
          d = rho - cur.radius;
          J[0] = -h * ue1;
          J[1] = -h * ue2;
          J[2] = -ue1;
          J[3] = -ue2;
          J[4] = -1.0;
        } else if (h * c + rho * s < 0) {  // behind the apex: the distance is −|v|
          const double len = v.norm();
          d = -len;
          const Vec3 dir = len > 0 ? Vec3(v / len) : Vec3::Zero();
          J[0] = dir.x();
          J[1] = dir.y();
          J[2] = dir.z();
          J[3] = J[4] = J[5] = 0.0;
        } else {
          d = rho * c - h * s;
          const Vec3 go = -c * u + s * a;
          J[0] = go.x();
          J[1] = go.y();
          J[2] = go.z();
          J[3] = -h * ue1 * c - v.dot(e1) * s;
          J[4] = -h * ue2 * c - v.dot(e2) * s;
          J[5] = -rho * s - h * c;
        }
        break;
      }
    }
    for (int a2 = 0; a2 < k; ++a2) {
      g[a2] += J[a2] * d;
      for (int b2 = 0; b2 <= a2; ++b2) A(a2, b2) += J[a2] * J[b2];
    }
    cost += d * d;
  }
  for (int a2 = 0; a2 < k; ++a2)
    for (int b2 = 0; b2 < a2; ++b2) A(b2, a2) = A(a2, b2);
  return cost;
}

// Levenberg–Marquardt with the analytic Jacobian above.
Fit levenberg_marquardt(const Patch& patch, Primitive cur, const FitParams& params) {
  const int max_iterations = params.max_iterations;
  const int k = parameter_count(cur.type);
  Normal6 A6;
  Vector6 g6;
  double cost = cost_of(patch, cur);
  double lambda = 1e-3;
  int it = 0;
  for (; it < max_iterations && std::isfinite(cost); ++it) {
    const Vec3 e1 = perpendicular(cur.axis), e2 = cur.axis.cross(e1);
    normal_equations(patch, cur, e1, e2, k, A6, g6);
    const Eigen::MatrixXd A = A6.topLeftCorner(k, k);
    const Eigen::VectorXd g = g6.head(k);
    bool accepted = false;
    double new_cost = cost;
    for (int tries = 0; tries < 12 && !accepted; ++tries) {
      Eigen::MatrixXd D = A;
      for (int j = 0; j < k; ++j) D(j, j) += lambda * (A(j, j) + 1e-12);
      const Eigen::VectorXd step = D.ldlt().solve(-g);
      const Primitive cand = perturb(cur, e1, e2, step);
      new_cost = step.allFinite() ? cost_of(patch, cand) : std::numeric_limits<double>::infinity();
      if (new_cost < cost) {
        cur = cand;
        accepted = true;
        lambda = std::max(lambda * 0.3, 1e-12);
      } else {
        lambda *= 10;
      }
    }
    if (!accepted) break;
    const double gain = cost - new_cost;
    cost = new_cost;
    if (gain <= params.tolerance * cost + 1e-300) break;  // further gains are far below the noise
  }
  Fit f = evaluate(patch, cur);
  f.iterations = it;
  return f;
}

// Moves the origin of axial primitives to the axis point nearest the centroid (readable output).
void canonicalise(Primitive& p, const Vec3& centroid) {
  if (p.type == PrimitiveType::cylinder) p.origin += (centroid - p.origin).dot(p.axis) * p.axis;
  if (p.type == PrimitiveType::sphere) p.radius = std::abs(p.radius);
}

// Algebraic circle fit (Kåsa) of 2D points, centred and scaled for conditioning.
bool circle_fit(const std::vector<Eigen::Vector2d>& q, Eigen::Vector2d& centre, double& radius) {
  if (q.size() < 3) return false;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& x : q) mean += x;
  mean /= double(q.size());
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const auto& x0 : q) {
    const Eigen::Vector2d x = x0 - mean;
    const Eigen::Vector3d row(2 * x.x(), 2 * x.y(), 1.0);
    A += row * row.transpose();
    b += row * x.squaredNorm();
  }
  const Eigen::Vector3d s = A.ldlt().solve(b);
  if (!s.allFinite()) return false;
  centre = mean + s.head<2>();
  const double r2 = s[2] + s.head<2>().squaredNorm();
  if (!(r2 > 0)) return false;
  radius = std::sqrt(r2);
  return true;
}

bool degenerate(const Fit& f, const Patch& patch, const FitParams& params) {
  if (!f.valid) return true;
  const Primitive& p = f.primitive;
  const double far = params.max_radius * std::max(patch.diagonal, 1e-300);
  const double min_angle = params.min_cone_angle * std::numbers::pi / 180.0;
  switch (p.type) {
    case PrimitiveType::plane: return false;
    case PrimitiveType::sphere:
    case PrimitiveType::cylinder: return !(p.radius > 0 && p.radius < far);
    case PrimitiveType::cone:
      return !(p.angle > min_angle && p.angle < std::numbers::pi / 2 - min_angle) ||
             !((p.origin - patch.centroid).norm() < far);
  }
  return true;
}

Fit invalid() { return Fit{}; }

Fit plane_from(const Patch& patch) {
  if (patch.p.size() < 3) return invalid();
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const Vec3& x : patch.p) C += (x - patch.centroid) * (x - patch.centroid).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
  Primitive prim;
  prim.type = PrimitiveType::plane;
  prim.origin = patch.centroid;
  prim.axis = es.eigenvectors().col(0).normalized();
  // Orient the plane normal with the point normals when they exist (sign is otherwise arbitrary).
  double agree = 0;
  for (const Vec3& n : patch.n) agree += n.dot(prim.axis);
  if (agree < 0) prim.axis = -prim.axis;
  return evaluate(patch, prim);
}

Fit sphere_from(const Patch& patch, const FitParams& params) {
  if (patch.p.size() < 4) return invalid();
  const double s = 1.0 / std::max(patch.diagonal, 1e-300);
  Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
  Eigen::Vector4d b = Eigen::Vector4d::Zero();
  for (const Vec3& x0 : patch.p) {
    const Vec3 x = (x0 - patch.centroid) * s;
    const Eigen::Vector4d row(2 * x.x(), 2 * x.y(), 2 * x.z(), 1.0);
    A += row * row.transpose();
    b += row * x.squaredNorm();
  }
  const Eigen::Vector4d sol = A.ldlt().solve(b);
  if (!sol.allFinite()) return invalid();
  const double r2 = sol[3] + sol.head<3>().squaredNorm();
  if (!(r2 > 0)) return invalid();
  Primitive prim;
  prim.type = PrimitiveType::sphere;
  prim.origin = patch.centroid + sol.head<3>() / s;
  prim.radius = std::sqrt(r2) / s;
  if (!(prim.radius < params.max_radius * patch.diagonal)) return invalid();
  Fit f = levenberg_marquardt(patch, prim, params);
  canonicalise(f.primitive, patch.centroid);
  return f;
}

Fit cylinder_around(const Patch& patch, const Vec3& axis, const FitParams& params) {
  const Vec3 e1 = perpendicular(axis), e2 = axis.cross(e1);
  std::vector<Eigen::Vector2d> q;
  q.reserve(patch.p.size());
  for (const Vec3& x : patch.p) q.emplace_back((x - patch.centroid).dot(e1), (x - patch.centroid).dot(e2));
  Eigen::Vector2d c;
  double r;
  if (!circle_fit(q, c, r) || !(r < params.max_radius * patch.diagonal)) return invalid();
  Primitive prim;
  prim.type = PrimitiveType::cylinder;
  prim.axis = axis.normalized();
  prim.origin = patch.centroid + c.x() * e1 + c.y() * e2;
  prim.radius = r;
  Fit f = levenberg_marquardt(patch, prim, params);
  canonicalise(f.primitive, patch.centroid);
  return f;
}

Fit cylinder_from(const Patch& patch, const FitParams& params) {
  if (patch.p.size() < 5) return invalid();
  std::vector<Vec3> axes;
  if (!patch.n.empty()) {
    // The normals of a cylinder are all perpendicular to its axis: the axis is the null
    // direction of their scatter matrix.
    Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
    for (const Vec3& n : patch.n) M += n * n.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(M);
    axes.push_back(es.eigenvectors().col(0));
  } else {
    Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
    for (const Vec3& x : patch.p) C += (x - patch.centroid) * (x - patch.centroid).transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
    for (int j = 0; j < 3; ++j) axes.push_back(es.eigenvectors().col(j));
  }
  Fit best;
  for (const Vec3& a : axes) {
    Fit f = cylinder_around(patch, a, params);
    if (f.valid && f.rms < best.rms) best = f;
  }
  return best;
}

Fit cone_from(const Patch& patch, const FitParams& params) {
  if (patch.p.size() < 6 || patch.n.empty()) return invalid();
  // Every tangent plane of a cone passes through its apex: least-squares intersection.
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < patch.p.size(); ++i) {
    const Eigen::Matrix3d nn = patch.n[i] * patch.n[i].transpose();
    A += nn;
    b += nn * (patch.p[i] - patch.centroid);
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> ea(A);
  if (!(ea.eigenvalues()[0] > 1e-6 * ea.eigenvalues()[2])) return invalid();  // a cylinder or a plane
  const Vec3 apex = patch.centroid + Vec3(A.ldlt().solve(b));
  // The directions from the apex to the points make a constant angle with the axis: they lie on
  // a plane whose normal is the axis. Unlike the normals, they need no consistent orientation.
  std::vector<Vec3> u;
  u.reserve(patch.p.size());
  Vec3 umean = Vec3::Zero();
  for (const Vec3& x : patch.p) {
    const double len = (x - apex).norm();
    if (len > 1e-12 * patch.diagonal) u.push_back((x - apex) / len), umean += u.back();
  }
  if (u.size() < 6) return invalid();
  umean /= double(u.size());
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const Vec3& d : u) C += (d - umean) * (d - umean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> ec(C);
  Vec3 axis = ec.eigenvectors().col(0).normalized();
  if (umean.dot(axis) < 0) axis = -axis;
  double sum_angle = 0;
  for (const Vec3& d : u) sum_angle += std::acos(std::clamp(d.dot(axis), -1.0, 1.0));
  sum_angle *= double(patch.p.size()) / double(u.size());
  Primitive prim;
  prim.type = PrimitiveType::cone;
  prim.origin = apex;
  prim.axis = axis;
  prim.angle = sum_angle / double(patch.p.size());
  if (!std::isfinite(prim.angle) || !apex.allFinite()) return invalid();
  return levenberg_marquardt(patch, prim, params);
}

// The cone or cylinder that touches a sphere fit along the middle circle of a narrow ring band, when
// the patch is such a band; invalid otherwise. A narrow band of a cone or a cylinder (a chamfer, a
// short rim) is fitted as well by the sphere tangent to it along that circle, within noise, and the
// sphere then wins on complexity: the band's meridian deviates from the sphere by only
// w²/(8R). Seen from the sphere's centre, such a band's points lie on a small circle of directions
// around an axis (polar angle θ0, spread ≈ the band's angular width); a spherical cap or a large
// spherical zone spans a wide range of polar angles. The tangent cone has its apex on that axis at
// R / cos θ0 from the centre and half-angle 90° − θ0 (a cylinder at the equator).
Fit tangent_band(const Patch& patch, const Primitive& sphere, const FitParams& params) {
  if (!(params.ring_band_deg > 0) || patch.p.size() < 6) return invalid();
  std::vector<Vec3> u;
  u.reserve(patch.p.size());
  Vec3 umean = Vec3::Zero();
  for (const Vec3& x : patch.p) {
    const double len = (x - sphere.origin).norm();
    if (!(len > 0)) return invalid();
    u.push_back((x - sphere.origin) / len);
    umean += u.back();
  }
  umean /= double(u.size());
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const Vec3& d : u) C += (d - umean) * (d - umean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
  Vec3 a = es.eigenvectors().col(0).normalized();
  if (umean.dot(a) < 0) a = -a;
  double sum = 0, sum2 = 0;
  for (const Vec3& d : u) {
    const double t = std::acos(std::clamp(d.dot(a), -1.0, 1.0));
    sum += t, sum2 += t * t;
  }
  const double m = double(u.size()), theta0 = sum / m;
  const double width = std::sqrt(12.0 * std::max(0.0, sum2 / m - theta0 * theta0));  // uniform-band width
  // A ring, not a cap: narrow, and its polar angles stay away from the pole.
  if (!(width < params.ring_band_deg * std::numbers::pi / 180.0) || !(theta0 > width)) return invalid();
  Primitive prim;
  const double min_angle = params.min_cone_angle * std::numbers::pi / 180.0;
  if (std::abs(std::numbers::pi / 2 - theta0) < min_angle) {
    prim.type = PrimitiveType::cylinder;
    prim.axis = a;
    prim.origin = sphere.origin;
    prim.radius = sphere.radius * std::sin(theta0);
  } else {
    prim.type = PrimitiveType::cone;
    // Polar angle measured from the side of the axis the band is nearer to.
    const double t = theta0 < std::numbers::pi / 2 ? theta0 : std::numbers::pi - theta0;
    const Vec3 dir = theta0 < std::numbers::pi / 2 ? a : Vec3(-a);
    prim.origin = sphere.origin + dir * (sphere.radius / std::cos(t));
    prim.axis = -dir;  // from the apex back towards the band
    prim.angle = std::numbers::pi / 2 - t;
  }
  Fit f = levenberg_marquardt(patch, prim, params);
  canonicalise(f.primitive, patch.centroid);
  return f;
}

int complexity_rank(PrimitiveType t) { return parameter_count(t) - 3; }

double noise_floor(const FitParams& params, const Patch& patch) {
  return params.noise > 0 ? params.noise : 1e-3 * std::max(patch.diagonal, 1e-300);
}

Fit checked(Fit f, const Patch& patch, const FitParams& params) {
  if (degenerate(f, patch, params)) f.valid = false;
  return f;
}

}  // namespace

Fit fit_plane(const FitData& data, const FitParams& params) {
  const Patch patch = gather(data, params);
  return plane_from(patch);
}

Fit fit_sphere(const FitData& data, const FitParams& params) {
  const Patch patch = gather(data, params);
  return checked(sphere_from(patch, params), patch, params);
}

Fit fit_cylinder(const FitData& data, const FitParams& params) {
  const Patch patch = gather(data, params);
  return checked(cylinder_from(patch, params), patch, params);
}

Fit fit_cone(const FitData& data, const FitParams& params) {
  const Patch patch = gather(data, params);
  return checked(cone_from(patch, params), patch, params);
}

Fit fit_type(PrimitiveType type, const FitData& data, const FitParams& params) {
  switch (type) {
    case PrimitiveType::plane: return fit_plane(data, params);
    case PrimitiveType::sphere: return fit_sphere(data, params);
    case PrimitiveType::cylinder: return fit_cylinder(data, params);
    case PrimitiveType::cone: return fit_cone(data, params);
  }
  return invalid();
}

double selection_cost(const Fit& fit, double noise, const FitParams& params) {
  if (!fit.valid) return std::numeric_limits<double>::infinity();
  const double nn = std::max(params.normal_noise, 1e-9);
  double c = 1.0 + (fit.rms * fit.rms) / (noise * noise);
  if (std::isfinite(fit.normal_rms)) c += 1.0 + (fit.normal_rms * fit.normal_rms) / (nn * nn);
  return c * std::pow(1.0 + params.margin, complexity_rank(fit.primitive.type));
}

Fit fit_best(const FitData& data, const FitParams& params) {
  const Patch patch = gather(data, params);
  const double noise = noise_floor(params, patch);
  Fit best = plane_from(patch);
  if (!best.valid) return best;
  double best_cost = selection_cost(best, noise, params);
  for (Fit f : {sphere_from(patch, params), cylinder_from(patch, params), cone_from(patch, params)}) {
    f = checked(f, patch, params);
    const double c = selection_cost(f, noise, params);
    if (c < best_cost) {
      best = f;
      best_cost = c;
    }
  }
  if (best.primitive.type == PrimitiveType::sphere) {
    // A narrow ring band typed sphere: CAD parts have chamfer cones and short cylinders there far
    // more often than spherical zones, so its tangent cone or cylinder is taken whenever it
    // explains the positions as well, within the one complexity step the sphere is ahead by. The
    // normals do not vote: across a band a few δ wide, stage-1 normals blend into the neighbouring
    // faces and tilt the way a sphere's do, so they favour the sphere on a cylinder rim
    // (docs/method.md, Stage 2).
    const Fit t = checked(tangent_band(patch, best.primitive, params), patch, params);
    const double n2 = noise * noise;
    if (t.valid && 1.0 + t.rms * t.rms / n2 <= (1.0 + best.rms * best.rms / n2) * (1.0 + params.margin)) best = t;
  }
  return best;
}

Fit refine_fit(const FitData& data, const Primitive& initial, const FitParams& params) {
  const Patch patch = gather(data, params);
  if (patch.p.size() < std::size_t(parameter_count(initial.type))) return evaluate(patch, initial);
  Fit f = levenberg_marquardt(patch, initial, params);
  canonicalise(f.primitive, patch.centroid);
  return checked(f, patch, params);
}

Fit evaluate_fit(const FitData& data, const Primitive& primitive) {
  FitParams all;
  all.max_points = int(std::max<std::size_t>(data.size(), 16));
  return evaluate(gather(data, all), primitive);
}

}  // namespace primrecon
