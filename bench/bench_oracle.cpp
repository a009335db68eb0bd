// What the noise itself takes away (issues 4 and 5): an oracle that knows the exact part labels
// each noisy point with the face nearest to it and orients it by that face's normal (a point whose
// nearest face is turned more than 120° from its own is counted wrong). With the
// benchmark's Gaussian noise that is the Bayes decision between two parallel sheets (a thin wall),
// and close to it elsewhere (near an edge a face's sample density depends on more than the
// distance), so its orientation share and segment mIoU are near-ceilings for `bench_normals`
// and `bench_segmentation` on the same files (docs/metrics.md says how near).
//   bench_oracle [--confusions] GTDIR [GTDIR...]
// For each `primrecon synth` folder, each of points.ply, noisy_0.2.ply, noisy_0.5.ply and
// noisy_1.0.ply present is scored: wrong orientations (oracle more than 120° from the true normal) and the mIoU /
// type accuracy of the oracle labels, with the project's metric (eval/segmentation_metrics).
// --confusions also lists, per (true patch, nearest patch), the points the oracle orients wrongly.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "core/context.hpp"
#include "core/errors.hpp"
#include "eval/segmentation_metrics.hpp"
#include "eval/surface_distance.hpp"
#include "io/io.hpp"

#include <fmt/format.h>

#include <exception>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

using namespace primrecon;

namespace {

struct OracleScore {
  std::size_t points = 0, wrong = 0;
  double miou = 0.0, type_accuracy = 0.0;
  std::map<std::pair<int, int>, std::size_t> confusions;  // (true patch, oracle patch) of wrong orientations
};

// GT surface type per patch, by majority over the GT points (types beyond the four are -1).
std::map<int, int> patch_types(const PointCloud& gt) {
  std::map<int, std::map<int, std::size_t>> votes;
  const auto& patch = gt.labels.at("patch");
  const auto& type = gt.labels.at("surface_type");
  for (std::size_t i = 0; i < gt.size(); ++i) ++votes[patch[i]][type[i]];
  std::map<int, int> result;
  for (const auto& [p, v] : votes) {
    int best = -1;
    std::size_t count = 0;
    for (const auto& [t, c] : v)
      if (c > count) best = t, count = c;
    result[p] = best <= int(PrimitiveType::cone) ? best : -1;
  }
  return result;
}

OracleScore score(Context& ctx, const TriangleMesh& gt_mesh, const SurfaceDistance& to_gt, const PointCloud& noisy) {
  if (!noisy.has_normals() || !noisy.labels.count("patch") || !noisy.labels.count("surface_type"))
    throw InputError("bench_oracle: the cloud needs true normals and the patch and surface_type labels (synth output)");
  const auto& face_patch = gt_mesh.face_labels.at("patch");
  const std::map<int, int> types = patch_types(noisy);
  const std::vector<ClosestPoint> nearest = to_gt.closest_all(ctx, noisy.positions);
  PointCloud labelled;
  labelled.positions = noisy.positions;
  auto& segment = labelled.labels["segment"];
  auto& type = labelled.labels["primitive_type"];
  OracleScore s;
  s.points = noisy.size();
  for (std::size_t i = 0; i < noisy.size(); ++i) {
    const Triangle& t = gt_mesh.faces[std::size_t(nearest[i].face)];
    const Vec3 a = gt_mesh.vertices[std::size_t(t[0])], b = gt_mesh.vertices[std::size_t(t[1])],
               c = gt_mesh.vertices[std::size_t(t[2])];
    // The GT tessellation is oriented outward, like the true normals.
    const int p = face_patch[std::size_t(nearest[i].face)];
    // Only a face turned more than 120° away counts: across a right-angled edge the nearest
    // face's normal is perpendicular to the truth and its sign says nothing.
    if ((b - a).cross(c - a).normalized().dot(noisy.normals[i]) < -0.5) {
      ++s.wrong;
      ++s.confusions[{noisy.labels.at("patch")[i], p}];
    }
    segment.push_back(p);
    const auto it = types.find(p);
    type.push_back(it == types.end() ? -1 : it->second);
  }
  SegmentationInput in;
  in.output = &labelled;
  in.gt = &noisy;
  const SegmentationMetrics m = segmentation_metrics(ctx, in);
  s.miou = m.miou;
  s.type_accuracy = m.type_accuracy_analytic;
  return s;
}

}  // namespace

int run(int argc, char** argv) {
  const bool confusions = argc > 1 && std::string(argv[1]) == "--confusions";
  const int first = confusions ? 2 : 1;
  if (argc <= first) {
    fmt::print(stderr, "usage: bench_oracle [--confusions] GTDIR [GTDIR...]\n");
    return 2;
  }
  Context ctx;
  fmt::print("| part | input | points | oracle wrong | oracle correct % | oracle mIoU | oracle type acc |\n");
  fmt::print("|---|---|---|---|---|---|---|\n");
  for (int a = first; a < argc; ++a) {
    const std::filesystem::path dir = argv[a];
    const TriangleMesh gt_mesh = io::read_mesh((dir / "mesh.ply").string());
    if (!gt_mesh.face_labels.count("patch"))
      throw InputError(fmt::format("bench_oracle: {} has no face label 'patch' (not a synth folder?)", (dir / "mesh.ply").string()));
    const SurfaceDistance to_gt(gt_mesh);
    for (const char* name : {"points.ply", "noisy_0.2.ply", "noisy_0.5.ply", "noisy_1.0.ply"}) {
      if (!std::filesystem::exists(dir / name)) continue;
      const PointCloud noisy = io::read_point_cloud((dir / name).string());
      const OracleScore s = score(ctx, gt_mesh, to_gt, noisy);
      fmt::print("| {} | {} | {} | {} | {:.2f} | {:.3f} | {:.3f} |\n", dir.filename().string(), name, s.points, s.wrong,
                 100.0 * double(s.points - s.wrong) / double(s.points), s.miou, s.type_accuracy);
      if (confusions)
        for (const auto& [pq, c] : s.confusions)   fmt::print("    wrong: true patch {} -> nearest patch {}: {}\n", pq.first, pq.second, c);
    }
  }
  return 0;
}

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const Error& e) {
    fmt::print(stderr, "bench_oracle: {}\n", e.what());
    return int(e.exit_code());
  } catch (const std::exception& e) {
    fmt::print(stderr, "bench_oracle: {}\n", e.what());
    return 1;
  }
}
