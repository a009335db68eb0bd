// SPDX-License-Identifier: GPL-3.0-or-later
#include "spatial/kdtree.hpp"

#include "core/errors.hpp"
#include "core/parallel.hpp"

#include <nanoflann.hpp>

#include <limits>

namespace primrecon {

namespace {
struct Adaptor {
  const std::vector<Vec3>* points;
  std::size_t kdtree_get_point_count() const { return points->size(); }
  double kdtree_get_pt(std::size_t i, std::size_t d) const { return (*points)[i][int(d)]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const { return false; }
};
using Index = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Adaptor>, Adaptor, 3, unsigned>;
}  // namespace

struct KdTree::Impl {
  Adaptor adaptor;
  Index index;
  explicit Impl(const std::vector<Vec3>* pts)
      : adaptor{pts}, index(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(12)) {}
};

KdTree::KdTree(std::vector<Vec3> points) : points_(std::move(points)) {
  for (const Vec3& p : points_)
    if (!p.allFinite()) throw InputError("kd-tree: a point has NaN or infinite coordinates");
  impl_ = std::make_unique<Impl>(&points_);
}
KdTree::~KdTree() = default;
KdTree::KdTree(KdTree&& o) noexcept : points_(std::move(o.points_)), impl_(std::move(o.impl_)) {
  // The adaptor points at the vector object, which moved: re-aim it at ours.
  if (impl_) impl_->adaptor.points = &points_;
}
KdTree& KdTree::operator=(KdTree&& o) noexcept {
  points_ = std::move(o.points_);
  impl_ = std::move(o.impl_);
  if (impl_) impl_->adaptor.points = &points_;
  return *this;
}

void KdTree::knn(const Vec3& q, int k, std::vector<int>& index, std::vector<double>& sq_distance) const {
  const std::size_t kk = std::min<std::size_t>(std::size_t(std::max(k, 0)), points_.size());
  // nanoflann writes unsigned indices straight into `index` (int and unsigned may alias, and
  // indices are < 2^31): no temporary per query.
  index.resize(kk);
  sq_distance.resize(kk);
  const std::size_t found =
      kk ? impl_->index.knnSearch(q.data(), kk, reinterpret_cast<unsigned*>(index.data()), sq_distance.data()) : 0;
  index.resize(found);
  sq_distance.resize(found);
}

int KdTree::nearest(const Vec3& q, double* sq_distance) const {
  if (points_.empty()) return -1;
  unsigned i = 0;
  double d = 0;
  impl_->index.knnSearch(q.data(), 1, &i, &d);
  if (sq_distance) *sq_distance = d;
  return int(i);
}

namespace {
template <class Index>
void radius_search(const Index& tree, const Vec3& q, double r, bool sorted, std::vector<int>& index,
                   std::vector<double>* sq_distance) {
  thread_local std::vector<std::pair<unsigned, double>> matches;
  matches.clear();
  tree.radiusSearch(q.data(), r * r, matches, nanoflann::SearchParams(32, 0.f, sorted));
  index.resize(matches.size());
  if (sq_distance) sq_distance->resize(matches.size());
  for (std::size_t i = 0; i < matches.size(); ++i) {
    index[i] = int(matches[i].first);
    if (sq_distance) (*sq_distance)[i] = matches[i].second;
  }
}
}  // namespace

void KdTree::radius(const Vec3& q, double r, std::vector<int>& index, std::vector<double>* sq_distance) const {
  radius_search(impl_->index, q, r, true, index, sq_distance);
}

void KdTree::radius_unsorted(const Vec3& q, double r, std::vector<int>& index, std::vector<double>* sq_distance) const {
  radius_search(impl_->index, q, r, false, index, sq_distance);
}

namespace {
KnnTable knn_rows(Context& ctx, const KdTree& tree, const std::vector<Vec3>& queries, int k, bool exclude_self) {
  if (k < 1) throw UsageError("kd-tree: k must be at least 1");
  KnnTable t;
  t.k = k;
  t.index.assign(queries.size() * std::size_t(k), -1);
  t.sq_distance.assign(queries.size() * std::size_t(k), std::numeric_limits<double>::infinity());
  parallel_for(ctx, queries.size(), [&](std::size_t q) {
    thread_local std::vector<int> idx;
    thread_local std::vector<double> d;
    tree.knn(queries[q], k + (exclude_self ? 1 : 0), idx, d);
    std::size_t out = q * std::size_t(k), end = out + std::size_t(k);
    bool skipped = !exclude_self;
    for (std::size_t j = 0; j < idx.size() && out < end; ++j) {
      // Among duplicates the query itself may not come first: skip exactly its own index, or
      // the last candidate if its own index was not returned.
      if (!skipped && (idx[j] == int(q) || j + 1 == idx.size())) {
        skipped = true;
        continue;
      }
      t.index[out] = idx[j];
      t.sq_distance[out] = d[j];
      ++out;
    }
  }, 512);
  return t;
}
}  // namespace

KnnTable KdTree::knn_all(Context& ctx, const std::vector<Vec3>& queries, int k) const {
  return knn_rows(ctx, *this, queries, k, false);
}

KnnTable KdTree::knn_self(Context& ctx, int k) const { return knn_rows(ctx, *this, points_, k, true); }

std::vector<double> point_spacing(Context& ctx, const KdTree& tree, int k) {
  k = std::min<int>(k, int(tree.size()) - 1);
  std::vector<double> per_point(tree.size(), 0.0);
  if (k < 1) return per_point;
  const KnnTable t = tree.knn_self(ctx, k);
  parallel_for(ctx, tree.size(), [&](std::size_t i) {
    double s = 0;
    for (int j = 0; j < k; ++j) s += std::sqrt(t.row_sq_distance(i)[j]);
    per_point[i] = s / k;
  });
  return per_point;
}

double average_spacing(Context& ctx, const std::vector<Vec3>& points, int k) {
  if (points.size() < 2) throw InputError("average spacing needs at least two points");
  const std::vector<double> per_point = point_spacing(ctx, KdTree(points), k);
  double total = 0;  // summed in order so the result does not depend on the thread count
  for (double v : per_point) total += v;
  return total / double(points.size());
}

}  // namespace primrecon
