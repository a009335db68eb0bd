// Stage 2 benchmark: the GA (detect_primitives) beside CGAL's Efficient RANSAC and CGAL's region
// growing (planes) on the built-in parts made of the four primitive types and on the tessellated
// B-rep parts (face labels), at several noise levels: mIoU (Hungarian), type accuracy,
// P-coverage, residual, time. Usage:
//   bench_segmentation [--points 50000] [--noise 0,0.005,0.01] [--threads 0] [--seed 1]
//                      [--brep DIR] [--parts box,capped_cylinder,...] [--methods ga,ransac,rg]
//                      [--population P] [--generations G] [--offspring O]   (GA settings)
// Synth mode (ground truth from `primrecon synth` folders, metrics by `primrecon eval`):
//   bench_segmentation --synth GT1,GT2,... --out DIR [--noise 0,0.005,0.01] [--stage1 real|standin]
//                      [--stage1-cache DIR] [--split-offset SIGMA] [--ring-band DEG]
//                      [--merge-separated 0|1] [--ga-json '{"band_rings": 0, ...}']  (any DetectionParams)
// reads each folder's points.ply (noise 0) or noisy_<0.2|0.5|1.0>.ply, positions only, runs stage 1
// (build_connectivity; "standin": PCA normals + kNN graph), then each method on the same normals,
// and writes DIR/<part>/<noise>/<method>.ply (int "segment", "primitive_type") and
// <method>.primitives.json, plus one line per run in DIR/times.tsv (seconds of stage 2 alone).
// --stage1-cache keeps each input's stage-1 normals and graph in the pipeline's frame (DIR/<part>/<noise>.<stage1>.frame.bin,
// checked against the positions), so that repeated stage-2 runs skip stage 1.
// bench/segmentation_synth.sh runs it, `primrecon eval --primitives` on every output, and the tables.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "bench_segmentation_cgal.hpp"

#include "../tests/test_segmentation_parts.hpp"
#include "connectivity/connectivity.hpp"
#include "core/context.hpp"
#include "core/normalize.hpp"
#include "core/random.hpp"
#include "eval/segmentation_metrics.hpp"
#include "io/io.hpp"
#include "pipeline/segment_points.hpp"
#include "segmentation/segmentation.hpp"
#include "segmentation/standin.hpp"
#include "spatial/kdtree.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <filesystem>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

using namespace primrecon;

namespace {

// The CGAL baselines' hand-set parameters, one set for every mode.
bench::BaselineSettings baseline_settings(double noise, double diag, double spacing, std::size_t points,
                                          std::uint64_t seed) {
  bench::BaselineSettings bs;
  bs.epsilon = std::max(3 * noise * diag, 0.004 * diag);
  bs.cluster_epsilon = 3 * spacing;
  bs.normal_degrees = noise > 0 ? 35 : 25;
  bs.min_points = std::max(20, int(points / 1000));
  bs.seed = seed;
  return bs;
}

struct Dataset {
  std::string name;
  bool analytic_only = true;
  std::vector<Vec3> points, normals;  // exact normals
  std::vector<int> patch, surface_type;
  std::map<int, Primitive> gt_primitives;
};

Dataset from_part(const testparts::LabeledCloud& c) {
  Dataset d;
  d.name = c.name;
  d.points = c.points;
  d.normals = c.normals;
  d.patch = c.patch;
  for (int p : c.patch) d.surface_type.push_back(int(c.primitives[std::size_t(p)].type));
  for (std::size_t k = 0; k < c.primitives.size(); ++k) d.gt_primitives[int(k)] = c.primitives[k];
  return d;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string t; std::getline(ss, t, sep);)
    if (!t.empty()) out.push_back(t);
  return out;
}

// Area-uniform samples of a tessellated B-rep part; each sample keeps its face's B-rep tag.
Dataset from_tessellation(const std::string& dir, const std::string& stem, int count, std::uint64_t seed) {
  Dataset d;
  d.name = stem;
  d.analytic_only = false;
  TriangleMesh m = io::read_mesh(dir + "/" + stem + ".off");
  apply(normalization_for(bounding_box(m.vertices)), m);
  std::vector<int> tag;
  {
    std::ifstream f(dir + "/" + stem + ".patches.txt");
    for (std::string line; std::getline(f, line);)
      if (!line.empty() && line[0] != '#') tag.push_back(std::stoi(line));
  }
  std::map<int, int> type_of;
  {
    std::ifstream f(dir + "/" + stem + ".patchtypes.txt");
    const std::map<std::string, int> code{{"Plane", 0}, {"Sphere", 1}, {"Cylinder", 2}, {"Cone", 3}, {"Torus", 4},
                                          {"BSplineSurface", 5}};
    for (std::string line; std::getline(f, line);) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream ls(line);
      int t;
      std::string name;
      ls >> t >> name;
      type_of[t] = code.count(name) ? code.at(name) : 6;
      if (type_of[t] > 3) d.analytic_only = false;
    }
  }
  if (tag.size() != m.faces.size()) {
    std::fprintf(stderr, "%s: %zu face tags for %zu faces\n", stem.c_str(), tag.size(), m.faces.size());
    std::exit(3);
  }
  std::vector<double> cdf;
  double total = 0;
  for (const Triangle& t : m.faces) {
    total += 0.5 * (m.vertices[std::size_t(t[1])] - m.vertices[std::size_t(t[0])])
                       .cross(m.vertices[std::size_t(t[2])] - m.vertices[std::size_t(t[0])])
                       .norm();
    cdf.push_back(total);
  }
  Rng rng = make_rng(seed, 11);
  for (int s = 0; s < count; ++s) {
    const std::size_t f = std::size_t(std::lower_bound(cdf.begin(), cdf.end(), uniform01(rng) * total) - cdf.begin());
    const Triangle& t = m.faces[std::min(f, m.faces.size() - 1)];
    double u = uniform01(rng), v = uniform01(rng);
    if (u + v > 1) u = 1 - u, v = 1 - v;
    const Vec3 a = m.vertices[std::size_t(t[0])], b = m.vertices[std::size_t(t[1])], c = m.vertices[std::size_t(t[2])];
    d.points.push_back(a + u * (b - a) + v * (c - a));
    d.normals.push_back((b - a).cross(c - a).normalized());
    const int p = tag[std::min(f, tag.size() - 1)];
    d.patch.push_back(p);
    d.surface_type.push_back(type_of.count(p) ? type_of[p] : 6);
  }
  return d;
}

struct Row {
  std::string part, method;
  double noise = 0;
  SegmentationMetrics m;
  double seconds = 0;
  bool analytic_only = true;
};

Row evaluate(Context& ctx, const Dataset& d, const std::vector<Vec3>& pts, const std::string& method, double noise,
             const std::vector<int>& segment, const std::vector<Primitive>& prims, double seconds) {
  PointCloud out, gt;
  out.positions = pts;
  out.labels["segment"] = segment;
  std::vector<int> type(pts.size(), -1);
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (segment[i] >= 0) type[i] = int(prims[std::size_t(segment[i])].type);
  out.labels["primitive_type"] = type;
  gt.positions = d.points;
  gt.labels["patch"] = d.patch;
  gt.labels["surface_type"] = d.surface_type;
  std::map<int, Primitive> pred;
  for (std::size_t k = 0; k < prims.size(); ++k) pred[int(k)] = prims[k];
  SegmentationInput in;
  in.output = &out;
  in.gt = &gt;
  in.predicted_primitives = &pred;
  in.gt_primitives = d.gt_primitives.empty() ? nullptr : &d.gt_primitives;
  Row r;
  r.part = d.name;
  r.method = method;
  r.noise = noise;
  r.m = segmentation_metrics(ctx, in);
  r.seconds = seconds;
  r.analytic_only = d.analytic_only;
  return r;
}


// The GA's energy history and where its time went, on stderr.
void print_diagnostics(const std::string& part, const SegmentationDiagnostics& d) {
  std::fprintf(stderr, "%s: sigma/delta %.2f sigma_a %.1f deg; E", part.c_str(), d.noise / d.spacing, d.normal_noise);
  for (double e : d.best_energy) std::fprintf(stderr, " %.5f", e);
  std::fprintf(stderr, " -> %.5f; %d generations; %d crease splits; %d rim normals; %d coaxial snaps; %d corner points, %d chamfers; init %.2f s, GA %.2f s, total %.2f s\n",
               d.final_energy, d.generations, d.crease_splits, d.rim_normals, d.coaxial_snaps, d.corner_points, d.corner_chamfers, d.init_seconds, d.ga_seconds, d.total_seconds);
}

// One line of primitives.json per segment, in the format `primrecon segment` writes.
std::string primitives_json(const std::vector<Primitive>& prims) {
  std::string s = "{\"primitives\": [";
  char buf[512];
  for (std::size_t k = 0; k < prims.size(); ++k) {
    const Primitive& p = prims[k];
    std::snprintf(buf, sizeof buf,
                  "%s\n {\"id\": %zu, \"type\": \"%s\", \"origin\": [%.17g, %.17g, %.17g], \"axis\": [%.17g, %.17g, "
                  "%.17g], \"radius\": %.17g, \"angle\": %.17g}",
                  k ? "," : "", k, to_string(p.type), p.origin.x(), p.origin.y(), p.origin.z(), p.axis.x(), p.axis.y(),
                  p.axis.z(), p.radius, p.angle);
    s += buf;
  }
  return s + "\n]}\n";
}

void write_result(const std::string& dir, const std::string& method, const std::vector<Vec3>& pts,
                  const std::vector<int>& segment, const std::vector<Primitive>& prims) {
  PointCloud out;
  out.positions = pts;
  out.labels["segment"] = segment;
  std::vector<int> type(pts.size(), -1);
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (segment[i] >= 0) type[i] = int(prims[std::size_t(segment[i])].type);
  out.labels["primitive_type"] = type;
  io::write_point_cloud(dir + "/" + method + ".ply", out);
  io::write_text(dir + "/" + method + ".primitives.json", primitives_json(prims));
}

// Stage-1 cache file: magic, point count, a hash of the positions, normals, CSR graph.
std::uint64_t positions_hash(const std::vector<Vec3>& pts) {
  std::uint64_t h = 1469598103934665603ull;
  for (const Vec3& p : pts)
    for (int k = 0; k < 3; ++k) {
      std::uint64_t b;
      const double v = p[k];
      std::memcpy(&b, &v, sizeof b);
      h = (h ^ b) * 1099511628211ull;
    }
  return h;
}

bool load_stage1(const std::string& file, const std::vector<Vec3>& pts, std::vector<Vec3>& normals, PointGraph& graph) {
  std::ifstream in(file, std::ios::binary);
  std::uint64_t head[3];
  if (!in.read(reinterpret_cast<char*>(head), sizeof head)) return false;
  if (head[0] != 0x31534750ull || head[1] != pts.size() || head[2] != positions_hash(pts)) return false;
  normals.resize(pts.size());
  graph.offset.resize(pts.size() + 1);
  in.read(reinterpret_cast<char*>(normals.data()), std::streamsize(normals.size() * sizeof(Vec3)));
  in.read(reinterpret_cast<char*>(graph.offset.data()), std::streamsize(graph.offset.size() * sizeof(int)));
  if (!in) return false;
  graph.neighbor.resize(std::size_t(graph.offset.back()));
  in.read(reinterpret_cast<char*>(graph.neighbor.data()), std::streamsize(graph.neighbor.size() * sizeof(int)));
  return bool(in);
}

void save_stage1(const std::string& file, const std::vector<Vec3>& pts, const std::vector<Vec3>& normals,
                 const PointGraph& graph) {
  std::filesystem::create_directories(std::filesystem::path(file).parent_path());
  std::ofstream out(file, std::ios::binary);
  const std::uint64_t head[3] = {0x31534750ull, pts.size(), positions_hash(pts)};
  out.write(reinterpret_cast<const char*>(head), sizeof head);
  out.write(reinterpret_cast<const char*>(normals.data()), std::streamsize(normals.size() * sizeof(Vec3)));
  out.write(reinterpret_cast<const char*>(graph.offset.data()), std::streamsize(graph.offset.size() * sizeof(int)));
  out.write(reinterpret_cast<const char*>(graph.neighbor.data()), std::streamsize(graph.neighbor.size() * sizeof(int)));
}

std::string stage1_cache;  // --stage1-cache

DetectionParams ga_params = [] {  // --population, --generations, --offspring
  DetectionParams d;
  d.assign_leftovers = true;
  d.merge_equivalent = true;  // as `primrecon segment`
  d.band_rings = 4;
  d.coaxial_snap = 10;  // as `primrecon segment` (off in reconstruct)
  d.final_sweeps = 8;  // as `primrecon segment`
  d.profile_corners = 4;  // as `primrecon segment`
  d.corner_planes = true;
  d.corner_spheres = true;
  return d;
}();

int run_synth(Context& ctx, const std::vector<std::string>& folders, const std::string& out_dir,
              const std::vector<double>& noises, const std::vector<std::string>& methods, bool real_stage1,
              std::uint64_t seed) {
  std::filesystem::create_directories(out_dir);
  std::FILE* times = std::fopen((out_dir + "/times.tsv").c_str(), "a");
  if (!times) {
    std::fprintf(stderr, "cannot write %s/times.tsv\n", out_dir.c_str());
    return 3;
  }
  for (const std::string& gt : folders) {
    const std::string part = std::filesystem::path(gt).filename().string();
    for (double noise : noises) {
      char tag[32];
      std::snprintf(tag, sizeof tag, "%.1f", noise * 100);
      const std::string file = noise > 0 ? gt + "/noisy_" + tag + ".ply" : gt + "/points.ply";
      PointCloud raw;
      raw.positions = io::read_point_cloud(file).positions;  // a method under test must not see GT normals
      const double diag = bounding_box(raw.positions).diagonal();
      const std::string dir = out_dir + "/" + part + "/" + tag;
      std::filesystem::create_directories(dir);
      const auto t1 = std::chrono::steady_clock::now();
      // Stages 1 and 2 in the pipeline's frame (normalised, Morton order: pipeline/segment_points.hpp),
      // as `primrecon reconstruct` and `segment` run them; the cache holds stage 1 in that frame.
      const PipelineFrame frame = pipeline_frame(ctx, raw);
      std::vector<Vec3> normals;
      PointGraph graph;
      const std::string cached =
          stage1_cache.empty() ? "" : stage1_cache + "/" + part + "/" + tag + (real_stage1 ? ".real" : ".standin") + ".frame.bin";
      const bool hit = !cached.empty() && load_stage1(cached, frame.cloud.positions, normals, graph);
      if (hit) {
      } else if (real_stage1) {
        const ConnectivityResult s1 = build_connectivity(ctx, frame.cloud, {});
        normals = s1.normals;
        graph = graph_from_mesh(s1.graph);
      } else {
        normals = pca_normals_standin(ctx, frame.cloud.positions, 16);
        graph = knn_graph(ctx, frame.cloud.positions, 8);
      }
      if (!hit && !cached.empty()) save_stage1(cached, frame.cloud.positions, normals, graph);
      const double stage1_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
      const std::vector<Vec3>& pts = raw.positions;
      const double spacing = average_spacing(ctx, pts);
      // The baselines see stage 1's normals in the input's order.
      std::vector<Vec3> input_normals(pts.size());
      for (std::size_t k = 0; k < pts.size(); ++k) input_normals[std::size_t(frame.order[k])] = normals[k];
      const bench::BaselineSettings bs = baseline_settings(noise, diag, spacing, pts.size(), seed);
      for (const std::string& method : methods) {
        std::vector<int> segment;
        std::vector<Primitive> prims;
        double sec = 0;
        if (method == "ga") {
          SegmentedPoints s = segment_framed(ctx, frame, normals, graph, ga_params);
          sec = s.seconds_t2;
          print_diagnostics(part, s.diagnostics);
          segment = std::move(s.segment);
          prims = std::move(s.primitives);
        } else if (method == "ransac" || method == "rg") {
          bench::BaselineResult b = method == "ransac" ? bench::cgal_efficient_ransac(pts, input_normals, bs)
                                                       : bench::cgal_region_growing_planes(pts, input_normals, bs);
          sec = b.seconds;
          segment = std::move(b.segment);
          prims = std::move(b.primitives);
        } else {
          std::fprintf(stderr, "unknown method %s\n", method.c_str());
          return 2;
        }
        write_result(dir, method, pts, segment, prims);
        std::fprintf(times, "%s\t%s\t%s\t%zu\t%.3f\t%.3f\t%zu\n", part.c_str(), tag, method.c_str(), pts.size(), sec,
                     stage1_seconds, prims.size());
        std::fflush(times);
        std::printf("%s %s%% %s: %zu segments, %.2f s (stage 1 %.2f s)\n", part.c_str(), tag, method.c_str(), prims.size(),
                    sec, stage1_seconds);
        std::fflush(stdout);
      }
    }
  }
  std::fclose(times);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  int count = 50000, threads = 0;
  std::uint64_t seed = 1;
  std::vector<double> noises{0.0, 0.005, 0.01};
  std::string brep = "/work/shared/data/brep/tessellated";
  std::vector<std::string> parts, methods{"ga", "ransac", "rg"}, synth;
  std::string out_dir = "bench_segmentation_out";
  bool real_stage1 = true;
  for (int a = 1; a + 1 < argc; a += 2) {
    const std::string k = argv[a], v = argv[a + 1];
    if (k == "--points") count = std::stoi(v);
    else if (k == "--threads") threads = std::stoi(v);
    else if (k == "--seed") seed = std::stoull(v);
    else if (k == "--brep") brep = v;
    else if (k == "--parts") parts = split(v, ',');
    else if (k == "--methods") methods = split(v, ',');
    else if (k == "--synth") synth = split(v, ',');
    else if (k == "--population") ga_params.population = std::stoi(v);
    else if (k == "--generations") ga_params.generations = std::stoi(v);
    else if (k == "--offspring") ga_params.offspring = std::stoi(v);
    else if (k == "--merge-equivalent") ga_params.merge_equivalent = v != "0";
    else if (k == "--split-offset") ga_params.split_offset = std::stod(v);
    else if (k == "--ring-band") ga_params.ring_band = std::stod(v);
    else if (k == "--merge-separated") ga_params.merge_separated = v != "0";
    else if (k == "--ga-json") params_from_json(nlohmann::json::parse(v), ga_params, "--ga-json");
    else if (k == "--out") out_dir = v;
    else if (k == "--stage1") real_stage1 = v != "standin";
    else if (k == "--stage1-cache") stage1_cache = v;
    else if (k == "--noise") {
      noises.clear();
      for (const std::string& t : split(v, ',')) noises.push_back(std::stod(t));
    } else {
      std::fprintf(stderr, "unknown option %s\n", k.c_str());
      return 2;
    }
  }
  Context ctx;
  ctx.seed = seed;
  ctx.set_threads(threads);
  if (!synth.empty()) return run_synth(ctx, synth, out_dir, noises, methods, real_stage1, seed);

  std::vector<Dataset> data;
  for (const auto& c : testparts::all_parts(count, seed)) data.push_back(from_part(c));
  if (!brep.empty())
    for (const char* stem : {"Pump_Nut", "screw"})
      if (std::ifstream(brep + "/" + stem + ".off")) data.push_back(from_tessellation(brep, stem, count, seed));
  if (!parts.empty())
    std::erase_if(data, [&](const Dataset& d) { return std::find(parts.begin(), parts.end(), d.name) == parts.end(); });

  std::vector<Row> rows;
  std::printf("| part | noise | method | mIoU | type acc | P-cov | residual/diag | segments | unassigned | s |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  for (const Dataset& d : data) {
    const double diag = bounding_box(d.points).diagonal();
    for (double noise : noises) {
      testparts::LabeledCloud noisy;
      noisy.points = d.points;
      if (noise > 0) testparts::add_noise(noisy, noise, seed + 17);
      const std::vector<Vec3>& pts = noisy.points;
      // Stage-1 stand-in: PCA normals oriented by the exact ones (stage 1 orients them).
      std::vector<Vec3> normals = pca_normals_standin(ctx, pts, 16);
      for (std::size_t i = 0; i < pts.size(); ++i)
        if (normals[i].dot(d.normals[i]) < 0) normals[i] = -normals[i];
      const double spacing = average_spacing(ctx, pts);
      const bench::BaselineSettings bs = baseline_settings(noise, diag, spacing, pts.size(), seed);
      for (const std::string& method : methods) {
        Row r;
        if (method == "ga") {
          const auto t0 = std::chrono::steady_clock::now();
          const PointGraph graph = knn_graph(ctx, pts, 8);
          PointCloud input;
          input.positions = pts;
          const SegmentedPoints s = segment_on_graph(ctx, input, normals, graph, ga_params);  // the pipeline's frame
          const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          print_diagnostics(d.name, s.diagnostics);
          r = evaluate(ctx, d, pts, "GA (ours)", noise, s.segment, s.primitives, sec);
        } else if (method == "ransac") {
          const bench::BaselineResult b = bench::cgal_efficient_ransac(pts, normals, bs);
          r = evaluate(ctx, d, pts, "CGAL Efficient RANSAC", noise, b.segment, b.primitives, b.seconds);
        } else if (method == "rg") {
          const bench::BaselineResult b = bench::cgal_region_growing_planes(pts, normals, bs);
          r = evaluate(ctx, d, pts, "CGAL region growing (planes)", noise, b.segment, b.primitives, b.seconds);
        } else {
          std::fprintf(stderr, "unknown method %s\n", method.c_str());
          return 2;
        }
        std::printf("| %s | %.1f%% | %s | %.3f | %.3f | %.3f | %.4f | %zu (gt %zu) | %.3f | %.2f |\n", r.part.c_str(),
                    noise * 100, r.method.c_str(), r.m.miou, r.m.type_accuracy_analytic, r.m.coverage,
                    r.m.residual / diag, r.m.predicted_segments, r.m.gt_segments,
                    double(r.m.unassigned) / double(std::max<std::size_t>(1, r.m.points)), r.seconds);
        std::fflush(stdout);
        rows.push_back(r);
      }
    }
  }
  // Averages over the parts made only of the four types, per noise level and method.
  std::printf("\nAverages over the parts made only of planes, spheres, cylinders and cones:\n");
  std::printf("| noise | method | mIoU | type acc | P-cov | s/50k points |\n|---|---|---|---|---|---|\n");
  for (double noise : noises) {
    std::map<std::string, std::array<double, 5>> acc;
    for (const Row& r : rows)
      if (r.analytic_only && r.noise == noise) {
        auto& a = acc[r.method];
        a[0] += r.m.miou, a[1] += r.m.type_accuracy_analytic, a[2] += r.m.coverage;
        a[3] += r.seconds * 50000.0 / double(r.m.points), a[4] += 1;
      }
    for (const auto& [m, a] : acc)
      std::printf("| %.1f%% | %s | %.3f | %.3f | %.3f | %.2f |\n", noise * 100, m.c_str(), a[0] / a[4], a[1] / a[4],
                  a[2] / a[4], a[3] / a[4]);
  }
  return 0;
}
