// Where a reconstructed mesh misses the ground truth (issue 7 diagnosis): the output mesh's
// samples farther than τ from the GT (the precision side of F1) and the GT samples farther than τ
// from the output (the recall side), tallied by the GT face they are on and by what the output
// points around them are: feature points, points stage 4 projected onto a primitive (so a far one
// sits on a wrong primitive), or points left where equation (3.1) put them.
//   bench_mesh_errors OUTDIR GTDIR [samples=20000] [far.ply]
// OUTDIR is `primrecon reconstruct`'s folder (mesh.ply, points.ply, primitives.json), GTDIR a
// `primrecon synth` folder. far.ply receives the far samples with int properties side (0 = output
// sample, 1 = GT sample), patch (GT face), status (0 feature, 1 projected, 2 unprojected) and
// near_edge (within 3δ of a GT sharp edge).
// SPDX-License-Identifier: GPL-3.0-or-later
#include "core/context.hpp"
#include "core/errors.hpp"
#include "eval/primitives_json.hpp"
#include "eval/sampling.hpp"
#include "eval/surface_distance.hpp"
#include "io/io.hpp"
#include "spatial/kdtree.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <map>
#include <string>
#include <vector>

using namespace primrecon;

namespace {

enum Status { kFeature = 0, kProjected = 1, kUnprojected = 2 };

struct Tally {
  std::size_t far = 0, near_edge = 0, by_status[3] = {0, 0, 0};
};

}  // namespace

int run(int argc, char** argv) {
  if (argc < 3) {
    fmt::print(stderr, "usage: bench_mesh_errors OUTDIR GTDIR [samples=20000] [far.ply]\n");
    return 2;
  }
  const std::string out = argv[1], gtdir = argv[2];
  const std::size_t samples = argc > 3 ? std::stoul(argv[3]) : 20000;
  Context ctx;
  const TriangleMesh mesh = io::read_mesh(out + "/mesh.ply");
  const PointCloud points = io::read_point_cloud(out + "/points.ply");
  const std::map<int, Primitive> prims = read_primitives_json(out + "/primitives.json");
  const TriangleMesh gt = io::read_mesh(gtdir + "/mesh.ply");
  const CurveNetwork edges = io::read_curves(gtdir + "/sharp_edges.ply");
  const std::vector<int>& point_of = mesh.vertex_labels.at("point");
  const std::vector<int>& segment = points.labels.at("segment");
  const std::vector<int>& is_feature = points.labels.at("is_feature");
  const std::vector<int>& gt_patch = gt.face_labels.at("patch");
  const Box3 box = bounding_box(gt.vertices);
  const double tau = 0.005 * box.longest_side();
  const double delta = average_spacing(ctx, points.positions);

  // Status of each output point.
  std::vector<int> status(points.size(), kUnprojected);
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (is_feature[i]) status[i] = kFeature;
    else if (auto it = prims.find(segment[i]);
             it != prims.end() && std::abs(signed_distance(it->second, points.positions[i])) < 1e-7 * box.longest_side())
      status[i] = kProjected;
  }
  auto face_status = [&](const Triangle& t) {
    int s = kProjected;
    for (int v : t) {
      const int st = status[std::size_t(point_of[std::size_t(v)])];
      if (st == kFeature) return int(kFeature);
      if (st == kUnprojected) s = kUnprojected;
    }
    return s;
  };
  const SurfaceDistance to_gt(gt), to_out(mesh);
  const SegmentDistance to_edge(edges);

  struct Far {
    Vec3 x;
    int side, patch, status, near_edge;
  };
  std::vector<Far> far;
  std::map<int, Tally> prec, rec;  // by GT patch
  std::size_t prec_far = 0, rec_far = 0;
  // Precision side: output samples far from the GT.
  const SurfaceSamples so = sample_surface(ctx, mesh, samples, 1);
  const auto so_gt = to_gt.closest_all(ctx, so.positions);
  for (std::size_t k = 0; k < so.positions.size(); ++k) {
    if (so_gt[k].distance < tau) continue;
    const int patch = gt_patch[std::size_t(so_gt[k].face)];
    const int st = face_status(mesh.faces[std::size_t(so.faces[k])]);
    const int ne = to_edge.closest(so.positions[k]).distance < 3 * delta;
    Tally& t = prec[patch];
    ++t.far, t.near_edge += ne, ++t.by_status[st];
    far.push_back({so.positions[k], 0, patch, st, ne});
    ++prec_far;
  }
  // Recall side: GT samples far from the output.
  const SurfaceSamples sg = sample_surface(ctx, gt, samples, 2);
  const auto sg_out = to_out.closest_all(ctx, sg.positions);
  std::map<int, std::size_t> gt_count;
  for (std::size_t k = 0; k < sg.positions.size(); ++k) {
    const int patch = gt_patch[std::size_t(sg.faces[k])];
    ++gt_count[patch];
    if (sg_out[k].distance < tau) continue;
    const int st = face_status(mesh.faces[std::size_t(sg_out[k].face)]);
    const int ne = to_edge.closest(sg.positions[k]).distance < 3 * delta;
    Tally& t = rec[patch];
    ++t.far, t.near_edge += ne, ++t.by_status[st];
    far.push_back({sg.positions[k], 1, patch, st, ne});
    ++rec_far;
  }
  const double P = 1.0 - double(prec_far) / double(samples), R = 1.0 - double(rec_far) / double(samples);
  fmt::print("tau {:.5f}  delta {:.5f}  precision {:.4f}  recall {:.4f}  F1 {:.4f}\n", tau, delta, P, R,
             2 * P * R / (P + R));
  std::size_t st_all[2][3] = {{0, 0, 0}, {0, 0, 0}}, ne_all[2] = {0, 0};
  for (const Far& f : far) ++st_all[f.side][f.status], ne_all[f.side] += f.near_edge;
  for (int side = 0; side < 2; ++side)
    fmt::print("{:9s} far {:5d}: near a GT edge (3δ) {:5d} | feature {:5d} projected {:5d} unprojected {:5d}\n",
               side ? "GT->out" : "out->GT", side ? rec_far : prec_far, ne_all[side], st_all[side][0],
               st_all[side][1], st_all[side][2]);
  // GT face types from part.json.
  std::map<int, std::string> type;
  if (std::ifstream pj(gtdir + "/part.json"); pj) {
    const nlohmann::json j = nlohmann::json::parse(pj);
    for (const auto& f : j.at("faces")) type[f.at("id").get<int>()] = f.at("type").get<std::string>();
  }
  fmt::print("| GT face | type | share | out->GT far (edge/feat/proj/unproj) | GT->out far (edge/feat/proj/unproj) |\n");
  for (const auto& [patch, count] : gt_count) {
    const Tally a = prec.count(patch) ? prec[patch] : Tally{}, b = rec.count(patch) ? rec[patch] : Tally{};
    if (a.far + b.far == 0) continue;
    fmt::print("| {} | {} | {:.3f} | {} ({}/{}/{}/{}) | {} ({}/{}/{}/{}) |\n", patch, type[patch],
               double(count) / double(samples), a.far, a.near_edge, a.by_status[0], a.by_status[1], a.by_status[2],
               b.far, b.near_edge, b.by_status[0], b.by_status[1], b.by_status[2]);
  }
  if (argc > 4) {
    PointCloud pc;
    for (const Far& f : far) {
      pc.positions.push_back(f.x);
      pc.labels["side"].push_back(f.side);
      pc.labels["patch"].push_back(f.patch);
      pc.labels["status"].push_back(f.status);
      pc.labels["near_edge"].push_back(f.near_edge);
    }
    if (!pc.positions.empty()) io::write_point_cloud(argv[4], pc);
  }
  return 0;
}

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const Error& e) {
    fmt::print(stderr, "bench_mesh_errors: {}\n", e.what());
    return int(e.exit_code());
  } catch (const std::exception& e) {
    fmt::print(stderr, "bench_mesh_errors: {}\n", e.what());
    return 4;
  }
}
