// SPDX-License-Identifier: GPL-3.0-or-later
// split_creases (docs/method.md "Stage 2", "Narrow faces") on stepped_shaft's shoulder built in code:
// a 45° chamfer and a plane annulus, each 5–6σ wide, between two cylinders.
#include "core/errors.hpp"
#include "segmentation/chromosome.hpp"
#include "test_segmentation_parts.hpp"
#include "test_segmentation_util.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

using namespace primrecon;
using namespace primrecon::testparts;

namespace {

// z-axis annulus between radii r0 < r1 at height z, facing +z.
Surface annulus(double r0, double r1, double z) {
  Primitive p;
  p.type = PrimitiveType::plane;
  p.origin = Vec3(0, 0, z);
  p.axis = Vec3::UnitZ();
  return {kPi * (r1 * r1 - r0 * r0), p, [=](double u, double v, Vec3& x, Vec3& n) {
            const double rr = std::sqrt(r0 * r0 + u * (r1 * r1 - r0 * r0)), t = 2 * kPi * v;
            x = Vec3(rr * std::cos(t), rr * std::sin(t), z);
            n = Vec3::UnitZ();
            return true;
          }};
}

struct Shoulder {
  LabeledCloud part;  // 0 big cylinder, 1 chamfer, 2 annulus, 3 small cylinder
  std::vector<Vec3> normals;
  PointGraph graph;
};

Shoulder shoulder(Context& ctx) {
  Shoulder s;
  s.part = sample("shoulder",
                  {cylinder_z(0.5, -0.4, 0.0), frustum_z(0.5, 0.0, 0.46, 0.04), annulus(0.40, 0.46, 0.04),
                   cylinder_z(0.40, 0.04, 0.3)},
                  8000, 41);
  add_noise(s.part, 0.005, 42);  // σ ≈ 0.5 δ, as stepped_shaft at 0.5 %
  s.normals = pca_normals_k(ctx, s.part.points, 16);
  s.graph = knn_graph(ctx, s.part.points, 8);
  return s;
}

seg::Problem problem(const Shoulder& s, double crease_deg) {
  seg::Problem pb{s.part.points, s.normals, s.graph};
  pb.sigma = 0.005 * bounding_box(s.part.points).diagonal();
  pb.sigma_a = 10 * kPi / 180;  // PCA k = 16 normals at this noise
  pb.fit.noise = pb.sigma;
  pb.fit.normal_noise = pb.sigma_a;
  pb.crease = crease_deg * kPi / 180;
  return pb;
}

// The patch holding most of the points of true face `face`: its label (-1 if none), that count, and
// the face's size.
std::tuple<int, int, int> majority_patch(const Shoulder& s, const seg::Chromosome& ch, int face) {
  std::map<int, int> votes;
  int n = 0;
  for (std::size_t i = 0; i < s.part.points.size(); ++i)
    if (s.part.patch[i] == face) ++n, ++votes[ch.label[i]];
  int label = -1, count = 0;
  for (const auto& [l, c] : votes)
    if (c > count) label = l, count = c;
  return {label, count, n};
}

}  // namespace

// The shoulder's chamfer and annulus given one label, as the GA leaves stepped_shaft at 0.5 %:
// one curved primitive explains both within the noise, but two explain them better by more than a
// patch's prior, and they meet at 45°, so the split gives each face its own patch back.
TEST(Segmentation, ACreaseSplitSeparatesAChamferFromItsShoulderPlane) {
  Context ctx;
  const Shoulder s = shoulder(ctx);
  const seg::Problem pb = problem(s, 20);
  std::vector<int> merged = s.part.patch;
  for (int& l : merged) l = l == 2 ? 1 : l;
  seg::Chromosome ch = labelled(pb, merged);
  ASSERT_EQ(ch.patches.size(), 3u);
  EXPECT_EQ(seg::split_creases(problem(s, 0), ch, 2), 0) << "off at crease 0";
  ASSERT_EQ(seg::split_creases(pb, ch, 2), 1);
  seg::fine_tune_boundaries(pb, ch, 2);
  ASSERT_EQ(ch.patches.size(), 4u);
  for (int face : {1, 2}) {
    const auto [label, count, n] = majority_patch(s, ch, face);
    EXPECT_GT(count, 0.7 * n) << "face " << face << ": " << count << " of " << n << " in one patch";
    ASSERT_GE(label, 0);
    const Primitive& got = ch.patches[std::size_t(label)].prim.primitive();
    if (face == 2) {
      EXPECT_EQ(got.type, PrimitiveType::plane);
      EXPECT_GT(std::abs(got.axis.z()), std::cos(3 * kPi / 180));
    } else {
      EXPECT_NE(got.type, PrimitiveType::plane) << "the chamfer is curved";
    }
  }
}

// The true faces are left as they are: no patch holds a crease.
TEST(Segmentation, ACreaseSplitLeavesFacesWithoutCreasesAlone) {
  Context ctx;
  const Shoulder s = shoulder(ctx);
  seg::Problem pb = problem(s, 20);
  pb.crease_planes = true;
  seg::Chromosome ch = labelled(pb, s.part.patch);
  ASSERT_EQ(ch.patches.size(), 4u);
  EXPECT_EQ(seg::split_creases(pb, ch, 2), 0);
  EXPECT_EQ(ch.patches.size(), 4u);
}

TEST(Segmentation, ACreaseSplitRejectsBadSettings) {
  Context ctx;
  const LabeledCloud part = box_part(500, 1);
  const PointGraph g = knn_graph(ctx, part.points, 8);
  DetectionParams p;
  p.crease_split = 90;
  EXPECT_THROW(detect_primitives(ctx, part.points, part.normals, g, p), UsageError);
  p = DetectionParams{};
  p.crease_split = 20;
  p.crease_rings = 0;
  EXPECT_THROW(detect_primitives(ctx, part.points, part.normals, g, p), UsageError);
  p = DetectionParams{};
  p.crease_margin = -1;
  EXPECT_THROW(detect_primitives(ctx, part.points, part.normals, g, p), UsageError);
}

// fit_coaxial on each true face of the shoulder, about the big cylinder's axis (slightly off, as a
// fit leaves it): the chamfer is the 45° cone, the annulus the plane z = 0.04, the cylinders
// cylinders of their radii.
TEST(Segmentation, ACoaxialFitRecoversTheShouldersFaces) {
  Context ctx;
  const Shoulder s = shoulder(ctx);
  const seg::Problem pb = problem(s, 20);
  std::vector<std::vector<int>> faces(4);
  for (std::size_t i = 0; i < s.part.points.size(); ++i) faces[std::size_t(s.part.patch[i])].push_back(int(i));
  const Vec3 origin(0.002, -0.001, -0.2), axis = Vec3(0.01, 0.0, 1.0).normalized();
  const Fit chamfer = seg::fit_coaxial(pb, faces[1], origin, axis);
  ASSERT_TRUE(chamfer.valid);
  ASSERT_EQ(chamfer.primitive.type, PrimitiveType::cone);
  EXPECT_NEAR(chamfer.primitive.angle * 180 / kPi, 45.0, 3.0);
  EXPECT_GT(chamfer.primitive.axis.dot(-axis), 0.999) << "opens downwards";
  const Fit annulus = seg::fit_coaxial(pb, faces[2], origin, axis);
  ASSERT_EQ(annulus.primitive.type, PrimitiveType::plane);
  EXPECT_GT(annulus.primitive.axis.z(), 0.999);
  EXPECT_NEAR(annulus.primitive.origin.z(), 0.04, 0.005);
  for (int face : {0, 3}) {
    const Fit cyl = seg::fit_coaxial(pb, faces[std::size_t(face)], origin, axis);
    ASSERT_EQ(cyl.primitive.type, PrimitiveType::cylinder) << "face " << face;
    EXPECT_NEAR(cyl.primitive.radius, face == 0 ? 0.5 : 0.4, 0.005);
  }
}

// Faces 1 and 2 of `s` (a 45° chamfer about z and the plane z = plane_z) are each mostly one patch
// of `ch`, a cone of 45 ± 3° and a plane, both within 1° of the z axis.
static void expect_chamfer_cone_and_plane(const Shoulder& s, const seg::Chromosome& ch, double plane_z) {
  for (int face : {1, 2}) {
    const auto [label, count, n] = majority_patch(s, ch, face);
    EXPECT_GT(count, 0.7 * n) << "face " << face;
    ASSERT_GE(label, 0);
    const Primitive& got = ch.patches[std::size_t(label)].prim.primitive();
    if (face == 2) {
      ASSERT_EQ(got.type, PrimitiveType::plane);
      EXPECT_GT(std::abs(got.axis.z()), std::cos(1 * kPi / 180));
      EXPECT_NEAR(got.origin.z(), plane_z, 0.005);
    } else {
      ASSERT_EQ(got.type, PrimitiveType::cone);
      EXPECT_NEAR(got.angle * 180 / kPi, 45.0, 3.0);
      EXPECT_GT(std::abs(got.axis.z()), std::cos(1 * kPi / 180));
    }
  }
}

// With crease_coaxial the split's two parts are the chamfer's 45° cone and the annulus's plane, and
// keep_coaxial keeps them so after the boundary sweeps' free refits.
TEST(Segmentation, ACoaxialCreaseSplitGivesTheChamferItsHalfAngle) {
  Context ctx;
  const Shoulder s = shoulder(ctx);
  seg::Problem pb = problem(s, 20);
  pb.crease_coaxial = true;
  std::vector<int> merged = s.part.patch;
  for (int& l : merged) l = l == 2 ? 1 : l;
  seg::Chromosome ch = labelled(pb, merged);
  ASSERT_EQ(ch.patches.size(), 3u);
  std::vector<seg::CoaxialPiece> pieces;
  ASSERT_EQ(seg::split_creases(pb, ch, 2, &pieces), 1);
  EXPECT_EQ(pieces.size(), 2u);
  seg::fine_tune_boundaries(pb, ch, 2);
  EXPECT_EQ(seg::keep_coaxial(pb, ch, pieces), 2);
  ASSERT_EQ(ch.patches.size(), 4u);
  expect_chamfer_cone_and_plane(s, ch, 0.04);
}

// The defaults (DetectionParams{}) on a turned part's end built in code: a cylinder, its 45°
// chamfer and the end disc, the chamfer and the disc given one label (as the GA leaves
// stepped_shaft's top at 50k, 0.5 %: one sphere). The coaxial split gives the chamfer back its
// half-angle and the disc its plane.
TEST(Segmentation, TheDefaultCreaseSplitRecoversAnEndChamferAndItsDisc) {
  const DetectionParams defaults;
  ASSERT_GT(defaults.crease_split, 0) << "crease splits are on by default";
  ASSERT_TRUE(defaults.crease_coaxial);
  Context ctx;
  Shoulder s;
  s.part = sample("end", {cylinder_z(0.2, -0.6, 0.0), frustum_z(0.2, 0.0, 0.17, 0.03), annulus(0.0, 0.17, 0.03)}, 8000, 43);
  add_noise(s.part, 0.005, 44);
  s.normals = pca_normals_k(ctx, s.part.points, 16);
  s.graph = knn_graph(ctx, s.part.points, 8);
  seg::Problem pb = problem(s, defaults.crease_split);
  pb.crease_margin = defaults.crease_margin;
  pb.crease_coaxial = defaults.crease_coaxial;
  pb.crease_planes = defaults.crease_planes;
  std::vector<int> merged = s.part.patch;
  for (int& l : merged) l = l == 2 ? 1 : l;
  seg::Chromosome ch = labelled(pb, merged);
  ASSERT_EQ(ch.patches.size(), 2u);
  std::vector<seg::CoaxialPiece> pieces;
  ASSERT_EQ(seg::split_creases(pb, ch, defaults.crease_rings, &pieces), 1);
  seg::fine_tune_boundaries(pb, ch, 2);
  seg::keep_coaxial(pb, ch, pieces);
  ASSERT_EQ(ch.patches.size(), 3u);
  expect_chamfer_cone_and_plane(s, ch, 0.03);
}

// A chamfer whose primitive tilted off its cylinder's axis (hex_nut's cones at 0.5 %: 2-4°, their
// apex 0.03 off the bore's axis) is refitted about that axis by snap_coaxial; nothing moves when no
// two axes are within max_angle.
TEST(Segmentation, ACoaxialSnapPutsATiltedChamferBackOnItsCylindersAxis) {
  Context ctx;
  const Shoulder s = shoulder(ctx);
  const seg::Problem pb = problem(s, 0);
  seg::Chromosome ch = labelled(pb, s.part.patch);
  ASSERT_EQ(ch.patches.size(), 4u);
  const auto [chamfer, in_chamfer, chamfer_size] = majority_patch(s, ch, 1);
  ASSERT_GE(chamfer, 0);
  ASSERT_EQ(ch.patches[std::size_t(chamfer)].prim.primitive().type, PrimitiveType::cone);
  // Tilt the chamfer's cone 4° about the x axis and move its apex 0.01 off the axis.
  Primitive tilted = ch.patches[std::size_t(chamfer)].prim.primitive();
  const double t = 4 * kPi / 180;
  tilted.axis = Vec3(tilted.axis.x(), std::cos(t) * tilted.axis.y() - std::sin(t) * tilted.axis.z(),
                     std::sin(t) * tilted.axis.y() + std::cos(t) * tilted.axis.z());
  tilted.origin += Vec3(0.01, 0, 0);
  auto tilt = [&](seg::Chromosome& c) {
    seg::Patch& p = c.patches[std::size_t(chamfer)];
    p.prim = PreparedPrimitive(tilted);
    p.cost = 0;
    for (int i : p.members) p.cost += pb.rho(i, p.prim);
    c.energy = seg::energy(pb, c);
  };
  seg::Chromosome off = ch;
  tilt(off);
  EXPECT_EQ(seg::snap_coaxial(pb, off, 1e-4, 0.5), 0) << "no axis within 1e-4 rad of another";
  EXPECT_EQ(off.label, ch.label);
  EXPECT_EQ(off.patches[std::size_t(chamfer)].prim.primitive().axis, tilted.axis);

  tilt(ch);
  const double tilted_energy = ch.energy;
  // The chamfer, and the small cylinder when its coaxial fit settles lower too.
  ASSERT_GE(seg::snap_coaxial(pb, ch, 10 * kPi / 180, 0.5), 1);
  EXPECT_LT(ch.energy, tilted_energy);
  const auto [label, count, n] = majority_patch(s, ch, 1);
  EXPECT_GT(count, 0.7 * n) << count << " of " << n << " chamfer points in one patch";
  ASSERT_GE(label, 0);
  const Primitive& got = ch.patches[std::size_t(label)].prim.primitive();
  ASSERT_EQ(got.type, PrimitiveType::cone);
  // The frustum from r 0.5 at z 0 to 0.46 at z 0.04: half-angle 45° about z.
  EXPECT_GT(std::abs(got.axis.z()), std::cos(0.5 * kPi / 180));
  // Fitted on positions across a band 4σ wide: within 6° (0.5 %: 49.6°), the apex on the axis to σ/2.
  EXPECT_NEAR(got.angle, kPi / 4, 6 * kPi / 180);
  EXPECT_LT(std::hypot(got.origin.x(), got.origin.y()), 0.5 * pb.sigma);
}

// The default crease_margin (half a patch) on a small end built in code, as stepped_shaft's top at
// 20k points, 0.5 %: 1,200 points, σ 0.8 % of the diagonal, its 45° chamfer and end disc one
// sphere patch. The coaxial split saves between half a patch's prior and one (stepped_shaft:
// 9.4-10 noise points, 12 per patch): a margin of one patch leaves the sphere, the default splits it.
TEST(Segmentation, TheDefaultCreaseMarginSplitsASmallEndChamferFromItsDisc) {
  const DetectionParams defaults;
  EXPECT_EQ(defaults.crease_margin, 0.5);
  Context ctx;
  Shoulder s;
  s.part = sample("end", {cylinder_z(0.2, -0.6, 0.0), frustum_z(0.2, 0.0, 0.17, 0.03), annulus(0.0, 0.17, 0.03)}, 1200, 43);
  add_noise(s.part, 0.008, 44);
  s.normals = pca_normals_k(ctx, s.part.points, 16);
  s.graph = knn_graph(ctx, s.part.points, 8);
  seg::Problem pb = problem(s, defaults.crease_split);
  pb.sigma = 0.008 * bounding_box(s.part.points).diagonal();
  pb.fit.noise = pb.sigma;
  pb.crease_coaxial = defaults.crease_coaxial;
  std::vector<int> merged = s.part.patch;
  for (int& l : merged) l = l == 2 ? 1 : l;
  for (const double margin : {1.0, defaults.crease_margin}) {
    pb.crease_margin = margin;
    seg::Chromosome ch = labelled(pb, merged);
    ASSERT_EQ(ch.patches.size(), 2u);
    ASSERT_EQ(ch.patches[1].prim.primitive().type, PrimitiveType::sphere) << "the GA's patch on stepped_shaft's top";
    std::vector<seg::CoaxialPiece> pieces;
    const int splits = seg::split_creases(pb, ch, defaults.crease_rings, &pieces);
    if (margin == 1.0) {
      EXPECT_EQ(splits, 0) << "one patch's margin keeps the sphere";
      continue;
    }
    ASSERT_EQ(splits, 1);
    ASSERT_EQ(ch.patches.size(), 3u);
    for (int face : {1, 2}) {
      const auto [label, count, n] = majority_patch(s, ch, face);
      EXPECT_GT(count, 0.7 * n) << "face " << face;
      ASSERT_GE(label, 0);
      const Primitive& got = ch.patches[std::size_t(label)].prim.primitive();
      EXPECT_EQ(got.type, face == 2 ? PrimitiveType::plane : PrimitiveType::cone) << "face " << face;
      EXPECT_GT(std::abs(got.axis.z()), std::cos(2 * kPi / 180)) << "face " << face;
      if (face == 1) {
        EXPECT_NEAR(got.angle * 180 / kPi, 45.0, 5.0);
      }
    }
  }
}
