// SPDX-License-Identifier: GPL-3.0-or-later
// Stage 2 on built-in parts made of the four primitive types, against their ground truth.
#include "core/errors.hpp"
#include "segmentation/segmentation.hpp"
#include "test_segmentation_parts.hpp"
#include "test_segmentation_util.hpp"

#include <gtest/gtest.h>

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
