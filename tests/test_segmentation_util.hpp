// Helpers of the segmentation tests and benchmark: PCA normals (sign arbitrary) and the
// segment-vs-ground-truth scores (one-to-one IoU matching, point-wise type accuracy).
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"
#include "core/parallel.hpp"
#include "primitives/primitive.hpp"
#include "segmentation/chromosome.hpp"
#include "spatial/kdtree.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <map>
#include <tuple>
#include <vector>

namespace primrecon::testparts {

// A chromosome with the given labels (patch ids 0..max), its patches refitted.
inline seg::Chromosome labelled(const seg::Problem& pb, const std::vector<int>& label) {
  seg::Chromosome ch;
  ch.label = label;
  ch.patches.resize(std::size_t(*std::max_element(label.begin(), label.end()) + 1));
  seg::refresh(pb, ch);
  return ch;
}

inline std::vector<Vec3> pca_normals_k(Context& ctx, const std::vector<Vec3>& pts, int k) {
  const KdTree tree(pts);
  const KnnTable t = tree.knn_all(ctx, pts, k);
  std::vector<Vec3> n(pts.size());
  parallel_for(ctx, pts.size(), [&](std::size_t i) {
    Vec3 c = Vec3::Zero();
    int m = 0;
    for (int j = 0; j < k; ++j)
      if (t.row(i)[j] >= 0) c += pts[std::size_t(t.row(i)[j])], ++m;
    c /= m;
    Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
    for (int j = 0; j < k; ++j)
      if (t.row(i)[j] >= 0) {
        const Vec3 d = pts[std::size_t(t.row(i)[j])] - c;
        C += d * d.transpose();
      }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
    n[i] = es.eigenvectors().col(0).normalized();
  });
  return n;
}

struct Scores {
  double miou = 0, type_accuracy = 0;
  int segments = 0;
};

// One-to-one matching of GT patches and predicted segments by decreasing IoU (greedy; equals the
// Hungarian optimum whenever every GT patch has a clearly dominant segment). mIoU over GT patches.
inline Scores score(const std::vector<int>& gt, const std::vector<PrimitiveType>& gt_type, const std::vector<int>& seg,
                    const std::vector<int>& seg_type) {
  std::map<std::pair<int, int>, int> inter;
  std::map<int, int> gt_count, seg_count;
  for (std::size_t i = 0; i < gt.size(); ++i) {
    ++gt_count[gt[i]];
    if (seg[i] >= 0) ++seg_count[seg[i]], ++inter[{gt[i], seg[i]}];
  }
  std::vector<std::tuple<double, int, int>> pairs;
  for (const auto& [k, c] : inter) pairs.emplace_back(double(c) / double(gt_count[k.first] + seg_count[k.second] - c), k.first, k.second);
  std::sort(pairs.begin(), pairs.end(), [](const auto& a, const auto& b) { return std::get<0>(a) > std::get<0>(b); });
  std::map<int, double> best;
  std::map<int, bool> used;
  for (const auto& [iou, g, s] : pairs)
    if (!best.count(g) && !used[s]) best[g] = iou, used[s] = true;
  Scores out;
  for (const auto& [g, c] : gt_count) out.miou += best.count(g) ? best[g] : 0.0;
  out.miou /= double(gt_count.size());
  std::size_t ok = 0;
  for (std::size_t i = 0; i < gt.size(); ++i)
    ok += seg[i] >= 0 && seg_type[std::size_t(seg[i])] == int(gt_type[std::size_t(gt[i])]);
  out.type_accuracy = double(ok) / double(gt.size());
  out.segments = int(seg_count.size());
  return out;
}

}  // namespace primrecon::testparts
