// SPDX-License-Identifier: GPL-3.0-or-later
// settle_profile_corners (docs/method.md "Stage 2", "Profile corners") on shapes built in code: a
// turned part's end whose narrow chamfer no patch holds (stepped_shaft's bottom at 0.5 %), a sharp
// end whose boundary the GA left off the edge, and a box edge.
#include "core/errors.hpp"
#include "segmentation/chromosome.hpp"
#include "test_segmentation_parts.hpp"
#include "test_segmentation_util.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace primrecon;
using namespace primrecon::testparts;

namespace {

struct Part {
  LabeledCloud cloud;
  std::vector<Vec3> normals;
  PointGraph graph;
  double sigma = 0;
};

Part make(Context& ctx, LabeledCloud cloud) {
  Part p;
  p.cloud = std::move(cloud);
  add_noise(p.cloud, 0.005, 7);
  p.sigma = 0.005 * bounding_box(p.cloud.points).diagonal();
  p.normals = pca_normals_k(ctx, p.cloud.points, 16);
  p.graph = knn_graph(ctx, p.cloud.points, 8);
  return p;
}

seg::Problem problem(const Part& p) {
  seg::Problem pb{p.cloud.points, p.normals, p.graph};
  pb.sigma = p.sigma;
  pb.sigma_a = 10 * kPi / 180;
  pb.fit.noise = pb.sigma;
  pb.fit.normal_noise = pb.sigma_a;
  pb.crease = 15 * kPi / 180;
  return pb;
}

// Fraction of true face `face`'s points whose label is `l`, and of label l's points on that face.
std::pair<double, double> recall_precision(const Part& p, const seg::Chromosome& ch, int face, int l) {
  int n = 0, got = 0, in_l = 0;
  for (std::size_t i = 0; i < ch.label.size(); ++i) {
    n += p.cloud.patch[i] == face;
    in_l += ch.label[i] == l;
    got += p.cloud.patch[i] == face && ch.label[i] == l;
  }
  return {double(got) / double(std::max(1, n)), double(got) / double(std::max(1, in_l))};
}

int run(const seg::Problem& pb, seg::Chromosome& ch, bool chamfers, bool planes, int* inserted, bool spheres = false) {
  return seg::settle_profile_corners(pb, ch, 4, 5 * kPi / 180, chamfers, planes, spheres, {}, inserted);
}

}  // namespace

// A cylinder of radius 0.2 ending in a 45° chamfer 0.016 tall (≈ 3.6σ, as stepped_shaft's bottom
// chamfer at 20k, 0.5 %) and the end disc; each chamfer point labelled with the nearer of the
// cylinder and the disc, as the GA leaves it. The corner cut is found: a 45° cone about z holds
// most of the chamfer and little else, and the two faces keep their points.
TEST(Segmentation, AProfileCornerCutBecomesTheChamferNoPatchHeld) {
  Context ctx;
  const double c = 0.016;
  const Part p = make(ctx, sample("end", {cylinder_z(0.2, -0.6, -c), frustum_z(0.2, -c, 0.2 - c, 0.0), disk(0.2 - c, 0.0, 1)},
                                  9000, 11));
  const seg::Problem pb = problem(p);
  std::vector<int> label(p.cloud.points.size());
  for (std::size_t i = 0; i < label.size(); ++i) {
    const Vec3& x = p.cloud.points[i];
    const int face = p.cloud.patch[i];
    label[i] = face == 1 ? (std::abs(x.z()) < std::abs(std::hypot(x.x(), x.y()) - 0.2) ? 1 : 0) : face == 2 ? 1 : 0;
  }
  seg::Chromosome ch = labelled(pb, label);
  ASSERT_EQ(ch.patches.size(), 2u);
  int inserted = 0;
  seg::Chromosome off = ch;
  EXPECT_GT(run(pb, off, false, false, &inserted), 0) << "the boundary moves without a chamfer too";
  EXPECT_EQ(inserted, 0);
  EXPECT_GT(run(pb, ch, true, false, &inserted), 0);
  ASSERT_EQ(inserted, 1);
  ASSERT_EQ(ch.patches.size(), 3u);
  const Primitive& cone = ch.patches[2].prim.primitive();
  ASSERT_EQ(cone.type, PrimitiveType::cone);
  EXPECT_NEAR(cone.angle * 180 / kPi, 45.0, 10.0);
  EXPECT_GT(std::abs(cone.axis.z()), std::cos(1 * kPi / 180));
  const auto [chamfer_recall, chamfer_precision] = recall_precision(p, ch, 1, 2);
  EXPECT_GT(chamfer_recall, 0.5);
  EXPECT_GT(chamfer_precision, 0.6);
  EXPECT_GT(recall_precision(p, ch, 0, 0).first, 0.97);
  EXPECT_GT(recall_precision(p, ch, 2, 1).first, 0.95);
}

// A sharp end (cylinder and disc, no chamfer) whose boundary the labels put 3σ down the cylinder:
// the points go back to the nearer face with its extent, and no chamfer is invented.
TEST(Segmentation, AProfileCornerPutsAShiftedBoundaryBackOnTheEdge) {
  Context ctx;
  const Part p = make(ctx, sample("sharp end", {cylinder_z(0.2, -0.6, 0.0), disk(0.2, 0.0, 1)}, 9000, 12));
  const seg::Problem pb = problem(p);
  std::vector<int> label(p.cloud.points.size());
  for (std::size_t i = 0; i < label.size(); ++i) label[i] = p.cloud.points[i].z() > -3 * p.sigma ? 1 : 0;
  seg::Chromosome ch = labelled(pb, label);
  ASSERT_EQ(ch.patches.size(), 2u);
  const double before = recall_precision(p, ch, 0, 0).first;
  int inserted = 0;
  EXPECT_GT(run(pb, ch, true, false, &inserted), 0);
  EXPECT_EQ(inserted, 0);
  EXPECT_EQ(ch.patches.size(), 2u);
  EXPECT_GT(recall_precision(p, ch, 0, 0).first, before);
  EXPECT_GT(recall_precision(p, ch, 0, 0).first, 0.99);
  EXPECT_GT(recall_precision(p, ch, 1, 1).first, 0.97);
}

// Two faces of a box whose boundary the labels shifted by 3σ: with `planes` the cross-section normal
// to their crease line puts it back; without, nothing moves.
TEST(Segmentation, AProfileCornerOfTwoPlanesNeedsThePlanesOption) {
  Context ctx;
  const Part p = make(ctx, sample("edge", {rect(Vec3(0, 0, 0), Vec3(0.6, 0, 0), Vec3(0, 0.6, 0), Vec3::UnitZ()),
                                           rect(Vec3(0, 0, 0), Vec3(0.6, 0, 0), Vec3(0, 0, -0.6), -Vec3::UnitY())},
                                  9000, 13));
  const seg::Problem pb = problem(p);
  std::vector<int> label(p.cloud.points.size());
  for (std::size_t i = 0; i < label.size(); ++i) label[i] = p.cloud.points[i].y() > 3 * p.sigma ? 0 : 1;
  seg::Chromosome ch = labelled(pb, label);
  ASSERT_EQ(ch.patches.size(), 2u);
  int inserted = 0;
  seg::Chromosome off = ch;
  EXPECT_EQ(run(pb, off, true, false, &inserted), 0);
  const double before = recall_precision(p, ch, 0, 0).first;
  EXPECT_GT(run(pb, ch, true, true, &inserted), 0);
  EXPECT_EQ(inserted, 0);
  EXPECT_GT(recall_precision(p, ch, 0, 0).first, before);
  EXPECT_GT(recall_precision(p, ch, 0, 0).first, 0.99);
  EXPECT_GT(recall_precision(p, ch, 1, 1).first, 0.99);
}

// A spherical cap on a plane (box_sphere's sphere against a face; centre below the plane, a sharp
// circular edge), the boundary put 3σ inside the cap: with `spheres` the sphere's profile is its
// great circle about the plane's normal through the centre, and the points go back.
TEST(Segmentation, AProfileCornerOfASphereAndAPlaneNeedsTheSpheresOption) {
  Context ctx;
  const Vec3 c(0, 0, -0.15);
  const double r = 0.4, rc = std::sqrt(r * r - 0.15 * 0.15);
  const double kept = 1.0 - kPi * rc * rc;
  const Part p = make(ctx, sample("dome", {rect(Vec3(-0.5, -0.5, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3::UnitZ(),
                                                [=](const Vec3& x) { return std::hypot(x.x(), x.y()) > rc; }, kept),
                                           sphere_cap(c, r, 0.0)},
                                  9000, 14));
  const seg::Problem pb = problem(p);
  std::vector<int> label(p.cloud.points.size());
  for (std::size_t i = 0; i < label.size(); ++i)
    label[i] = std::hypot(p.cloud.points[i].x(), p.cloud.points[i].y()) < rc - 3 * p.sigma ? 1 : 0;
  seg::Chromosome ch = labelled(pb, label);
  ASSERT_EQ(ch.patches.size(), 2u);
  ASSERT_EQ(ch.patches[1].prim.primitive().type, PrimitiveType::sphere);
  int inserted = 0;
  seg::Chromosome off = ch;
  EXPECT_EQ(run(pb, off, true, true, &inserted, false), 0);
  const double before = recall_precision(p, ch, 1, 1).first;
  EXPECT_GT(run(pb, ch, true, true, &inserted, true), 0);
  EXPECT_EQ(inserted, 0);
  // Measured: the cap's recall 0.811 -> 0.963, its precision 0.999.
  EXPECT_GT(recall_precision(p, ch, 1, 1).first, before + 0.1);
  EXPECT_GT(recall_precision(p, ch, 1, 1).first, 0.95);
  EXPECT_GT(recall_precision(p, ch, 1, 1).second, 0.99);
  EXPECT_GT(recall_precision(p, ch, 0, 0).first, 0.98);
}

TEST(Segmentation, ProfileCornersRejectNegativeRings) {
  Context ctx;
  const LabeledCloud part = box_part(500, 1);
  const PointGraph g = knn_graph(ctx, part.points, 8);
  DetectionParams d;
  d.profile_corners = -1;
  EXPECT_THROW(detect_primitives(ctx, part.points, part.normals, g, d), UsageError);
}
