// What the noise itself takes away (issues 4 and 5): an oracle that knows the exact part labels
// each noisy point with the face nearest to it and orients it by that face's normal (a point whose
// nearest face is turned more than 120° from its own is counted wrong). With the
// benchmark's Gaussian noise that is the Bayes decision between two parallel sheets (a thin wall),
// and close to it elsewhere (near an edge a face's sample density depends on more than the
// distance), so its orientation share and segment mIoU are near-ceilings for `bench_normals`
// and `bench_segmentation` on the same files (docs/metrics.md says how near).
//   bench_oracle [--confusions] [--posterior DENSEROOT] GTDIR [GTDIR...]
// --posterior adds the posterior oracle: DENSEROOT/<part>/points.ply is a second, denser clean sample
// of the same part drawn with another seed (`primrecon --seed 11 synth PART --points 500000
// --perturbed 0 -o DENSEROOT/PART`). With Gaussian noise of known σ, P(face f | x) is proportional to
// the sum over f's dense samples y of exp(-|x - y|²/2σ²): the Bayes posterior, edges included (the
// nearest face ignores that a face ends at its edge). Its argmax labels maximise the expected number
// of correct labels; dividing the posterior by (samples of f)^γ favours small faces, and the best
// γ of a few shows how much a mean over faces (mIoU) can gain from that. Its sign column is a
// position-only vote, sign(Σ w_y n_y·n) with the true normal's line n: an illustration, not a
// ceiling (given the true line, only parallel opposite sheets leave the sign undecided).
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
#include "spatial/kdtree.hpp"

#include <nlohmann/json.hpp>

#include <fmt/format.h>

#include <cmath>
#include <exception>
#include <fstream>
#include <filesystem>
#include <algorithm>
#include <map>
#include <memory>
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

double segmentation_miou(Context& ctx, const PointCloud& noisy, const std::map<int, int>& types, const std::vector<int>& label,
                         double* type_accuracy) {
  PointCloud labelled;
  labelled.positions = noisy.positions;
  auto& segment = labelled.labels["segment"];
  auto& type = labelled.labels["primitive_type"];
  for (const int p : label) {
    segment.push_back(p);
    const auto it = types.find(p);
    type.push_back(it == types.end() ? -1 : it->second);
  }
  SegmentationInput in;
  in.output = &labelled;
  in.gt = &noisy;
  const SegmentationMetrics m = segmentation_metrics(ctx, in);
  if (type_accuracy) *type_accuracy = m.type_accuracy_analytic;
  return m.miou;
}

OracleScore score(Context& ctx, const TriangleMesh& gt_mesh, const SurfaceDistance& to_gt, const PointCloud& noisy) {
  if (!noisy.has_normals() || !noisy.labels.count("patch") || !noisy.labels.count("surface_type"))
    throw InputError("bench_oracle: the cloud needs true normals and the patch and surface_type labels (synth output)");
  const auto& face_patch = gt_mesh.face_labels.at("patch");
  const std::map<int, int> types = patch_types(noisy);
  const std::vector<ClosestPoint> nearest = to_gt.closest_all(ctx, noisy.positions);
  std::vector<int> label;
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
    label.push_back(p);
  }
  s.miou = segmentation_miou(ctx, noisy, types, label, &s.type_accuracy);
  return s;
}


struct PosteriorScore {
  std::size_t wrong = 0;
  double miou_map = 0.0, type_accuracy_map = 0.0;
  double best_gamma = 0.0, miou_best = 0.0;
};

PosteriorScore posterior_score(Context& ctx, const PointCloud& dense, const KdTree& dense_tree, const PointCloud& noisy,
                               double sigma) {
  const auto& dense_patch = dense.labels.at("patch");
  std::map<int, std::size_t> face_samples;
  for (const int p : dense_patch) ++face_samples[p];
  const std::map<int, int> types = patch_types(noisy);
  // Per point, the posterior mass of each face (unnormalised), kept sparse.
  std::vector<std::vector<std::pair<int, double>>> mass(noisy.size());
  PosteriorScore s;
  std::vector<int> index;
  std::vector<double> sq;
  for (std::size_t i = 0; i < noisy.size(); ++i) {
    const Vec3& x = noisy.positions[i];
    dense_tree.radius(x, 3.5 * sigma, index, &sq);
    if (index.empty()) {  // far outside every face: the nearest sample decides
      double d = 0.0;
      index.assign(1, dense_tree.nearest(x, &d));
      sq.assign(1, 0.0);
    }
    double orientation = 0.0;
    auto& m = mass[i];
    for (std::size_t j = 0; j < index.size(); ++j) {
      const double w = std::exp(-sq[j] / (2.0 * sigma * sigma));
      const auto y = std::size_t(index[j]);
      orientation += w * dense.normals[y].dot(noisy.normals[i]);
      const int p = dense_patch[y];
      auto it = std::find_if(m.begin(), m.end(), [p](const auto& e) { return e.first == p; });
      if (it == m.end()) m.emplace_back(p, w);
      else it->second += w;
    }
    if (orientation < 0.0) ++s.wrong;
  }
  const auto labels_for = [&](double gamma) {
    std::vector<int> label(noisy.size(), -1);
    for (std::size_t i = 0; i < noisy.size(); ++i) {
      double best = -1.0;
      for (const auto& [p, w] : mass[i]) {
        const double v = w / std::pow(double(face_samples[p]), gamma);
        if (v > best) best = v, label[i] = p;
      }
    }
    return label;
  };
  s.miou_map = segmentation_miou(ctx, noisy, types, labels_for(0.0), &s.type_accuracy_map);
  s.miou_best = s.miou_map;
  for (const double gamma : {0.25, 0.5, 0.75, 1.0}) {
    const double miou = segmentation_miou(ctx, noisy, types, labels_for(gamma), nullptr);
    if (miou > s.miou_best) s.miou_best = miou, s.best_gamma = gamma;
  }
  return s;
}

double noise_sigma(const std::filesystem::path& dir, const std::string& name) {
  std::ifstream in(dir / "part.json");
  if (!in) throw InputError(fmt::format("bench_oracle: {} is missing (needed for σ)", (dir / "part.json").string()));
  const double diagonal = nlohmann::json::parse(in).at("diagonal").get<double>();
  if (name == "noisy_0.2.ply") return 0.002 * diagonal;
  if (name == "noisy_0.5.ply") return 0.005 * diagonal;
  if (name == "noisy_1.0.ply") return 0.010 * diagonal;
  return 0.0;
}
}  // namespace

int run(int argc, char** argv) {
  bool confusions = false;
  std::filesystem::path dense_root;
  int first = 1;
  for (; first < argc; ++first) {
    const std::string a = argv[first];
    if (a == "--confusions") confusions = true;
    else if (a == "--posterior" && first + 1 < argc) dense_root = argv[++first];
    else break;
  }
  if (argc <= first) {
    fmt::print(stderr, "usage: bench_oracle [--confusions] [--posterior DENSEROOT] GTDIR [GTDIR...]\n");
    return 2;
  }
  Context ctx;
  const bool posterior = !dense_root.empty();
  fmt::print("| part | input | points | oracle wrong | oracle correct % | oracle mIoU | oracle type acc |{}\n",
             posterior ? " posterior wrong | posterior correct % | posterior mIoU | posterior type acc | best γ | mIoU at best γ |" : "");
  fmt::print("|---|---|---|---|---|---|---|{}\n", posterior ? "---|---|---|---|---|---|" : "");
  for (int a = first; a < argc; ++a) {
    const std::filesystem::path dir = argv[a];
    const TriangleMesh gt_mesh = io::read_mesh((dir / "mesh.ply").string());
    if (!gt_mesh.face_labels.count("patch"))
      throw InputError(fmt::format("bench_oracle: {} has no face label 'patch' (not a synth folder?)", (dir / "mesh.ply").string()));
    const SurfaceDistance to_gt(gt_mesh);
    PointCloud dense;
    std::unique_ptr<KdTree> dense_tree;
    if (posterior) {
      const auto path = dense_root / dir.filename() / "points.ply";
      dense = io::read_point_cloud(path.string());
      if (!dense.has_normals() || !dense.labels.count("patch"))
        throw InputError(fmt::format("bench_oracle: {} needs normals and the patch label (synth output)", path.string()));
      dense_tree = std::make_unique<KdTree>(dense.positions);
    }
    for (const char* name : {"points.ply", "noisy_0.2.ply", "noisy_0.5.ply", "noisy_1.0.ply"}) {
      if (!std::filesystem::exists(dir / name)) continue;
      const PointCloud noisy = io::read_point_cloud((dir / name).string());
      const OracleScore s = score(ctx, gt_mesh, to_gt, noisy);
      fmt::print("| {} | {} | {} | {} | {:.2f} | {:.3f} | {:.3f} |", dir.filename().string(), name, s.points, s.wrong,
                 100.0 * double(s.points - s.wrong) / double(s.points), s.miou, s.type_accuracy);
      const double sigma = posterior ? noise_sigma(dir, name) : 0.0;
      if (sigma > 0.0) {
        const PosteriorScore b = posterior_score(ctx, dense, *dense_tree, noisy, sigma);
        fmt::print(" {} | {:.2f} | {:.3f} | {:.3f} | {} | {:.3f} |", b.wrong, 100.0 * double(s.points - b.wrong) / double(s.points),
                   b.miou_map, b.type_accuracy_map, b.best_gamma, b.miou_best);
      } else if (posterior) {
        fmt::print(" – | – | – | – | – | – |");
      }
      fmt::print("\n");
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
