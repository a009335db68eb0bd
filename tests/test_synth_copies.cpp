// Ground truth without gmsh: primitive recovery, perturbed copies, mesh input, the folder writer.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "synth/brep_truth.hpp"
#include "synth/primitive_recovery.hpp"
#include "synth/synth.hpp"

#include "core/errors.hpp"
#include "core/random.hpp"
#include "io/io.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

using namespace primrecon;
using namespace primrecon::synth;

namespace {

// A frame (u, v) perpendicular to the unit vector a.
std::pair<Vec3, Vec3> frame(const Vec3& a) {
  const Vec3 u = a.unitOrthogonal();
  return {u, a.cross(u)};
}

// A 6 x 6 grid on a patch of the primitive, with exact normals.
void grid(const Primitive& p, std::vector<Vec3>& pts, std::vector<Vec3>& nrm) {
  const auto [u, v] = frame(p.axis);
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) {
      const double s = 0.2 * i, t = 0.3 + 0.2 * j;
      Vec3 x;
      switch (p.type) {
        case PrimitiveType::plane: x = p.origin + s * u + t * v; break;
        case PrimitiveType::sphere: x = p.origin + p.radius * (std::cos(s) * std::cos(t - 0.8) * u + std::sin(s) * std::cos(t - 0.8) * v + std::sin(t - 0.8) * p.axis); break;
        case PrimitiveType::cylinder: x = p.origin + p.radius * (std::cos(s) * u + std::sin(s) * v) + t * p.axis; break;
        case PrimitiveType::cone: x = p.origin + t * (std::cos(p.angle) * p.axis + std::sin(p.angle) * (std::cos(s) * u + std::sin(s) * v)); break;
      }
      pts.push_back(x);
      nrm.push_back(-normal_at(p, x));  // the sign must not matter
    }
}

TriangleMesh cube_mesh() {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) m.vertices.push_back(Vec3(i & 1, (i >> 1) & 1, (i >> 2) & 1) * 2.0);
  // Outward quads as vertex bit patterns; one triangle of every second face reversed on purpose.
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (int q = 0; q < 6; ++q) {
    m.faces.push_back({quads[q][0], quads[q][1], quads[q][2]});
    if (q % 2) m.faces.push_back({quads[q][0], quads[q][3], quads[q][2]});
    else m.faces.push_back({quads[q][0], quads[q][2], quads[q][3]});
  }
  return m;
}

GroundTruth fake_truth(std::size_t n) {
  // Points on a segment along x, so that any density direction varies monotonically with x.
  GroundTruth gt;
  gt.diagonal = 2.0;
  Rng rng = make_rng(5, 0);
  for (std::size_t i = 0; i < n; ++i) {
    gt.points.positions.push_back(Vec3(uniform01(rng), 1e-3 * uniform01(rng), 0));
    gt.points.normals.push_back(Vec3::UnitZ());
    gt.points.labels["patch"].push_back(int(i % 3));
    gt.points.labels["surface_type"].push_back(0);
  }
  return gt;
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST(PrimitiveRecovery, ExactOnExactSamples) {
  const Vec3 axis = Vec3(0.3, -0.5, 0.8).normalized();
  std::vector<Primitive> truth(4);
  truth[0] = {PrimitiveType::plane, Vec3(0.1, 0.2, 0.3), axis, 0, 0};
  truth[1] = {PrimitiveType::sphere, Vec3(-0.2, 0.4, 0.1), axis, 0.37, 0};
  truth[2] = {PrimitiveType::cylinder, Vec3(0.3, -0.1, 0.2), axis, 0.21, 0};
  truth[3] = {PrimitiveType::cone, Vec3(0.05, 0.1, -0.3), axis, 0, 0.45};
  for (const Primitive& t : truth) {
    std::vector<Vec3> pts, nrm;
    grid(t, pts, nrm);
    double residual = 1;
    const Primitive r = recover_primitive(t.type, pts, nrm, &residual);
    EXPECT_LT(residual, 1e-12) << to_string(t.type);
    if (t.type != PrimitiveType::sphere) {  // a sphere has no axis
      EXPECT_GT(std::abs(r.axis.dot(t.axis)), 1 - 1e-12) << to_string(t.type);
    }
    if (t.type == PrimitiveType::sphere || t.type == PrimitiveType::cone) {
      EXPECT_LT((r.origin - t.origin).norm(), 1e-10) << to_string(t.type);
    }
    if (t.type == PrimitiveType::cylinder) {
      EXPECT_LT((r.origin - t.origin).cross(t.axis).norm(), 1e-10);  // on the axis
    }
    if (t.type == PrimitiveType::cone) {
      EXPECT_GT(r.axis.dot(t.axis), 0);  // into the opening
      EXPECT_NEAR(r.angle, t.angle, 1e-12);
    }
    EXPECT_NEAR(r.radius, t.radius, 1e-12);
  }
}

TEST(PerturbedCopies, NoiseHasTheRequestedSigma) {
  const GroundTruth gt = fake_truth(20000);
  Context ctx;
  ctx.seed = 11;
  const auto copies = perturbed_copies(ctx, gt, SynthParams{});
  const std::pair<const char*, double> levels[] = {{"noisy_0.2", 0.002}, {"noisy_0.5", 0.005}, {"noisy_1.0", 0.01}};
  for (const auto& [name, level] : levels) {
    const PointCloud* c = nullptr;
    for (const auto& k : copies)
      if (k.name == name) c = &k.cloud;
    ASSERT_NE(c, nullptr) << name;
    ASSERT_EQ(c->size(), gt.points.size());
    EXPECT_EQ(c->labels, gt.points.labels);
    double sum = 0, sq = 0;
    for (std::size_t i = 0; i < c->size(); ++i) {
      const Vec3 d = c->positions[i] - gt.points.positions[i];
      sum += d.sum();
      sq += d.squaredNorm();
    }
    const double n = 3.0 * double(c->size());
    const double sigma = level * gt.diagonal;
    // 60,000 draws: the standard error of the estimated sigma is 0.3%.
    EXPECT_NEAR(std::sqrt(sq / n), sigma, 0.015 * sigma) << name;
    EXPECT_NEAR(sum / n, 0.0, 0.02 * sigma) << name;
  }
}

TEST(PerturbedCopies, NonUniformSparseAndOutliers) {
  const GroundTruth gt = fake_truth(100000);
  Context ctx;
  ctx.seed = 3;
  SynthParams params;
  const auto copies = perturbed_copies(ctx, gt, params);
  std::map<std::string, const PointCloud*> by;
  for (const auto& k : copies) by[k.name] = &k.cloud;
  ASSERT_EQ(by.size(), 8u);

  // Density ×10 from one end to the other: compare the kept fractions of the two 5% end slabs.
  const PointCloud& nu = *by.at("nonuniform");
  std::size_t lo_all = 0, hi_all = 0, lo_kept = 0, hi_kept = 0;
  for (const Vec3& p : gt.points.positions) lo_all += p.x() < 0.05, hi_all += p.x() > 0.95;
  for (std::size_t i = 0; i < nu.size(); ++i) {
    const int src = nu.labels.at("source_index")[i];
    ASSERT_EQ(nu.positions[i], gt.points.positions[src]);
    EXPECT_EQ(nu.labels.at("patch")[i], gt.points.labels.at("patch")[src]);
    lo_kept += nu.positions[i].x() < 0.05, hi_kept += nu.positions[i].x() > 0.95;
  }
  const double a = double(lo_kept) / double(lo_all), b = double(hi_kept) / double(hi_all);
  const double ratio = std::max(a, b) / std::min(a, b);
  // Slab means of 0.1 + 0.9 s over the two end slabs: 0.977 / 0.1225 = 8.0.
  EXPECT_GT(ratio, 7.0);
  EXPECT_LT(ratio, 9.2);

  for (const auto& [name, m] : std::vector<std::pair<std::string, std::size_t>>{{"sparse_10k", 10000}, {"sparse_5k", 5000}, {"sparse_2.5k", 2500}}) {
    const PointCloud& s = *by.at(name);
    ASSERT_EQ(s.size(), m) << name;
    const auto& idx = s.labels.at("source_index");
    EXPECT_TRUE(std::is_sorted(idx.begin(), idx.end()));
    EXPECT_EQ(std::set<int>(idx.begin(), idx.end()).size(), m);
    for (std::size_t i = 0; i < m; ++i) ASSERT_EQ(s.positions[i], gt.points.positions[idx[i]]);
  }

  const PointCloud& o = *by.at("outliers_1");
  ASSERT_EQ(o.size(), 101000u);
  Box3 box = bounding_box(gt.points.positions);
  const double grow = params.outlier_margin * box.diagonal() + 1e-12;
  for (std::size_t i = 0; i < o.size(); ++i) {
    if (i < 100000) {
      ASSERT_EQ(o.positions[i], gt.points.positions[i]);
      continue;
    }
    EXPECT_EQ(o.labels.at("patch")[i], -1);
    EXPECT_EQ(o.labels.at("surface_type")[i], int(SurfaceType::other));
    EXPECT_TRUE((o.positions[i].array() >= box.min.array() - grow).all());
    EXPECT_TRUE((o.positions[i].array() <= box.max.array() + grow).all());
  }
}

TEST(MeshTruth, CubeFacesSharpEdgesAndOrientation) {
  Context ctx;
  SynthParams params;
  params.points = 2000;
  params.sharp_points = 1200;
  const GroundTruth gt = mesh_ground_truth(ctx, cube_mesh(), params);
  EXPECT_EQ(gt.faces.size(), 6u);  // the quad diagonals are flat, not sharp
  EXPECT_EQ(gt.sharp_edges.edges.size(), 12u);
  EXPECT_NEAR(gt.normalization.scale, 0.5, 1e-15);
  for (std::size_t i = 0; i < gt.points.size(); ++i) {
    const Vec3& p = gt.points.positions[i];
    int axis = -1;
    for (int d = 0; d < 3; ++d)
      if (std::abs(std::abs(p[d]) - 0.5) < 1e-12) axis = d;
    ASSERT_GE(axis, 0);
    Vec3 n = Vec3::Zero();
    n[axis] = p[axis] > 0 ? 1 : -1;
    EXPECT_LT((gt.points.normals[i] - n).norm(), 1e-12);  // outward although the input was not
  }
  for (const Vec3& p : gt.sharp_points.positions) {
    int on = 0;
    for (int d = 0; d < 3; ++d) on += std::abs(std::abs(p[d]) - 0.5) < 1e-12;
    EXPECT_GE(on, 2);
  }
}

TEST(Writer, FolderIsCompleteAndDeterministic) {
  namespace fs = std::filesystem;
  const fs::path root = fs::temp_directory_path() / "primrecon_test_synth_writer";
  fs::remove_all(root);
  SynthParams params;
  params.points = 3000;
  params.sharp_points = 500;
  auto make = [&](const fs::path& dir, std::uint64_t seed) {
    Context ctx;
    ctx.seed = seed;
    const GroundTruth gt = mesh_ground_truth(ctx, cube_mesh(), params);
    return write_ground_truth(dir.string(), gt, perturbed_copies(ctx, gt, params));
  };
  const nlohmann::json part = make(root / "a", 9);
  make(root / "b", 9);
  make(root / "c", 10);
  const char* expected[] = {"part.json", "mesh.ply", "points.ply", "primitives.json", "sharp_edges.ply",
                            "sharp_points.ply", "noisy_0.2.ply", "noisy_0.5.ply", "noisy_1.0.ply", "nonuniform.ply",
                            "sparse_2.5k.ply"};
  for (const char* f : expected) {
    ASSERT_TRUE(fs::exists(root / "a" / f)) << f;
    EXPECT_EQ(slurp(root / "a" / f), slurp(root / "b" / f)) << f;
  }
  EXPECT_NE(slurp(root / "a" / "points.ply"), slurp(root / "c" / "points.ply"));
  EXPECT_EQ(part["points"], 3000);
  EXPECT_EQ(part["faces"].size(), 6u);
  EXPECT_FALSE(part["files"].contains("sparse_5k"));  // fewer points than that
  // What eval reads back: labels and normals survive the round trip.
  const PointCloud back = io::read_point_cloud((root / "a" / "points.ply").string());
  ASSERT_EQ(back.size(), 3000u);
  EXPECT_TRUE(back.has_normals());
  EXPECT_EQ(back.labels.at("patch").size(), 3000u);
  EXPECT_EQ(back.labels.at("surface_type").size(), 3000u);
  const CurveNetwork edges = io::read_curves((root / "a" / "sharp_edges.ply").string());
  EXPECT_EQ(edges.edges.size(), 12u);
  fs::remove_all(root);
}
