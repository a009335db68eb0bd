// SPDX-License-Identifier: GPL-3.0-or-later
// Stage 2 on built-in parts made of the four primitive types, against their ground truth.
#include "core/errors.hpp"
#include "segmentation/chromosome.hpp"
#include "segmentation/segmentation.hpp"
#include "test_segmentation_parts.hpp"
#include "test_segmentation_util.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>

using namespace primrecon;
using namespace primrecon::testparts;

namespace {

struct Outcome {
  SegmentationResult result;
  Scores scores;
};

Outcome run(const LabeledCloud& part, Context& ctx, const DetectionParams& params = {}) {
  const std::vector<Vec3> normals = pca_normals_k(ctx, part.points, 16);
  const PointGraph graph = knn_graph(ctx, part.points, 8);
  Outcome r;
  r.result = detect_primitives(ctx, part.points, normals, graph, params);
  std::vector<PrimitiveType> gt_type;
  for (const Primitive& p : part.primitives) gt_type.push_back(p.type);
  std::vector<int> seg_type;
  for (const Primitive& p : r.result.primitives) seg_type.push_back(int(p.type));
  r.scores = score(part.patch, gt_type, r.result.segment, seg_type);
  return r;
}

// A GA problem on `part` with noise levels σ (length) and 3° for the normals, as detect sets them.
seg::Problem noisy_problem(const LabeledCloud& part, const PointGraph& graph, double sigma) {
  seg::Problem pb{part.points, part.normals, graph};
  pb.sigma = sigma;
  pb.sigma_a = 3 * kPi / 180;
  pb.fit.noise = pb.sigma;
  pb.fit.normal_noise = pb.sigma_a;
  return pb;
}

}  // namespace

TEST(Segmentation, PartsAtHalfPercentNoise) {
  Context ctx;
  for (LabeledCloud part : all_parts(8000, 3)) {
    add_noise(part, 0.005, 4);
    const Outcome r = run(part, ctx);
    const auto& d = r.result.diagnostics;
    std::printf("%-18s mIoU %.3f type %.3f segments %d (gt %zu) sigma/delta %.2f sigma_a %.1f deg E %.4f -> %.4f "
                "gens %d init %.2fs ga %.2fs\n",
                part.name.c_str(), r.scores.miou, r.scores.type_accuracy, r.scores.segments, part.primitives.size(),
                d.noise / d.spacing, d.normal_noise, d.initial_energy, d.final_energy, d.generations, d.init_seconds,
                d.ga_seconds);
    std::size_t noise = 0;
    for (int l : r.result.segment) noise += l < 0;
    std::printf("   unassigned %zu of %zu; sizes:", noise, part.points.size());
    for (std::size_t k = 0; k < r.result.primitives.size(); ++k)
      std::printf(" %s:%d(rms/sigma %.2f)", to_string(r.result.primitives[k].type), r.result.segment_size[k],
                  r.result.segment_rms[k] / d.noise);
    std::printf("\n");
    EXPECT_GE(r.scores.miou, 0.9) << part.name;
    EXPECT_GE(r.scores.type_accuracy, 0.95) << part.name;
  }
}

TEST(Segmentation, SameSeedSameResultWhateverTheThreads) {
  LabeledCloud part = cone_on_cylinder(4000, 5);
  add_noise(part, 0.005, 6);
  Context one, two;
  one.set_threads(1);
  two.set_threads(2);
  one.seed = two.seed = 9;
  const Outcome a = run(part, one), b = run(part, two);
  EXPECT_EQ(a.result.segment, b.result.segment);
  ASSERT_EQ(a.result.primitives.size(), b.result.primitives.size());
  for (std::size_t k = 0; k < a.result.primitives.size(); ++k)
    EXPECT_EQ(a.result.primitives[k].origin, b.result.primitives[k].origin);
  EXPECT_EQ(a.result.diagnostics.best_energy, b.result.diagnostics.best_energy);
}

TEST(Segmentation, PrimitiveNormalsAgreeWithInputAndTruth) {
  Context ctx;
  LabeledCloud part = capped_cylinder(4000, 7);
  add_noise(part, 0.002, 8);
  std::vector<Vec3> normals = pca_normals_k(ctx, part.points, 16);
  for (std::size_t i = 0; i < normals.size(); i += 3) normals[i] = -normals[i];  // unoriented input
  const SegmentationResult r = detect_primitives(ctx, part.points, normals, knn_graph(ctx, part.points, 8));
  std::size_t good = 0, assigned = 0;
  for (std::size_t i = 0; i < part.points.size(); ++i) {
    EXPECT_GE(r.normals[i].dot(normals[i]), 0.0) << i;  // flipped to agree with the input
    if (r.segment[i] < 0) continue;
    ++assigned;
    good += std::abs(r.normals[i].dot(part.normals[i])) > std::cos(2.0 * kPi / 180);
  }
  EXPECT_GT(double(assigned), 0.97 * double(part.points.size()));
  EXPECT_GT(double(good), 0.95 * double(assigned));  // primitive normals are within 2° of the exact ones
  ASSERT_EQ(r.segment_size.size(), r.primitives.size());
  for (std::size_t k = 0; k < r.primitives.size(); ++k) EXPECT_LT(r.segment_rms[k], 0.01);
}

// The output step that hands points left as noise (bad stage-1 normals along edges) to the nearest
// adjacent primitive: fewer unassigned points, better mIoU, and every point still unassigned is
// farther than sqrt(T) sigma from the primitives of all its graph neighbours' patches.
TEST(Segmentation, LeftoverPointsJoinTheNearestAdjacentPrimitive) {
  Context ctx;
  LabeledCloud part = domed_box(6000, 11);
  add_noise(part, 0.005, 12);
  DetectionParams off, on;
  on.assign_leftovers = true;
  const Outcome a = run(part, ctx, off), b = run(part, ctx, on);
  auto unassigned = [](const SegmentationResult& r) { return std::count(r.segment.begin(), r.segment.end(), -1); };
  EXPECT_LT(unassigned(b.result), unassigned(a.result) / 2) << unassigned(a.result);
  EXPECT_GT(b.scores.miou, a.scores.miou);
  EXPECT_EQ(b.result.primitives.size(), a.result.primitives.size());
  const PointGraph graph = knn_graph(ctx, part.points, 8);
  const double reach = std::sqrt(9.0) * b.result.diagnostics.noise;
  for (std::size_t i = 0; i < part.points.size(); ++i) {
    if (b.result.segment[i] >= 0) continue;
    for (int j : graph.neighbors(i)) {
      const int l = b.result.segment[std::size_t(j)];
      if (l >= 0) {
        EXPECT_GE(std::abs(signed_distance(b.result.primitives[std::size_t(l)], part.points[i])), reach * 0.999);
      }
    }
  }
}

// The final merge of equivalent patches: a face of a noisy box split in two halves becomes one patch
// again, while faces meeting at sharp edges stay apart.
TEST(Segmentation, EquivalentPatchesMergeAndSharpEdgesStay) {
  Context ctx;
  LabeledCloud part = box_part(3000, 5);
  add_noise(part, 0.005, 6);
  const PointGraph graph = knn_graph(ctx, part.points, 8);
  const seg::Problem pb = noisy_problem(part, graph, 0.005);
  seg::Chromosome ch;
  ch.label = part.patch;
  const int faces = *std::max_element(part.patch.begin(), part.patch.end()) + 1;
  // Split face 0 at the median of its widest coordinate.
  std::vector<int> f0;
  for (std::size_t i = 0; i < part.points.size(); ++i)
    if (part.patch[i] == 0) f0.push_back(int(i));
  Vec3 lo = part.points[std::size_t(f0[0])], hi = lo;
  for (int i : f0) lo = lo.cwiseMin(part.points[std::size_t(i)]), hi = hi.cwiseMax(part.points[std::size_t(i)]);
  int axis;
  (hi - lo).maxCoeff(&axis);
  std::vector<double> c;
  for (int i : f0) c.push_back(part.points[std::size_t(i)][axis]);
  std::nth_element(c.begin(), c.begin() + std::ptrdiff_t(c.size() / 2), c.end());
  const double cut = c[c.size() / 2];
  for (int i : f0)
    if (part.points[std::size_t(i)][axis] > cut) ch.label[std::size_t(i)] = faces;
  ch.patches.resize(std::size_t(faces + 1));
  seg::refresh(pb, ch);
  ASSERT_EQ(ch.patches.size(), std::size_t(faces + 1));
  seg::merge_equivalent(pb, ch);
  ASSERT_EQ(ch.patches.size(), std::size_t(faces));
  for (std::size_t i = 0; i < part.points.size(); ++i)
    for (std::size_t j = i + 1; j < part.points.size(); j += 97)
      EXPECT_EQ(part.patch[i] == part.patch[j], ch.label[i] == ch.label[j]) << i << " " << j;
}

// A narrow 45° band that the plane next to it swallowed (the stage-1 normals blend across such a
// band, so growth from the plane takes it): the split gives the band a patch of its own.
TEST(Segmentation, SplitGivesASwallowedNarrowBandItsOwnPatch) {
  Context ctx;
  const double w = 0.06 / std::sqrt(2.0);  // band: 0.06 wide, about 4.5 point spacings
  LabeledCloud part = sample("plane_and_band",
                             {rect(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3::UnitZ()),
                              rect(Vec3(1, 0, 0), Vec3(w, 0, -w), Vec3(0, 1, 0), Vec3(1, 0, 1))},
                             6000, 3);
  add_noise(part, 0.003, 4);
  const PointGraph graph = knn_graph(ctx, part.points, 8);
  const seg::Problem pb = noisy_problem(part, graph, 0.003 * bounding_box(part.points).diagonal());
  seg::Chromosome ch;
  ch.label.assign(part.points.size(), 0);
  ch.patches.resize(1);
  seg::refresh(pb, ch);
  ASSERT_EQ(ch.patches.size(), 1u);
  ASSERT_TRUE(seg::split_misfit(pb, ch, 0));
  seg::refresh(pb, ch);
  ASSERT_GE(ch.patches.size(), 2u);
  // The plane keeps label 0; most of the band leaves it, almost none of the plane does.
  std::size_t band = 0, band_out = 0, plane = 0, plane_out = 0;
  for (std::size_t i = 0; i < part.points.size(); ++i) {
    const bool out = ch.label[i] != 0;
    if (part.patch[i] == 1) ++band, band_out += out;
    else ++plane, plane_out += out;
  }
  EXPECT_GT(double(band_out), 0.6 * double(band)) << band_out << " of " << band;
  EXPECT_LT(double(plane_out), 0.02 * double(plane)) << plane_out << " of " << plane;
  // A patch on one surface has nothing to split off.
  seg::Chromosome flat;
  flat.label.assign(part.points.size(), -1);
  for (std::size_t i = 0; i < part.points.size(); ++i)
    if (part.patch[i] == 0) flat.label[i] = 0;
  flat.patches.resize(1);
  seg::refresh(pb, flat);
  EXPECT_FALSE(seg::split_misfit(pb, flat, 0));
}

// A chamfer cone between a cylinder and its end disk, cut into three pieces where the disk took the
// band (as on hex_nut, where the end plane takes the chamfer where it is narrowest): the pieces do
// not touch, so no merge of adjacent patches joins them; merge_separated does, and leaves the
// cylinder and the disk alone.
TEST(Segmentation, PiecesOfACutChamferMergeAcrossTheGaps) {
  Context ctx;
  LabeledCloud part = sample("chamfered_cylinder",
                             {cylinder_z(0.5, -0.5, 0.0), frustum_z(0.5, 0.0, 0.4, 0.1), disk(0.4, 0.1, 1.0)}, 6000, 7);
  add_noise(part, 0.002, 8);
  const PointGraph graph = knn_graph(ctx, part.points, 8);
  const seg::Problem pb = noisy_problem(part, graph, 0.002 * bounding_box(part.points).diagonal());
  seg::Chromosome ch;
  ch.label = part.patch;  // 0 cylinder, 1 cone, 2 disk
  // Pieces 1, 3, 4 of the cone; the three 20° gaps between them go to the disk.
  auto piece_of = [&](std::size_t i) {
    const double t = std::atan2(part.points[i].y(), part.points[i].x()) * 180 / kPi + 180;  // [0, 360]
    return t < 100 ? 1 : t < 120 ? 2 : t < 220 ? 3 : t < 240 ? 2 : t < 340 ? 4 : 2;
  };
  for (std::size_t i = 0; i < part.points.size(); ++i)
    if (part.patch[i] == 1) ch.label[i] = piece_of(i);
  ch.patches.resize(5);
  seg::refresh(pb, ch);
  ASSERT_EQ(ch.patches.size(), 5u);
  ASSERT_TRUE(seg::merge_separated(pb, ch));
  EXPECT_EQ(ch.patches.size(), 3u);
  int cone_label = -1;
  std::size_t cone = 0, together = 0;
  for (std::size_t i = 0; i < part.points.size(); ++i) {
    if (part.patch[i] != 1 || piece_of(i) == 2) continue;
    if (cone_label < 0) cone_label = ch.label[i];
    ++cone, together += ch.label[i] == cone_label;
  }
  EXPECT_EQ(together, cone) << "the three pieces share one patch";
  for (std::size_t i = 0; i < part.points.size(); ++i) {
    if (part.patch[i] != 1) {
      EXPECT_NE(ch.label[i], cone_label) << i;
    }
  }
}

// A cylinder chamfered at both ends, each chamfer cut into six corner pieces (the gaps go to the
// disk), every piece with its own free sphere fit, as the GA leaves hex_nut's chamfers: merge_rings
// joins each ring's six pieces into one cone on the true axis, keeps the two rings apart, and
// leaves the cylinder and the disks alone.
TEST(Segmentation, TheCornerPiecesOfAChamferRingMergeIntoOneCone) {
  Context ctx;
  // The lower chamfer: the upper one's frustum mirrored in z = -0.25.
  Surface lower = frustum_z(0.5, 0.0, 0.4, 0.1);
  lower.primitive.origin.z() = -0.5 - lower.primitive.origin.z();
  lower.primitive.axis = -lower.primitive.axis;
  lower.draw = [up = lower.draw](double u, double v, Vec3& x, Vec3& n) {
    if (!up(u, v, x, n)) return false;
    x.z() = -0.5 - x.z();
    n.z() = -n.z();
    return true;
  };
  LabeledCloud part = sample("chamfered_both_ends",
                             {lower, cylinder_z(0.5, -0.5, 0.0), frustum_z(0.5, 0.0, 0.4, 0.1),
                              disk(0.4, 0.1, 1.0), disk(0.4, -0.6, -1.0)},
                             5000, 21);
  add_noise(part, 0.002, 22);
  const PointGraph graph = knn_graph(ctx, part.points, 8);
  const seg::Problem pb = noisy_problem(part, graph, 0.002 * bounding_box(part.points).diagonal());
  // Six 45° pieces per ring, 15° gaps given to the ring's disk.
  auto sector = [&](std::size_t i) {
    const double t = std::atan2(part.points[i].y(), part.points[i].x()) * 180 / kPi + 180;  // [0, 360]
    return std::fmod(t, 60.0) < 45 ? int(t / 60) : -1;
  };
  seg::Chromosome ch;
  ch.label = part.patch;  // 0 lower cone, 1 cylinder, 2 upper cone, 3 upper disk, 4 lower disk
  for (std::size_t i = 0; i < part.points.size(); ++i) {
    const int p = part.patch[i];
    if (p != 0 && p != 2) continue;
    const int s = sector(i);
    ch.label[i] = s < 0 ? (p == 2 ? 3 : 4) : 5 + (p == 2 ? 6 : 0) + s;
  }
  ch.patches.resize(17);
  seg::refresh(pb, ch);  // labels 0 and 2 are left empty: 15 patches, the pieces from 3 on
  ASSERT_EQ(ch.patches.size(), 15u);
  for (std::size_t k = 3; k < 15; ++k) {
    seg::Patch& piece = ch.patches[k];
    const Fit sphere = fit_sphere(FitData{pb.points, pb.normals, &piece.members}, pb.fit);
    ASSERT_TRUE(sphere.valid);
    piece.prim = PreparedPrimitive(sphere.primitive);
    piece.cost = 0;
    for (int i : piece.members) piece.cost += pb.rho(i, piece.prim);
  }
  ch.energy = seg::energy(pb, ch);
  ASSERT_TRUE(seg::merge_rings(pb, ch));
  ASSERT_EQ(ch.patches.size(), 5u);
  for (int ring : {0, 2}) {
    int label = -1;
    for (std::size_t i = 0; i < part.points.size(); ++i) {
      if (part.patch[i] != ring || sector(i) < 0) continue;
      if (label < 0) label = ch.label[i];
      ASSERT_EQ(ch.label[i], label) << "ring " << ring << ": all six pieces in one patch";
    }
    const Primitive& cone = ch.patches[std::size_t(label)].prim.primitive();
    EXPECT_EQ(cone.type, PrimitiveType::cone) << ring;
    EXPECT_NEAR(cone.angle, kPi / 4, 2 * kPi / 180) << ring;
    EXPECT_GT(std::abs(cone.axis.z()), std::cos(kPi / 180)) << ring;
    for (std::size_t i = 0; i < part.points.size(); ++i)
      if (part.patch[i] != ring && part.patch[i] != 0 && part.patch[i] != 2) {
        EXPECT_NE(ch.label[i], label) << i;
      }
  }
  EXPECT_FALSE(seg::merge_rings(pb, ch)) << "nothing is left to merge";
}

// The top face of a hexagonal prism split into two halves that touch only along a short neck
// (the rest of the cut is noise), as the GA leaves l_bracket's L-shaped side faces: each half has
// four side faces sharing more graph edges with it than the other half does, so the mutation's
// merge (four candidates) never tries the pair; merge_all_neighbours joins them and nothing else.
TEST(Segmentation, TwoPiecesOfAFaceMeetingAlongANeckMerge) {
  Context ctx;
  const double R = 0.5, h = 0.5, s3 = std::sqrt(3.0);
  auto inside = [=](double x, double y) { return std::abs(y) <= R * s3 / 2 && s3 * std::abs(x) + std::abs(y) <= R * s3; };
  auto hexagon = [=](double z, double facing) {
    Primitive p;
    p.origin = Vec3(0, 0, z);
    p.axis = Vec3(0, 0, facing);
    return Surface{1.5 * s3 * R * R, p, [=](double u, double v, Vec3& x, Vec3& n) {
                     x = Vec3((2 * u - 1) * R, (2 * v - 1) * R, z);
                     n = Vec3(0, 0, facing);
                     return inside(x.x(), x.y());
                   }};
  };
  std::vector<Surface> faces = {hexagon(h, 1.0), hexagon(0.0, -1.0)};
  for (int k = 0; k < 6; ++k) {
    const Vec3 a(R * std::cos(k * kPi / 3), R * std::sin(k * kPi / 3), 0);
    const Vec3 b(R * std::cos((k + 1) * kPi / 3), R * std::sin((k + 1) * kPi / 3), 0);
    faces.push_back(rect(a, b - a, Vec3(0, 0, h), (a + b).normalized()));
  }
  LabeledCloud part = sample("hex_prism", faces, 4000, 31);
  add_noise(part, 0.002, 32);
  const PointGraph graph = knn_graph(ctx, part.points, 8);
  const seg::Problem pb = noisy_problem(part, graph, 0.002 * bounding_box(part.points).diagonal());
  seg::Chromosome ch;
  ch.label = part.patch;  // 0 top, 1 bottom, 2..7 sides
  for (std::size_t i = 0; i < part.points.size(); ++i) {
    if (part.patch[i] != 0) continue;
    const Vec3& x = part.points[i];
    if (x.x() > 0.04) ch.label[i] = 8;
    else if (x.x() > -0.04 && std::abs(x.y()) > 0.04) ch.label[i] = -1;
  }
  ch.patches.resize(9);
  seg::refresh(pb, ch);
  ASSERT_EQ(ch.patches.size(), 9u);
  seg::Chromosome four = ch;
  for (int k : {0, 8}) seg::merge_adjacent(pb, four, k);
  seg::refresh(pb, four);
  EXPECT_EQ(four.patches.size(), 9u) << "the mutation's four candidates do not include the other half";
  ASSERT_TRUE(seg::merge_all_neighbours(pb, ch));
  ASSERT_EQ(ch.patches.size(), 8u);
  for (std::size_t i = 0; i < part.points.size(); ++i)
    for (std::size_t j = i + 1; j < part.points.size(); j += 53)
      if (ch.label[i] >= 0 && ch.label[j] >= 0) {
        EXPECT_EQ(part.patch[i] == part.patch[j], ch.label[i] == ch.label[j]) << i << " " << j;
      }
}

// Patch k gets the sphere fitted to its members (what the GA did to these cylinders), with its exact
// cost and the chromosome's energy updated.
static bool give_sphere(const seg::Problem& pb, seg::Chromosome& ch, std::size_t k) {
  seg::Patch& p = ch.patches[k];
  const Fit sphere = fit_sphere(FitData{pb.points, pb.normals, &p.members}, pb.fit);
  if (!sphere.valid) return false;
  p.prim = PreparedPrimitive(sphere.primitive);
  p.cost = 0;
  for (int i : p.members) p.cost += pb.rho(i, p.prim);
  ch.energy = seg::energy(pb, ch);
  return true;
}

// A short cylinder whose patch took a sliver of its end disk and was typed a sphere (as flange's
// hub, where growth chose the type while the patch was small and later changes only refined it):
// retype chooses the cylinder on the patch's core and keeps it, and leaves the disk a plane.
TEST(Segmentation, RetypeGivesAWronglyTypedPatchTheTypeOfItsCore) {
  Context ctx;
  LabeledCloud part = sample("short_cylinder", {cylinder_z(0.3, 0.0, 0.2), disk(0.3, 0.2, 1.0)}, 6000, 11);
  add_noise(part, 0.002, 12);
  const PointGraph graph = knn_graph(ctx, part.points, 8);
  const seg::Problem pb = noisy_problem(part, graph, 0.002 * bounding_box(part.points).diagonal());
  seg::Chromosome ch;
  ch.label = part.patch;  // 0 cylinder, 1 disk
  for (std::size_t i = 0; i < part.points.size(); ++i)
    if (part.patch[i] == 1 && part.points[i].head<2>().norm() > 0.28) ch.label[i] = 0;
  ch.patches.resize(2);
  seg::refresh(pb, ch);
  ASSERT_EQ(ch.patches.size(), 2u);
  ASSERT_TRUE(give_sphere(pb, ch, 0));
  const double before = ch.energy;
  ASSERT_TRUE(seg::retype(pb, ch));
  const Primitive& got = ch.patches[0].prim.primitive();
  EXPECT_EQ(got.type, PrimitiveType::cylinder);
  EXPECT_NEAR(got.radius, 0.3, 0.006);
  EXPECT_GT(std::abs(got.axis.z()), std::cos(kPi / 180));
  EXPECT_EQ(ch.patches[1].prim.primitive().type, PrimitiveType::plane);
  EXPECT_LT(ch.energy, before);
  EXPECT_FALSE(seg::retype(pb, ch)) << "a second pass has nothing to change";
}

// flange's hub at --seed 2: a short cylinder (height half its radius) that the GA typed sphere.
// retype_spheres gives it the cylinder, whose Σρ is lower; a true sphere cap keeps its type.
TEST(Segmentation, ASphereOnAShortCylinderBecomesTheCylinderAndACapStaysASphere) {
  Context ctx;
  LabeledCloud part =
      sample("hub", {cylinder_z(0.3, 0.0, 0.15), sphere_cap(Vec3(0, 0, 1.0), 0.3, 1.1)}, 6000, 21);
  add_noise(part, 0.002, 22);
  const PointGraph graph = knn_graph(ctx, part.points, 8);
  const seg::Problem pb = noisy_problem(part, graph, 0.002 * bounding_box(part.points).diagonal());
  seg::Chromosome ch;
  ch.label = part.patch;  // 0 cylinder, 1 cap
  ch.patches.resize(2);
  seg::refresh(pb, ch);
  ASSERT_EQ(ch.patches.size(), 2u);
  ASSERT_EQ(ch.patches[1].prim.primitive().type, PrimitiveType::sphere);
  ASSERT_TRUE(give_sphere(pb, ch, 0));
  const double before = ch.energy;
  ASSERT_TRUE(seg::retype_spheres(pb, ch));
  const Primitive& got = ch.patches[0].prim.primitive();
  EXPECT_EQ(got.type, PrimitiveType::cylinder);
  EXPECT_NEAR(got.radius, 0.3, 0.003);
  EXPECT_GT(std::abs(got.axis.z()), std::cos(kPi / 180));
  const Primitive& cap = ch.patches[1].prim.primitive();
  EXPECT_EQ(cap.type, PrimitiveType::sphere);
  EXPECT_NEAR(cap.radius, 0.3, 0.006);
  EXPECT_LT(ch.energy, before);
  EXPECT_FALSE(seg::retype_spheres(pb, ch)) << "a second pass has nothing to change";
}

// The GA fits a patch on an even sample of 400 members, so its primitive jumps when a few members
// change (the stride hits other points: screw's shaft at 1 %). The final refit uses all members:
// the radius is the least-squares one, and four members fewer hardly move it.
TEST(Segmentation, BigPatchesAreRefittedOnAllTheirMembers) {
  Context ctx;
  LabeledCloud part = sample("tube", {cylinder_z(0.3, 0.0, 1.0)}, 8000, 31);
  add_noise(part, 0.005, 32);
  const PointGraph graph = knn_graph(ctx, part.points, 8);
  const double sigma = 0.005 * bounding_box(part.points).diagonal();
  seg::Problem pb = noisy_problem(part, graph, sigma);
  pb.fit.max_points = 400;  // as detect_primitives sets it
  pb.fit.max_iterations = 15;
  auto fitted = [&](int drop_every) {
    seg::Chromosome ch;
    ch.label.assign(part.points.size(), 0);
    if (drop_every > 0)
      for (std::size_t i = 1; i < part.points.size(); i += std::size_t(drop_every)) ch.label[i] = -1;
    ch.patches.resize(1);
    seg::refresh(pb, ch);
    return ch;
  };
  seg::Chromosome a = fitted(0), b = fitted(2000);
  ASSERT_EQ(a.patches.size(), 1u);
  ASSERT_EQ(b.patches[0].members.size() + 4, a.patches[0].members.size());
  const double ra = a.patches[0].prim.primitive().radius, rb = b.patches[0].prim.primitive().radius;
  const double ea = a.energy;
  const std::vector<int> labels = a.label;
  ASSERT_TRUE(seg::refit_on_all_points(pb, a, 0));
  seg::refit_on_all_points(pb, b, 0);
  const double Ra = a.patches[0].prim.primitive().radius, Rb = b.patches[0].prim.primitive().radius;
  EXPECT_EQ(a.patches[0].prim.primitive().type, PrimitiveType::cylinder);
  EXPECT_NEAR(Ra, 0.3, 0.05 * sigma);
  EXPECT_LT(std::abs(Ra - Rb), 0.01 * sigma);
  EXPECT_GT(std::abs(ra - rb), 5 * std::abs(Ra - Rb)) << "the sampled fits jump: " << ra << " " << rb;
  EXPECT_LT(a.energy, ea);
  EXPECT_EQ(a.label, labels);
  seg::Chromosome small = a;
  pb.fit.max_points = 10000;
  EXPECT_FALSE(seg::refit_on_all_points(pb, small, 0)) << "patches within the sample size are left alone";
}

// A narrow chamfer cone between a cylinder and its end disk, shared between the two faces (each
// took the half nearer to it, within the truncation), as the GA leaves stepped_shaft's and
// pipe_tee's narrow bands: insert_bands gives the band its own patch and leaves the faces alone.
TEST(Segmentation, ABandTwoFacesSharedBecomesAPatch) {
  Context ctx;
  LabeledCloud part = sample("chamfered_edge",
                             {cylinder_z(0.5, -0.5, 0.0), frustum_z(0.5, 0.0, 0.44, 0.06), disk(0.44, 0.06, 1.0)},
                             9000, 13);
  add_noise(part, 0.002, 14);
  const PointGraph graph = knn_graph(ctx, part.points, 8);
  const seg::Problem pb = noisy_problem(part, graph, 0.002 * bounding_box(part.points).diagonal());
  seg::Chromosome ch;
  ch.label = part.patch;  // 0 cylinder, 1 cone, 2 disk
  for (std::size_t i = 0; i < part.points.size(); ++i)
    if (part.patch[i] == 1) ch.label[i] = part.points[i].z() < 0.03 ? 0 : 2;
  ch.patches.resize(3);
  seg::refresh(pb, ch);
  ASSERT_EQ(ch.patches.size(), 2u);
  const double before = ch.energy;
  ASSERT_TRUE(seg::insert_bands(pb, ch, 4));
  EXPECT_LT(ch.energy, before);
  ASSERT_EQ(ch.patches.size(), 3u);
  // The band's patch: the label most chamfer points carry.
  std::vector<std::size_t> votes(3, 0);
  for (std::size_t i = 0; i < part.points.size(); ++i)
    if (part.patch[i] == 1 && ch.label[i] >= 0) ++votes[std::size_t(ch.label[i])];
  const int band = int(std::max_element(votes.begin(), votes.end()) - votes.begin());
  std::size_t chamfer = 0, in_band = 0, others = 0, others_in_band = 0;
  for (std::size_t i = 0; i < part.points.size(); ++i) {
    const bool b = ch.label[i] == band;
    if (part.patch[i] == 1) ++chamfer, in_band += b;
    else ++others, others_in_band += b;
  }
  EXPECT_GT(double(in_band), 0.6 * double(chamfer)) << in_band << " of " << chamfer;
  EXPECT_LT(double(others_in_band), 0.02 * double(others)) << others_in_band << " of " << others;
  EXPECT_EQ(ch.patches[std::size_t(band)].prim.primitive().type, PrimitiveType::cone);
  // Faces that meet at a sharp edge without a band keep their two patches.
  LabeledCloud plain = sample("plain_edge", {cylinder_z(0.5, -0.5, 0.0), disk(0.5, 0.0, 1.0)}, 6000, 15);
  add_noise(plain, 0.002, 16);
  const PointGraph g2 = knn_graph(ctx, plain.points, 8);
  const seg::Problem pb2 = noisy_problem(plain, g2, 0.002 * bounding_box(plain.points).diagonal());
  seg::Chromosome c2;
  c2.label = plain.patch;
  c2.patches.resize(2);
  seg::refresh(pb2, c2);
  EXPECT_FALSE(seg::insert_bands(pb2, c2, 4));
  EXPECT_EQ(c2.patches.size(), 2u);
}

// A bolt hole a few δ in radius through a plate, on clean input, where σ is floored at 0.05 δ: no
// plane explains a seed's two rings on the hole (their sagitta is ~15 σ), so with plane seeds only
// the hole gets no patch and stays noise (flange's six bolt holes, l_bracket's hole). The curved
// seeds of the second pass give it its cylinder.
TEST(Segmentation, ABoltHoleOnCleanInputGetsItsCylinder) {
  Context ctx;
  const double r = 0.04;
  const LabeledCloud part = sample("plate_with_hole",
                                   {rect(Vec3(-0.5, -0.5, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1),
                                         [=](const Vec3& x) { return x.head<2>().norm() > r; }),
                                    cylinder_z(r, -0.1, 0.0)},
                                   8000, 21);
  auto hole_share = [&](const SegmentationResult& res, PrimitiveType& type, double& radius) {
    std::map<int, int> votes;
    int hole = 0;
    for (std::size_t i = 0; i < part.points.size(); ++i)
      if (part.patch[i] == 1) ++hole, ++votes[res.segment[i]];
    int best = -1, count = 0;
    for (const auto& [l, c] : votes)
      if (l >= 0 && c > count) best = l, count = c;
    type = best >= 0 ? res.primitives[std::size_t(best)].type : PrimitiveType::plane;
    radius = best >= 0 ? res.primitives[std::size_t(best)].radius : 0.0;
    return double(count) / double(hole);
  };
  PrimitiveType type;
  double radius;
  DetectionParams params;
  params.curved_seeds = false;
  const Outcome planes_only = run(part, ctx, params);
  EXPECT_LT(hole_share(planes_only.result, type, radius), 0.5) << "the mechanism: no plane seeds the hole";
  const Outcome curved = run(part, ctx);
  EXPECT_GT(hole_share(curved.result, type, radius), 0.9);
  EXPECT_EQ(type, PrimitiveType::cylinder);
  EXPECT_NEAR(radius, r, 0.02 * r);
  // The plate keeps its single plane.
  EXPECT_GT(curved.scores.miou, 0.9);
  EXPECT_EQ(curved.result.primitives.size(), 2u);
}

// normal_cap bounds what a wrong normal alone costs a point that lies on the primitive: a point on a
// plane with its normal at 90° costs normal_cap · T, whatever σ_a.
TEST(Segmentation, TheNormalTermIsCappedAtItsFractionOfTheTruncation) {
  Context ctx;
  const std::vector<Vec3> pts{Vec3(0, 0, 0), Vec3(0.1, 0, 0)};
  const std::vector<Vec3> nrm{Vec3(1, 0, 0), Vec3(0, 0.2, 1).normalized()};
  const PointGraph g = knn_graph(ctx, pts, 1);
  seg::Problem pb{pts, nrm, g};
  pb.sigma = 0.01;
  pb.sigma_a = 3 * kPi / 180;
  const PreparedPrimitive plane(Primitive{});  // z = 0, normal +z
  for (double cap : {0.5, 0.25}) {
    pb.normal_cap = cap;
    EXPECT_NEAR(pb.rho(0, plane), cap * pb.truncation, 1e-12);
    // 11.3° at σ_a 3° is (θ/σ_a)² ≈ 14, above either cap.
    EXPECT_NEAR(pb.rho(1, plane), cap * pb.truncation, 1e-12);
  }
  pb.sigma_a = 30 * kPi / 180;  // now 11.3° costs ≈ 0.14, below the cap
  EXPECT_LT(pb.rho(1, plane), 0.2);
}

TEST(Segmentation, RejectsBadInput) {
  Context ctx;
  const LabeledCloud part = box_part(500, 1);
  const PointGraph g = knn_graph(ctx, part.points, 8);
  std::vector<Vec3> few(part.normals.begin(), part.normals.begin() + 10);
  EXPECT_THROW(detect_primitives(ctx, part.points, few, g), InputError);
  std::vector<Vec3> pts = part.points;
  pts[3].x() = std::nan("");
  EXPECT_THROW(detect_primitives(ctx, pts, part.normals, g), InputError);
  DetectionParams p;
  p.population = 0;
  EXPECT_THROW(detect_primitives(ctx, part.points, part.normals, g, p), UsageError);
  p = DetectionParams{};
  p.split_offset = -1;
  EXPECT_THROW(detect_primitives(ctx, part.points, part.normals, g, p), UsageError);
  p = DetectionParams{};
  p.normal_cap = 1.5;
  EXPECT_THROW(detect_primitives(ctx, part.points, part.normals, g, p), UsageError);
  EXPECT_THROW(detect_primitives(ctx, part.points, part.normals, knn_graph(ctx, few, 3)), InputError);
}

TEST(PointGraph, FromMeshAndEdgesIsSymmetricAndDeduplicated) {
  TriangleMesh m;
  m.vertices.resize(4, Vec3::Zero());
  m.faces = {{0, 1, 2}, {0, 2, 3}};
  const PointGraph g = graph_from_mesh(m);
  ASSERT_EQ(g.size(), 4u);
  EXPECT_EQ(g.edge_count(), 5u);
  EXPECT_EQ(std::vector<int>(g.neighbors(0).begin(), g.neighbors(0).end()), (std::vector<int>{1, 2, 3}));
  EXPECT_EQ(std::vector<int>(g.neighbors(1).begin(), g.neighbors(1).end()), (std::vector<int>{0, 2}));
  EXPECT_THROW(graph_from_edges(3, {{0, 3}}), InputError);
  Context ctx;
  const PointGraph k = knn_graph(ctx, {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(5, 0, 0)}, 1);
  EXPECT_EQ(k.edge_count(), 2u);  // 0-1 (mutual) and 2-1 (one-sided, made symmetric)
  for (std::size_t i = 0; i < k.size(); ++i)
    for (int j : k.neighbors(i)) {
      const auto nb = k.neighbors(std::size_t(j));
      EXPECT_NE(std::find(nb.begin(), nb.end(), int(i)), nb.end());
    }
}

// A 1 × 0.6 × 0.02 plate (patches 0, 1 the sheets, 2–5 the rims), 20,000 points, Gaussian noise sigma.
LabeledCloud noisy_thin_plate(double sigma) {
  const double L = 1.0, W = 0.6, t = 0.02;
  const Vec3 lo(-L / 2, -W / 2, -t / 2), X(L, 0, 0), Y(0, W, 0), Z(0, 0, t);
  LabeledCloud part = sample("thin_plate",
                             {rect(lo, X, Y, -Vec3::UnitZ()), rect(lo + Z, X, Y, Vec3::UnitZ()),
                              rect(lo, Y, Z, -Vec3::UnitX()), rect(lo + X, Y, Z, Vec3::UnitX()),
                              rect(lo, X, Z, -Vec3::UnitY()), rect(lo + Y, X, Z, Vec3::UnitY())},
                             20000, 31);
  add_noise(part, sigma, 32);
  return part;
}

// A thin plate (thin_plate's proportions: 1 × 0.6 × 0.02, 0.5 % noise, so its sheets are 3.4 σ apart
// and its rims 2.6 δ tall at 20k points). PCA normals on the rims are the sheets' normals, and ρ's
// normal term gives every rim point to a sheet; rim_normals gives the outline points the outline's
// direction, and the rims get planes of their own.
TEST(Segmentation, ThinPlateRimsGetTheirPlanesWithRimNormals) {
  Context ctx;
  LabeledCloud part = noisy_thin_plate(0.005);
  // Share of the rim points (patches 2–5) in segments whose primitive is a plane within 20° of the
  // rim's own (normal within 20° of horizontal and of the rim's normal).
  auto rim_share = [&](const SegmentationResult& res) {
    int rim = 0, ok = 0;
    for (std::size_t i = 0; i < part.points.size(); ++i) {
      if (part.patch[i] < 2) continue;
      ++rim;
      const int l = res.segment[i];
      if (l < 0) continue;
      const Primitive& p = res.primitives[std::size_t(l)];
      ok += p.type == PrimitiveType::plane &&
            std::abs(p.axis.normalized().dot(part.primitives[std::size_t(part.patch[i])].axis)) > std::cos(20 * kPi / 180);
    }
    return double(ok) / double(rim);
  };
  DetectionParams params;
  params.rim_normals = false;
  const Outcome off = run(part, ctx, params);
  EXPECT_LT(rim_share(off.result), 0.05) << "the mechanism: the sheets take the rims";
  params.rim_normals = true;  // the default
  const Outcome on = run(part, ctx, params);
  EXPECT_GT(on.result.diagnostics.rim_normals, 0);
  EXPECT_GT(rim_share(on.result), 0.4);
  EXPECT_GT(on.scores.miou, off.scores.miou + 0.1);
  // The sheets stay two planes: at most a tenth of either sheet's points go elsewhere.
  for (int sheet = 0; sheet < 2; ++sheet) {
    std::map<int, int> votes;
    int n = 0;
    for (std::size_t i = 0; i < part.points.size(); ++i)
      if (part.patch[i] == sheet) ++n, ++votes[on.result.segment[i]];
    int best = 0;
    for (const auto& [l, c] : votes)
      if (l >= 0) best = std::max(best, c);
    EXPECT_GT(best, 0.85 * n) << "sheet " << sheet;
  }
}

// The same plate: rim_square gives each rim segment a plane containing the sheets' normal, fitted
// to the wall's outline along it and moved onto the footprint's edge, and the outline points join
// those rims. Free fits of the short rim pieces tilt and sit about σ/2 outside the edge.
TEST(Segmentation, ThinPlateRimsAreSquaredOntoTheirSides) {
  Context ctx;
  const double sigma = 0.005;
  LabeledCloud part = noisy_thin_plate(sigma);
  struct Rims {
    double tilt = 0, offset = 0, share = 0;  // worst |axis.z|, mean |offset| from the side, rim points in a rim
    int count = 0;
  };
  auto rims = [&](const SegmentationResult& res) {
    Rims r;
    std::map<int, std::pair<Vec3, int>> centroid;  // rim segment -> sum of its rim points, count
    std::map<int, std::map<int, int>> side_votes;
    int rim_points = 0, in_rim = 0;
    for (std::size_t i = 0; i < part.points.size(); ++i) {
      const int l = res.segment[i];
      const bool rim_seg = l >= 0 && res.primitives[std::size_t(l)].type == PrimitiveType::plane &&
                           std::abs(res.primitives[std::size_t(l)].axis.normalized().z()) < 0.2;
      if (part.patch[i] < 2) continue;
      ++rim_points;
      if (!rim_seg) continue;
      ++in_rim;
      auto& [sum, n] = centroid[l];
      if (n == 0) sum = Vec3::Zero();
      sum += part.points[i];
      ++n;
      ++side_votes[l][part.patch[i]];
    }
    r.share = double(in_rim) / double(rim_points);
    for (const auto& [l, sc] : centroid) {
      if (sc.second < 20) continue;
      int side = -1, best = 0;
      for (const auto& [pt, c] : side_votes[l])
        if (c > best) best = c, side = pt;
      const Primitive& p = res.primitives[std::size_t(l)];
      const Primitive& truth = part.primitives[std::size_t(side)];
      const Vec3 on = project(p, sc.first / double(sc.second));
      r.tilt = std::max(r.tilt, std::abs(p.axis.normalized().z()));
      r.offset += std::abs((on - truth.origin).dot(truth.axis.normalized()));
      ++r.count;
    }
    if (r.count) r.offset /= r.count;
    return r;
  };
  DetectionParams params;
  params.rim_square = false;
  const Rims free_fit = rims(run(part, ctx, params).result);
  const Outcome on = run(part, ctx, DetectionParams{});  // the default (reconstruct's since rim11)
  EXPECT_TRUE(DetectionParams{}.rim_normals && DetectionParams{}.rim_square);
  const Rims squared = rims(on.result);
  EXPECT_GT(on.result.diagnostics.rims_squared, 0);
  EXPECT_GT(on.result.diagnostics.rims_extended, 0);
  ASSERT_GT(squared.count, 4);
  // The sheets' fitted normal is within 0.1° of z; free fits tilt by degrees.
  EXPECT_LT(squared.tilt, 0.005) << "a squared rim contains the sheets' normal";
  EXPECT_GT(free_fit.tilt, 0.05) << "the mechanism: free fits tilt";
  EXPECT_LT(squared.offset, 0.3 * sigma) << "free fits: " << free_fit.offset;
  EXPECT_LT(squared.offset, free_fit.offset);
  EXPECT_GT(squared.share, free_fit.share + 0.1) << squared.share << " vs " << free_fit.share;
}

// The same plate at 1 % noise: its sheets (z = ±0.01) are 1.7σ apart, and stage 1 orients both the
// same way (its normals here all point to -z, as thin_plate's mostly do at 1 %). The GA cuts the
// mixture into planes at about ±0.016 and 0 whose normals follow the input's; wall_sheets refits the
// wall as two sheets (a two-Gaussian fit of the offsets) and gives each point the outward normal of
// the sheet it is likelier on (at 1.7σ about 80 % of either sheet's points are on their own side).
TEST(Segmentation, WallSheetsRecoverBothSheetsOfAThinPlateAtOnePercent) {
  Context ctx;
  LabeledCloud part = noisy_thin_plate(0.01);
  const double sigma = 0.01 * bounding_box(part.points).diagonal();
  std::vector<Vec3> normals = pca_normals_k(ctx, part.points, 16);
  for (Vec3& n : normals)
    if (n.z() > 0) n = -n;
  const PointGraph graph = knn_graph(ctx, part.points, 8);
  DetectionParams params;
  EXPECT_TRUE(params.wall_sheets) << "the default";
  const SegmentationResult on = detect_primitives(ctx, part.points, normals, graph, params);
  params.wall_sheets = false;
  const SegmentationResult off = detect_primitives(ctx, part.points, normals, graph, params);
  EXPECT_EQ(off.diagnostics.wall_sheets, 0);
  ASSERT_EQ(on.diagnostics.wall_sheets, 1);
  ASSERT_EQ(on.wall_sheet.size(), on.primitives.size());
  for (int sheet = 0; sheet < 2; ++sheet) {
    const Vec3 out = sheet == 0 ? Vec3(-Vec3::UnitZ()) : Vec3(Vec3::UnitZ());
    const double z = sheet == 0 ? -0.01 : 0.01;
    int n = 0, right_off = 0, right_on = 0;
    std::map<int, int> votes;
    for (std::size_t i = 0; i < part.points.size(); ++i) {
      const Vec3& p = part.points[i];
      if (part.patch[i] != sheet || std::abs(p.x()) > 0.45 || std::abs(p.y()) > 0.25) continue;  // off the rims
      ++n;
      right_off += off.normals[i].dot(out) > 0.9;
      right_on += on.normals[i].dot(out) > 0.9;
      ++votes[on.segment[i]];
    }
    if (sheet == 1) {
      EXPECT_LT(right_off, 0.1 * n) << "the mechanism: the top sheet keeps the input's -z";
    }
    EXPECT_GT(right_on, 0.72 * n) << "sheet " << sheet;
    int best = -1;
    for (const auto& [l, c] : votes)
      if (best < 0 || c > votes[best]) best = l;
    ASSERT_GE(best, 0);
    EXPECT_GT(votes[best], 0.72 * n);
    EXPECT_EQ(on.wall_sheet[std::size_t(best)], 2) << "stage 1 had most of the wall's signs wrong";
    const Primitive& plane = on.primitives[std::size_t(best)];
    ASSERT_EQ(plane.type, PrimitiveType::plane);
    EXPECT_GT(plane.axis.normalized().dot(out), 0.999) << "outward, sheet " << sheet;
    EXPECT_LT(std::abs(plane.origin.z() - z), 0.3 * sigma) << "sheet " << sheet << " at " << plane.origin.z();
  }
}

// A box has no thin wall: rim_normals replaces no normal and changes nothing.
TEST(Segmentation, RimNormalsLeaveABoxAlone) {
  Context ctx;
  LabeledCloud part = box_part(6000, 5);
  add_noise(part, 0.005, 6);
  DetectionParams params;
  params.rim_normals = false;
  const Outcome off = run(part, ctx, params);
  params.rim_normals = true;
  const Outcome on = run(part, ctx, params);
  EXPECT_EQ(on.result.diagnostics.rim_normals, 0);
  EXPECT_EQ(on.result.segment, off.result.segment);
}
