// Ground-truth parts: exact samples, labels, primitive parameters, sharp edges, determinism.
// Parts are tessellated coarsely and sampled sparsely to stay fast; the checks do not depend on it.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "synth/synth.hpp"

#include "core/errors.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>

using namespace primrecon;
using namespace primrecon::synth;

namespace {

SynthParams small_params() {
  SynthParams p;
  p.points = 3000;
  p.sharp_points = 2000;
  p.mesh_size = 0.03;
  return p;
}

// Synthesised once per (part, overrides) for the whole test binary.
const GroundTruth& part(const std::string& name, const std::map<std::string, double>& set = {}) {
  static std::map<std::string, GroundTruth> cache;
  std::string key = name;
  for (const auto& [k, v] : set) key += "," + k + "=" + std::to_string(v);
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  Context ctx;
  ctx.seed = 7;
  std::map<std::string, double> values = part_parameters(*find_part(name), false, 0);
  for (const auto& [k, v] : set) values[k] = v;
  return cache.emplace(key, synthesize_part(ctx, name, values, small_params())).first->second;
}

// The outward normal of face f at x: the primitive's normal, flipped to agree with the face's
// outward-oriented triangles.
Vec3 outward(const GroundTruth& gt, int f, const Vec3& x) {
  const Primitive& p = *gt.faces[f].primitive;
  const auto& patch = gt.mesh.face_labels.at("patch");
  for (std::size_t t = 0; t < gt.mesh.faces.size(); ++t)
    if (patch[t] == f) {
      const auto& v = gt.mesh.vertices;
      const auto& tri = gt.mesh.faces[t];
      const Vec3 n = (v[tri[1]] - v[tri[0]]).cross(v[tri[2]] - v[tri[0]]);
      const Vec3 c = (v[tri[0]] + v[tri[1]] + v[tri[2]]) / 3.0;
      return (n.dot(normal_at(p, c)) < 0 ? -1.0 : 1.0) * normal_at(p, x);
    }
  return normal_at(p, x);
}

double point_triangle_distance(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  // Minimum over the interior (if the projection is inside) and the three edges.
  const Vec3 n = (b - a).cross(c - a);
  double best = INFINITY;
  if (n.norm() > 0) {
    const Vec3 u = n.normalized();
    const Vec3 q = p - u * u.dot(p - a);
    const bool inside = (b - a).cross(q - a).dot(n) >= 0 && (c - b).cross(q - b).dot(n) >= 0 &&
                        (a - c).cross(q - c).dot(n) >= 0;
    if (inside) best = (p - q).norm();
  }
  for (auto [s, e] : {std::pair{a, b}, std::pair{b, c}, std::pair{c, a}}) {
    const double t = std::clamp((p - s).dot(e - s) / std::max((e - s).squaredNorm(), 1e-300), 0.0, 1.0);
    best = std::min(best, (p - (s + t * (e - s))).norm());
  }
  return best;
}

const std::vector<std::string> analytic_parts = {"box", "box_hole", "stepped_shaft", "flange", "cone_cylinder",
                                                  "capsule", "hex_nut", "thin_plate", "box_sphere", "pipe_tee"};

}  // namespace

TEST(Synth, LibraryHasTheIssuesParts) {
  const std::vector<std::string> wanted = {"box", "box_hole", "stepped_shaft", "flange", "l_bracket", "cone_cylinder",
                                           "capsule", "hex_nut", "thin_plate", "box_sphere", "pipe_tee", "freeform"};
  EXPECT_GE(part_library().size(), 12u);
  for (const auto& w : wanted) EXPECT_NE(find_part(w), nullptr) << w;
  // Variants are drawn inside the declared ranges and depend on the seed.
  const PartSpec& s = *find_part("flange");
  const auto a = part_parameters(s, true, 1), b = part_parameters(s, true, 2);
  EXPECT_NE(a, b);
  for (const auto& p : s.params) {
    EXPECT_GE(a.at(p.name), p.min);
    EXPECT_LE(a.at(p.name), p.max);
  }
  EXPECT_EQ(a.at("holes"), std::round(a.at("holes")));
}

TEST(Synth, BoxIsExact) {
  // Sides 1 x 0.7 x 0.5: normalised, the faces are at |x| = 0.5, |y| = 0.35, |z| = 0.25.
  const GroundTruth& gt = part("box");
  const Vec3 half(0.5, 0.35, 0.25);
  EXPECT_NEAR(gt.diagonal, 2 * half.norm(), 1e-12);
  ASSERT_EQ(gt.faces.size(), 6u);
  ASSERT_EQ(gt.points.size(), 3000u);
  std::map<int, int> axis_of_patch;
  for (std::size_t i = 0; i < gt.points.size(); ++i) {
    const Vec3& p = gt.points.positions[i];
    int axis = -1;
    for (int d = 0; d < 3; ++d)
      if (std::abs(std::abs(p[d]) - half[d]) < 1e-9) axis = d;
    ASSERT_GE(axis, 0) << p.transpose();
    Vec3 n = Vec3::Zero();
    n[axis] = p[axis] > 0 ? 1 : -1;
    EXPECT_LT((gt.points.normals[i] - n).norm(), 1e-9);
    const int patch = gt.points.labels.at("patch")[i];
    const int code = axis * 2 + (p[axis] > 0);
    auto [it, inserted] = axis_of_patch.emplace(patch, code);
    EXPECT_EQ(it->second, code) << "patch " << patch << " spans two box faces";
    EXPECT_EQ(gt.points.labels.at("surface_type")[i], int(SurfaceType::plane));
  }
  EXPECT_EQ(axis_of_patch.size(), 6u);
  // 12 sharp edges, total length 4 (a + b + c); every sharp point on two faces.
  double length = 0;
  for (const Edge& e : gt.sharp_edges.edges)
    length += (gt.sharp_edges.vertices[e[0]] - gt.sharp_edges.vertices[e[1]]).norm();
  EXPECT_NEAR(length, 4 * 2 * (half.x() + half.y() + half.z()), 1e-9);
  ASSERT_EQ(gt.sharp_points.size(), 2000u);
  for (const Vec3& p : gt.sharp_points.positions) {
    int on = 0;
    for (int d = 0; d < 3; ++d) on += std::abs(std::abs(p[d]) - half[d]) < 1e-9;
    EXPECT_GE(on, 2) << p.transpose();
  }
}

TEST(Synth, BoxHoleCylinderMatchesConstruction) {
  // width 1, depth 0.8, hole radius 0.25 * 0.8 = 0.2 along z through the centre; longest side 1.
  const GroundTruth& gt = part("box_hole");
  int cylinders = 0;
  for (const FaceInfo& f : gt.faces) {
    if (f.type != SurfaceType::cylinder) continue;
    ++cylinders;
    ASSERT_TRUE(f.primitive);
    EXPECT_NEAR(f.primitive->radius, 0.2, 1e-9);
    EXPECT_NEAR(std::abs(f.primitive->axis.z()), 1.0, 1e-9);
    EXPECT_NEAR(f.primitive->origin.x(), 0.0, 1e-9);
    EXPECT_NEAR(f.primitive->origin.y(), 0.0, 1e-9);
  }
  EXPECT_GE(cylinders, 1);
  // A hole: the exact normals point towards the axis.
  const auto& type = gt.points.labels.at("surface_type");
  for (std::size_t i = 0; i < gt.points.size(); ++i)
    if (type[i] == int(SurfaceType::cylinder)) {
      const Vec3& p = gt.points.positions[i];
      const Vec3 radial = Vec3(p.x(), p.y(), 0).normalized();
      EXPECT_NEAR(gt.points.normals[i].dot(radial), -1.0, 1e-9);
    }
}

TEST(Synth, SamplesLieOnTheirExactFace) {
  for (const std::string& name : analytic_parts) {
    const GroundTruth& gt = part(name);
    EXPECT_EQ(gt.fallback_faces, 0u) << name;
    EXPECT_EQ(gt.normals_disagreeing, 0u) << name;
    const auto& patch = gt.points.labels.at("patch");
    const auto& type = gt.points.labels.at("surface_type");
    std::size_t checked = 0;
    for (std::size_t i = 0; i < gt.points.size(); ++i) {
      const FaceInfo& f = gt.faces.at(patch[i]);
      EXPECT_EQ(type[i], int(f.type));
      EXPECT_NEAR(gt.points.normals[i].norm(), 1.0, 1e-9);
      if (!f.primitive) continue;
      ++checked;
      const Vec3& p = gt.points.positions[i];
      ASSERT_LT(std::abs(signed_distance(*f.primitive, p)), 1e-6) << name << " face " << f.id;
      // The exact normal is the primitive's, up to orientation.
      EXPECT_NEAR(std::abs(gt.points.normals[i].dot(normal_at(*f.primitive, p))), 1.0, 1e-9) << name;
    }
    EXPECT_EQ(checked, gt.points.size()) << name << ": every face of this part is analytic";
  }
}

TEST(Synth, SamplesLieOnTheMeshOfTheirFace) {
  // The mesh is a tessellation with chord error h^2 / (8 r); samples are on the exact surface.
  for (const std::string name : {"capsule", "pipe_tee", "freeform", "l_bracket"}) {
    const GroundTruth& gt = part(name);
    const auto& patch = gt.points.labels.at("patch");
    const auto& face_patch = gt.mesh.face_labels.at("patch");
    double worst = 0;
    for (std::size_t i = 0; i < gt.points.size(); i += 25) {
      double best = INFINITY;
      for (std::size_t t = 0; t < gt.mesh.faces.size(); ++t) {
        if (face_patch[t] != patch[i]) continue;
        const auto& f = gt.mesh.faces[t];
        best = std::min(best, point_triangle_distance(gt.points.positions[i], gt.mesh.vertices[f[0]],
                                                      gt.mesh.vertices[f[1]], gt.mesh.vertices[f[2]]));
      }
      worst = std::max(worst, best);
    }
    // Test tessellation h = 0.03 diagonal: chord errors up to h^2 / (8 r) ~ 3e-3 on the smallest radii.
    EXPECT_LT(worst, 4e-3) << name;
    EXPECT_LT(gt.max_projection_distance, 4e-3) << name;
    // Exact normals on free-form faces come from gmsh (u, v): they must agree with the mesh.
    EXPECT_EQ(gt.normals_disagreeing, 0u) << name;
  }
}

TEST(Synth, SurfaceTypesOfTheParts) {
  auto has = [](const GroundTruth& gt, SurfaceType t) {
    for (const FaceInfo& f : gt.faces)
      if (f.type == t) return true;
    return false;
  };
  EXPECT_TRUE(has(part("freeform"), SurfaceType::bspline));
  EXPECT_TRUE(has(part("capsule"), SurfaceType::sphere));
  EXPECT_TRUE(has(part("stepped_shaft"), SurfaceType::cone));
  EXPECT_TRUE(has(part("hex_nut"), SurfaceType::cone));
  EXPECT_TRUE(has(part("pipe_tee"), SurfaceType::cylinder));
  EXPECT_TRUE(has(part("l_bracket"), SurfaceType::cylinder));  // the fillets
  EXPECT_TRUE(has(part("box_sphere"), SurfaceType::sphere));
}

TEST(Synth, SharpPointsLieOnEdgesSharperThan30Degrees) {
  for (const std::string name : {"stepped_shaft", "hex_nut", "pipe_tee", "box_sphere", "cone_cylinder"}) {
    const GroundTruth& gt = part(name);
    ASSERT_GT(gt.sharp_points.size(), 0u) << name;
    for (std::size_t i = 0; i < gt.sharp_points.size(); i += 7) {
      const Vec3& x = gt.sharp_points.positions[i];
      // Faces through x: those whose exact surface contains it and which have samples nearby.
      std::set<int> near;
      const auto& patch = gt.mesh.face_labels.at("patch");
      for (std::size_t t = 0; t < gt.mesh.faces.size(); ++t)
        if ((gt.mesh.vertices[gt.mesh.faces[t][0]] - x).norm() < 0.05) near.insert(patch[t]);
      std::vector<int> through;
      for (int f : near)
        if (gt.faces[f].primitive && std::abs(signed_distance(*gt.faces[f].primitive, x)) < 1e-6) through.push_back(f);
      ASSERT_GE(through.size(), 2u) << name << " sharp point " << x.transpose();
      double widest = 0;
      for (std::size_t a = 0; a < through.size(); ++a)
        for (std::size_t b = a + 1; b < through.size(); ++b)
          widest = std::max(widest, std::acos(std::clamp(outward(gt, through[a], x).dot(outward(gt, through[b], x)), -1.0, 1.0)));
      EXPECT_GT(widest, M_PI / 6) << name << " at " << x.transpose();
    }
  }
}

TEST(Synth, SmoothJunctionsAreNotSharp) {
  // Capsule: the hemisphere meets the cylinder tangentially; only the bottom rim is sharp.
  const GroundTruth& capsule = part("capsule");
  const double bottom = -0.5;  // the longest side is the height: z spans [-0.5, 0.5]
  ASSERT_GT(capsule.sharp_points.size(), 0u);
  for (const Vec3& p : capsule.sharp_points.positions) EXPECT_NEAR(p.z(), bottom, 1e-9);
  // Cone on cylinder at 22.8° (cone height 0.5 over a 0.21 radius drop): not sharp.
  const GroundTruth& gentle = part("cone_cylinder", {{"cone_height", 0.5}});
  const double junction = -0.5 + 0.6 / 1.1;
  for (const Vec3& p : gentle.sharp_points.positions) EXPECT_GT(std::abs(p.z() - junction), 1e-3);
  // The default 35° cone is sharp there.
  const GroundTruth& steep = part("cone_cylinder");
  const double junction_steep = -0.5 + 0.6 / 0.9;
  std::size_t at_junction = 0;
  for (const Vec3& p : steep.sharp_points.positions) at_junction += std::abs(p.z() - junction_steep) < 1e-9;
  EXPECT_GT(at_junction, 0u);
}

TEST(Synth, SameSeedSameOutputWhateverTheThreads) {
  SynthParams p = small_params();
  p.points = 500;
  p.sharp_points = 200;
  auto run = [&](std::uint64_t seed, int threads) {
    Context ctx;
    ctx.seed = seed;
    ctx.set_threads(threads);
    return synthesize_part(ctx, "cone_cylinder", part_parameters(*find_part("cone_cylinder"), false, 0), p);
  };
  const GroundTruth a = run(3, 1), b = run(3, 2), c = run(4, 1);
  EXPECT_EQ(a.points.positions, b.points.positions);
  EXPECT_EQ(a.points.normals, b.points.normals);
  EXPECT_EQ(a.sharp_points.positions, b.sharp_points.positions);
  EXPECT_EQ(a.mesh.vertices, b.mesh.vertices);
  EXPECT_NE(a.points.positions, c.points.positions);
}

TEST(Synth, ErrorsAreActionable) {
  Context ctx;
  EXPECT_THROW(synthesize_part(ctx, "no_such_part", {}, small_params()), UsageError);
  EXPECT_THROW(synthesize_part(ctx, "box", {{"nope", 1.0}}, small_params()), UsageError);
  EXPECT_THROW(synthesize_brep(ctx, "/nonexistent/part.step", small_params()), InputError);
  SynthParams bad = small_params();
  bad.mesh_size = 0;
  EXPECT_THROW(synthesize_part(ctx, "box", {}, bad), UsageError);
}
