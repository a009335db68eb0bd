// SPDX-License-Identifier: GPL-3.0-or-later
// The primrecon binary: info/convert/normalize on real parts, the malformed-input corpus
// (tests/data/bad) with exit codes and messages, and no output left behind on failure.
#include "core/types.hpp"
#include "io/io.hpp"
#include "test_segmentation_parts.hpp"
#include "test_segmentation_util.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <sys/wait.h>
#include <unistd.h>

using namespace primrecon;
namespace fs = std::filesystem;

namespace {

const std::string bad_dir = PRIMRECON_TEST_DATA "/bad/";
const std::string repo_data = PRIMRECON_TEST_DATA "/../../data/";

struct RunResult {
  int code = -1;
  std::string out, err;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("primrecon_test_cli_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Runs `primrecon <args>` with stdout and stderr captured in files.
  RunResult run(const std::string& args) const {
    const fs::path out = dir_ / "stdout.txt", err = dir_ / "stderr.txt";
    const std::string cmd = std::string("'") + PRIMRECON_BINARY + "' " + args + " >'" + out.string() + "' 2>'" +
                            err.string() + "' </dev/null";
    const int status = std::system(cmd.c_str());
    RunResult r;
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = slurp(out);
    r.err = slurp(err);
    fs::remove(out);
    fs::remove(err);
    return r;
  }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }
  std::size_t entries() const { return std::size_t(std::distance(fs::directory_iterator(dir_), fs::directory_iterator())); }

  fs::path dir_;
};

// The OFF header's counts, read independently of primrecon.
std::pair<std::size_t, std::size_t> off_counts(const std::string& path) {
  std::ifstream in(path);
  std::string magic;
  std::size_t v = 0, f = 0;
  in >> magic >> v >> f;
  return {v, f};
}

}  // namespace

TEST_F(CliTest, InfoCountsOnBundledParts) {
  const std::map<std::string, std::pair<std::size_t, std::size_t>> expected = {
      {"meshes/fandisk.off", {6475, 12946}},
      {"meshes/anchor_dense.off", {3793, 7598}},
      {"brep/tessellated/Pump_Nut.off", off_counts(repo_data + "brep/tessellated/Pump_Nut.off")},
      {"brep/tessellated/screw.off", off_counts(repo_data + "brep/tessellated/screw.off")}};
  for (const auto& [name, counts] : expected) {
    ASSERT_GT(counts.first, 100u) << name;
    const RunResult r = run("info --json '" + repo_data + name + "'");
    ASSERT_EQ(r.code, 0) << name << ": " << r.err;
    const nlohmann::json j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["points"].get<std::size_t>(), counts.first) << name;
    EXPECT_EQ(j["faces"].get<std::size_t>(), counts.second) << name;
    EXPECT_EQ(j["spacing_k"].get<int>(), 6);
    EXPECT_GT(j["spacing"].get<double>(), 0.0);
    EXPECT_LT(j["spacing"].get<double>(), 0.05 * j["diagonal"].get<double>());
    // The parts are closed: no boundary, one piece.
    EXPECT_EQ(j["mesh"]["boundary_edges"].get<int>(), 0) << name;
    EXPECT_EQ(j["mesh"]["components"].get<int>(), 1) << name;
  }
  const RunResult text = run("info '" + repo_data + "meshes/fandisk.off'");
  ASSERT_EQ(text.code, 0);
  EXPECT_NE(text.out.find("points:             6475"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("spacing (k=6)"), std::string::npos);
  EXPECT_NE(text.out.find("closed manifold:    yes"), std::string::npos);
}

TEST_F(CliTest, InfoReportsDuplicatesAndDroppedPoints) {
  std::ofstream(file("p.xyz")) << "0 0 0\n1 0 0\n0 0 0\nnan 0 0\n1 0 0\n0 1 0\n";
  EXPECT_EQ(run("info '" + file("p.xyz") + "'").code, 3);
  const RunResult r = run("info --json --drop-invalid '" + file("p.xyz") + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["points"].get<int>(), 5);
  EXPECT_EQ(j["duplicate_points"].get<int>(), 2);
  EXPECT_EQ(j["invalid_points_dropped"].get<int>(), 1);
  EXPECT_FALSE(j.contains("mesh"));
}

// Every file in tests/data/bad must be listed here with its exit code and message fragment.
TEST_F(CliTest, BadInputCorpus) {
  const std::map<std::string, std::pair<int, std::string>> cases = {
      {"directory.ply", {3, "is a directory"}},
      {"empty.off", {3, "the file is empty"}},
      {"empty.ply", {3, "the file is empty"}},
      {"empty.stl", {3, "the file is empty"}},
      {"empty.xyz", {3, "the file is empty"}},
      {"not_ply_magic.ply", {3, "line 1: not a PLY file"}},
      {"obj_face_index_out_of_range.obj", {3, "line 4: vertex index 4 is out of range"}},
      {"obj_face_index_zero.obj", {3, "line 4: vertex index 0 is out of range"}},
      {"obj_inf.obj", {3, "line 2: NaN or infinite"}},
      {"obj_negative_index_out_of_range.obj", {3, "line 4: vertex index -4 is out of range"}},
      {"obj_non_numeric.obj", {3, "line 2: 'zero' is not a number"}},
      {"obj_zero_points.obj", {3, "the file holds no points"}},
      {"off_bad_counts.off", {3, "line 2: expected the counts line"}},
      {"off_count_huge.off", {3, "line 2: the header declares 100000000000 vertices"}},
      {"off_count_too_small.off", {3, "line 7: more data than the header declares"}},
      {"off_face_index_out_of_range.off", {3, "line 6: face 0 uses vertex 7, out of range"}},
      {"off_faces_truncated.off", {3, "line 6: the file ends after 1 of 2 faces"}},
      {"off_nan.off", {3, "line 5: vertex 2 has a NaN"}},
      {"off_non_numeric.off", {3, "line 5: 'one' is not a number"}},
      {"off_truncated.off", {3, "line 2: the header declares 10 vertices"}},
      {"off_zero_points.off", {3, "the file holds no points"}},
      {"ply_count_huge.ply", {3, "line 3: element 'vertex' has 1000000000000 entries"}},
      {"ply_count_large_lie.ply", {3, "byte offset 124: the header declares 2000000000 'vertex' entries"}},
      {"ply_count_too_small_ascii.ply", {3, "line 10: more data than the header declares"}},
      {"ply_count_too_small_binary.ply", {3, "byte offset 145: 18 bytes of data after the last element"}},
      {"ply_face_index_out_of_range.ply", {3, "line 13: face 0 uses vertex 3, out of range"}},
      {"ply_face_list_lie.ply", {3, "byte offset 220: bad list length 4000000000"}},
      {"ply_faces_truncated.ply", {3, "byte offset 230: the file ends inside the face element"}},
      {"ply_inf_binary.ply", {3, "byte offset 127: vertex 1 has a NaN or infinite coordinate"}},
      {"ply_nan.ply", {3, "line 9: vertex 1 has a NaN or infinite coordinate"}},
      {"ply_negative_face_index.ply", {3, "byte offset 214: face 0 uses vertex -1"}},
      {"ply_no_end_header.ply", {3, "line 4: the header has no 'end_header'"}},
      {"ply_no_xyz.ply", {3, "line 3: the vertex element lacks"}},
      {"ply_non_numeric.ply", {3, "line 9: 'zero' is not a number"}},
      {"ply_truncated_ascii.ply", {3, "line 8: the header declares 4 'vertex' entries"}},
      {"ply_truncated_binary.ply", {3, "byte offset 115: the header declares 4 'vertex' entries"}},
      {"ply_unknown_keyword.ply", {3, "line 4: unknown header keyword 'properti'"}},
      {"ply_unknown_type.ply", {3, "line 4: unknown property type 'float128'"}},
      {"ply_zero_points.ply", {3, "the file holds no points"}},
      {"stl_ascii_non_numeric.stl", {3, "line 5: 'O' is not a number"}},
      {"stl_ascii_truncated.stl", {3, "line 6: the file ends inside a facet"}},
      {"stl_binary_count_lie.stl", {3, "byte offset 80: the binary STL header declares 1000000 triangles"}},
      {"stl_binary_truncated.stl", {3, "byte offset 80: the binary STL header declares 3 triangles"}},
      {"stl_nan_binary.stl", {3, "byte offset 108: triangle 0 has a NaN"}},
      {"stl_too_short.stl", {3, "too short for an STL file"}},
      {"stl_zero_triangles.stl", {3, "the file holds no points"}},
      {"unknown_extension.abc", {2, "unknown file extension '.abc'"}},
      {"xyz_five_columns.xyz", {3, "line 1: 5 columns"}},
      {"xyz_inf.xyz", {3, "line 2: NaN or infinite"}},
      {"xyz_nan.xyz", {3, "line 4: NaN or infinite"}},
      {"xyz_non_numeric.xyz", {3, "line 3: 'x' is not a number"}},
      {"xyz_wrong_columns.xyz", {3, "line 2: 2 columns"}},
      {"xyz_zero_points.xyz", {3, "the file holds no points"}},
  };
  std::size_t seen = 0;
  for (const auto& entry : fs::directory_iterator(bad_dir)) {
    const std::string name = entry.path().filename().string();
    const auto it = cases.find(name);
    ASSERT_NE(it, cases.end()) << "tests/data/bad/" << name << " has no expectation in test_cli.cpp";
    ++seen;
    const std::string path = entry.path().string();
    const RunResult r = run("info '" + path + "'");
    EXPECT_EQ(r.code, it->second.first) << name << ": " << r.err;
    EXPECT_NE(r.err.find("error: " + path + ": " + it->second.second), std::string::npos) << name << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << name;
    // convert fails the same way and leaves nothing behind.
    const RunResult c = run("convert '" + path + "' '" + file("out.ply") + "'");
    EXPECT_EQ(c.code, it->second.first) << name;
    EXPECT_EQ(entries(), 0u) << name;
  }
  EXPECT_EQ(seen, cases.size());
  const RunResult missing = run("info '" + bad_dir + "does_not_exist.ply'");
  EXPECT_EQ(missing.code, 3);
  EXPECT_NE(missing.err.find("does_not_exist.ply: cannot open: No such file or directory"), std::string::npos);
}

TEST_F(CliTest, ConvertRoundTripsThroughEveryFormat) {
  const std::string src = repo_data + "meshes/anchor_dense.off";
  const TriangleMesh ref = io::read_mesh(src);
  for (const char* name : {"a.ply", "a.obj", "a.off"}) {
    ASSERT_EQ(run("convert '" + src + "' '" + file(name) + "'").code, 0) << name;
    const TriangleMesh m = io::read_mesh(file(name));
    EXPECT_EQ(m.vertices, ref.vertices) << name;
    EXPECT_EQ(m.faces, ref.faces) << name;
  }
  ASSERT_EQ(run("convert --ascii '" + file("a.obj") + "' '" + file("b.ply") + "'").code, 0);
  EXPECT_EQ(slurp(file("b.ply")).substr(0, 21), "ply\nformat ascii 1.0\n");
  EXPECT_EQ(io::read_mesh(file("b.ply")).vertices, ref.vertices);
  ASSERT_EQ(run("convert '" + file("b.ply") + "' '" + file("p.xyz") + "'").code, 0);
  EXPECT_EQ(io::read_mesh(file("p.xyz")).vertices, ref.vertices);
}

TEST_F(CliTest, ConvertUsageErrorsLeaveNoFile) {
  const std::string src = repo_data + "meshes/fandisk.off";
  const std::size_t before = entries();
  EXPECT_EQ(run("convert '" + src + "' '" + file("no/such/dir.ply") + "'").code, 2);
  EXPECT_EQ(run("convert '" + src + "' '" + file("x.stl") + "'").code, 2);
  EXPECT_EQ(run("convert '" + src + "' '" + file("x.vtk") + "'").code, 2);
  EXPECT_EQ(run("convert '" + src + "'").code, 2);
  EXPECT_EQ(run("convert --bogus '" + src + "' '" + file("y.ply") + "'").code, 2);
  EXPECT_EQ(entries(), before);
}

TEST_F(CliTest, NormalizeWritesTheTransform) {
  const std::string src = repo_data + "brep/tessellated/screw.off";
  ASSERT_EQ(run("normalize '" + src + "' '" + file("n.ply") + "'").code, 0);
  const TriangleMesh in = io::read_mesh(src), m = io::read_mesh(file("n.ply"));
  const Box3 box = bounding_box(m.vertices);
  EXPECT_NEAR(box.longest_side(), 1.0, 1e-12);
  EXPECT_LT(box.center().norm(), 1e-12);
  const nlohmann::json t = nlohmann::json::parse(slurp(file("n.ply.json")));
  const Vec3 c(t["center"][0].get<double>(), t["center"][1].get<double>(), t["center"][2].get<double>());
  const double s = t["scale"].get<double>();
  ASSERT_EQ(m.vertices.size(), in.vertices.size());
  for (std::size_t i = 0; i < in.vertices.size(); i += 37) EXPECT_LT((m.vertices[i] / s + c - in.vertices[i]).norm(), 1e-9);
  EXPECT_EQ(m.faces, in.faces);
  // Degenerate input (all points equal) is bad input, and nothing is written.
  std::ofstream(file("same.xyz")) << "1 1 1\n1 1 1\n";
  EXPECT_EQ(run("normalize '" + file("same.xyz") + "' '" + file("s.ply") + "'").code, 3);
  EXPECT_FALSE(fs::exists(file("s.ply")));
  EXPECT_FALSE(fs::exists(file("s.ply.json")));
}

TEST_F(CliTest, HelpShowsEverySubcommand) {
  for (const char* cmd : {"info", "convert", "normalize"}) {
    const RunResult r = run(std::string(cmd) + " --help");
    EXPECT_EQ(r.code, 0) << cmd;
    EXPECT_NE(r.out.find("Usage:"), std::string::npos) << cmd;
  }
  EXPECT_EQ(run("").code, 2);
  EXPECT_EQ(run("frobnicate").code, 2);
}

// Raw points (no faces, no normals) go through the real stage 1 before the GA; a mesh's faces are
// still the point graph as they are.
TEST_F(CliTest, SegmentRunsStageOneOnRawPoints) {
  testparts::LabeledCloud part = testparts::box_part(4000, 3);
  testparts::add_noise(part, 0.002, 4);
  {
    std::ofstream xyz(file("box.xyz"));
    xyz.precision(17);
    for (const Vec3& p : part.points) xyz << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
  }
  const RunResult r = run("--threads 2 segment '" + file("box.xyz") + "' -o '" + file("seg.ply") + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("stage 1:"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("stand-in"), std::string::npos) << r.err;
  const PointCloud out = io::read_point_cloud(file("seg.ply"));
  ASSERT_EQ(out.size(), part.points.size());
  ASSERT_TRUE(out.labels.count("segment"));
  const nlohmann::json prims = nlohmann::json::parse(slurp(file("primitives.json")));
  std::vector<int> seg_type;
  for (const auto& p : prims["primitives"]) seg_type.push_back(p["type"] == "plane" ? 0 : 1);
  std::vector<PrimitiveType> gt_type(6, PrimitiveType::plane);
  const testparts::Scores s = testparts::score(part.patch, gt_type, out.labels.at("segment"), seg_type);
  EXPECT_GE(s.miou, 0.9);
  EXPECT_EQ(s.segments, 6);
  EXPECT_GE(s.type_accuracy, 0.95);
  // The quick stand-in is still there on request.
  const RunResult q = run("segment --knn-standin '" + file("box.xyz") + "' -o '" + file("q.ply") + "'");
  EXPECT_EQ(q.code, 0) << q.err;
  EXPECT_EQ(q.err.find("stage 1:"), std::string::npos) << q.err;
}

namespace {

// Half-extents of testparts::box_part (centred at the origin).
const Vec3 kBoxHalf(0.5, 0.35, 0.25);

// Offsets of p from the box's three face pairs, smallest first.
std::array<double, 3> box_offsets(const Vec3& p) {
  std::array<double, 3> d{};
  for (int k = 0; k < 3; ++k) d[k] = std::abs(std::abs(p[k]) - kBoxHalf[k]);
  std::sort(d.begin(), d.end());
  return d;
}

void write_xyz(const std::string& path, const std::vector<Vec3>& pts) {
  std::ofstream xyz(path);
  xyz.precision(17);
  for (const Vec3& p : pts) xyz << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
}

}  // namespace

// Raw points: `features` and `denoise` run stages 1 and 2 themselves (as `segment` and
// `reconstruct` do); feature points lie on the box's edges, denoised points nearer its faces.
TEST_F(CliTest, FeaturesAndDenoiseRunTheEarlierStagesOnRawPoints) {
  testparts::LabeledCloud part = testparts::box_part(2500, 3);
  testparts::add_noise(part, 0.004, 4);
  write_xyz(file("box.xyz"), part.points);

  const RunResult f = run("--threads 2 features '" + file("box.xyz") + "' -o '" + file("f.ply") + "'");
  ASSERT_EQ(f.code, 0) << f.err;
  EXPECT_NE(f.err.find("running stages 1"), std::string::npos) << f.err;
  const PointCloud fo = io::read_point_cloud(file("f.ply"));
  ASSERT_TRUE(fo.labels.count("is_feature") && fo.labels.count("segment"));
  std::size_t features = 0, on_edge = 0;
  for (std::size_t i = 0; i < fo.size(); ++i)
    if (fo.labels.at("is_feature")[i]) {
      ++features;
      const auto d = box_offsets(fo.positions[i]);
      on_edge += std::hypot(d[0], d[1]) < 0.01;
    }
  EXPECT_GT(features, 200u);  // 12 edges, 4.4 units long, at ~0.5 δ
  EXPECT_GT(double(on_edge), 0.9 * double(features));
  EXPECT_GE(io::read_curves(file("f_curves.ply")).edges.size(), features / 2);

  const RunResult d = run("--threads 2 denoise '" + file("box.xyz") + "' -o '" + file("d.ply") + "'");
  ASSERT_EQ(d.code, 0) << d.err;
  EXPECT_NE(d.err.find("running stages 1"), std::string::npos) << d.err;
  // Stage 1 ran here, so the pipeline's checks against its base surface run too (as in reconstruct).
  EXPECT_NE(d.err.find("base surface: "), std::string::npos) << d.err;
  EXPECT_TRUE(fs::exists(file("d_curves.ply")));
  const PointCloud dout = io::read_point_cloud(file("d.ply"));
  ASSERT_TRUE(dout.has_normals() && dout.labels.count("is_feature"));
  double before = 0, after = 0;
  std::size_t kept = 0;
  for (const Vec3& p : part.points) before += box_offsets(p)[0];
  for (std::size_t i = 0; i < dout.size(); ++i)
    if (!dout.labels.at("is_feature")[i]) after += box_offsets(dout.positions[i])[0], ++kept;
  ASSERT_GT(kept, part.points.size() * 9 / 10);
  EXPECT_LT(after / double(kept), 0.5 * before / double(part.points.size()));
}

// Segmented input (stage 2's PLY + primitives.json) is used as it is: no earlier stage runs.
TEST_F(CliTest, FeaturesKeepAcceptingSegmentedInput) {
  testparts::LabeledCloud part = testparts::box_part(3000, 5);
  testparts::add_noise(part, 0.002, 6);
  PointCloud c;
  c.positions = part.points;
  c.labels["segment"] = part.patch;
  io::write_point_cloud(file("seg.ply"), c);
  nlohmann::json list = nlohmann::json::array();
  for (std::size_t k = 0; k < part.primitives.size(); ++k) {
    const Primitive& p = part.primitives[k];
    list.push_back({{"id", int(k)}, {"type", to_string(p.type)}, {"origin", {p.origin.x(), p.origin.y(), p.origin.z()}},
                    {"axis", {p.axis.x(), p.axis.y(), p.axis.z()}}, {"radius", p.radius}, {"angle", p.angle}});
  }
  std::ofstream(file("primitives.json")) << nlohmann::json{{"primitives", list}}.dump();
  const RunResult r = run("features '" + file("seg.ply") + "' --primitives '" + file("primitives.json") + "' -o '" +
                          file("f.ply") + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err.find("running stages 1"), std::string::npos) << r.err;
  const PointCloud fo = io::read_point_cloud(file("f.ply"));
  EXPECT_GT(fo.size(), c.size() + 100);
  const RunResult d = run("denoise '" + file("seg.ply") + "' --primitives '" + file("primitives.json") + "' -o '" +
                          file("d.ply") + "'");
  ASSERT_EQ(d.code, 0) << d.err;
  EXPECT_EQ(d.err.find("running stages 1"), std::string::npos) << d.err;
  EXPECT_EQ(d.err.find("base surface: "), std::string::npos) << d.err;  // no stage 1, no base surface
}

// Bad input: exit 3 (bad data) or 2 (bad arguments) with a message, and no output file at all.
TEST_F(CliTest, FeaturesAndDenoiseRejectBadInputWithoutOutput) {
  std::vector<Vec3> five(5, Vec3(0.1, 0.2, 0.3));
  for (int i = 0; i < 5; ++i) five[std::size_t(i)].x() += 0.1 * i;
  write_xyz(file("five.xyz"), five);
  testparts::LabeledCloud part = testparts::box_part(500, 7);
  part.points[17].y() = std::nan("");
  {
    std::ofstream xyz(file("nan.xyz"));
    for (const Vec3& p : part.points) xyz << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
  }
  std::ofstream(file("empty.ply"));
  const std::size_t inputs = entries();
  for (const std::string cmd : {"features", "denoise"}) {
    for (const std::string in : {cmd == "features" ? "five.xyz" : "empty.ply", "nan.xyz"}) {
      const RunResult r = run(cmd + " '" + file(in) + "' -o '" + file("out.ply") + "'");
      EXPECT_EQ(r.code, 3) << cmd << " " << in << ": " << r.err;
      EXPECT_NE(r.err.find(in), std::string::npos) << cmd << " " << in << ": " << r.err;
      EXPECT_EQ(entries(), inputs) << cmd << " " << in << " left output behind";
    }
    // --primitives without segment ids: the segmented path, with what to give instead.
    std::ofstream(file("p.json")) << R"({"primitives": []})";
    const RunResult p = run(cmd + " '" + file("five.xyz") + "' --primitives '" + file("p.json") + "' -o '" +
                            file("out.ply") + "'");
    EXPECT_EQ(p.code, 3) << p.err;
    EXPECT_NE(p.err.find("segment"), std::string::npos) << p.err;
    fs::remove(file("p.json"));
    if (cmd == "denoise") {
      const RunResult w = run(cmd + " '" + file("five.xyz") + "' -o '" + file("missing/out.ply") + "'");
      EXPECT_EQ(w.code, 2) << w.err;
      EXPECT_EQ(entries(), inputs);
    }
    // A boolean parameter takes a boolean word, not any string that starts like a number.
    const RunResult b = run(cmd + " '" + file("nan.xyz") + "' --normals-visibility 2x -o '" + file("out.ply") + "'");
    EXPECT_EQ(b.code, 2) << b.err;
    EXPECT_NE(b.err.find("'2x' is not a boolean"), std::string::npos) << b.err;
    EXPECT_EQ(entries(), inputs);
  }
}

// The library prints nothing by itself: Open3D's PoissonRecon writes its warnings straight to
// the console unless the wrapper captures them, and --quiet leaves nothing else to print.
TEST_F(CliTest, QuietPoissonPrintsNothing) {
  const auto r = run("--quiet poisson '" + repo_data + "examples/fandisk_noisy.ply' -o '" + file("mesh.ply") +
                     "' --depth 6");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out, "");
  EXPECT_EQ(r.err, "");
  EXPECT_TRUE(fs::exists(file("mesh.ply")));
}
