// SPDX-License-Identifier: GPL-3.0-or-later
// `primrecon eval` end to end: a ground-truth folder written in code, JSON values, exit codes.
#include "eval/sampling.hpp"
#include "io/io.hpp"

#include "eval_test_meshes.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <sys/wait.h>
#include <unistd.h>

namespace primrecon {
namespace {

namespace fs = std::filesystem;

struct CliRun {
  int code = -1;
  std::string out, err;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class EvalCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("primrecon_test_eval_cli_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "gt");
    // GT: the unit cube, its six sides as patches, 3000 surface samples.
    TriangleMesh cube = test::unit_cube();
    std::vector<int> patch;
    for (std::size_t f = 0; f < cube.faces.size(); ++f) patch.push_back(int(f / 2));
    cube.face_labels["patch"] = patch;
    io::write_mesh(gt("mesh.ply"), cube);
    Context ctx;
    const SurfaceSamples s = sample_surface(ctx, cube, 3000, 7);
    points_.positions = s.positions;
    points_.normals = s.normals;
    std::vector<int> p, t;
    for (int f : s.faces) {
      p.push_back(f / 2);
      t.push_back(0);
    }
    points_.labels["patch"] = p;
    points_.labels["surface_type"] = t;
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string gt(const std::string& name) const { return (dir_ / "gt" / name).string(); }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }

  CliRun run(const std::string& args) const {
    const fs::path out = dir_ / "stdout.txt", err = dir_ / "stderr.txt";
    const std::string cmd = std::string("'") + PRIMRECON_BINARY + "' --quiet eval " + args + " >'" + out.string() +
                            "' 2>'" + err.string() + "' </dev/null";
    const int status = std::system(cmd.c_str());
    CliRun r;
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = slurp(out);
    r.err = slurp(err);
    return r;
  }

  fs::path dir_;
  PointCloud points_;
};

TEST_F(EvalCli, MeshAgainstItselfAndShifted) {
  const CliRun r = run(gt("mesh.ply") + " --gt " + (dir_ / "gt").string() + " --json --samples 3000 --edge-samples 500");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["kind"], "mesh");
  EXPECT_LT(j["mesh"]["cd_l1"].get<double>(), 1e-12);
  EXPECT_EQ(j["mesh"]["f1"]["f1"].get<double>(), 1.0);
  EXPECT_EQ(j["mesh"]["ef1"]["f1"].get<double>(), 1.0);
  EXPECT_TRUE(j["validity"]["valid"].get<bool>());
  EXPECT_EQ(j["mesh"]["samples"].get<int>(), 3000);

  // A cube shifted by 0.01 along z: its top and bottom are 0.01 off, its sides on the GT's sides.
  TriangleMesh moved = test::unit_cube();
  for (Vec3& v : moved.vertices) v.z() += 0.01;
  io::write_mesh(file("moved.off"), moved);
  const CliRun m = run(file("moved.off") + " --gt " + (dir_ / "gt").string() + " --json --samples 3000");
  ASSERT_EQ(m.code, 0) << m.err;
  const auto k = nlohmann::json::parse(m.out);
  EXPECT_GT(k["mesh"]["cd_l1"].get<double>(), 0.0005);
  EXPECT_NEAR(k["mesh"]["hausdorff"].get<double>(), 0.01, 1e-9);
  EXPECT_LT(k["mesh"]["f1"]["f1"].get<double>(), 1.0);

  // The table names the metrics.
  const CliRun t = run(file("moved.off") + " --gt " + (dir_ / "gt").string() + " --samples 1000");
  ASSERT_EQ(t.code, 0);
  EXPECT_NE(t.out.find("CD_L1"), std::string::npos);
  EXPECT_NE(t.out.find("self_intersecting_pairs"), std::string::npos);
}

TEST_F(EvalCli, SegmentedPointCloud) {
  PointCloud out = points_;
  out.labels.clear();
  std::vector<int> seg;
  for (int p : points_.labels["patch"]) seg.push_back(p + 10);
  out.labels["segment"] = seg;
  io::write_point_cloud(file("seg.ply"), out);
  // No points.ply in the GT folder yet: an input error naming it.
  const CliRun missing = run(file("seg.ply") + " --gt " + (dir_ / "gt").string() + " --samples 1000");
  EXPECT_EQ(missing.code, 3);
  EXPECT_NE(missing.err.find("points.ply"), std::string::npos) << missing.err;

  io::write_point_cloud(gt("points.ply"), points_);
  const CliRun r = run(file("seg.ply") + " --gt " + (dir_ / "gt").string() + " --json --samples 1000");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["kind"], "points");
  EXPECT_LT(j["points"]["ocd"].get<double>(), 1e-12);
  EXPECT_EQ(j["points"]["precision"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j["segmentation"]["miou"].get<double>(), 1.0);
  EXPECT_EQ(j["segmentation"]["gt_segments"].get<int>(), 6);
}

TEST_F(EvalCli, UsageAndInputErrors) {
  EXPECT_EQ(run(gt("mesh.ply") + " --gt " + file("nope")).code, 2);
  EXPECT_EQ(run(gt("mesh.ply")).code, 2);  // --gt is required
  EXPECT_EQ(run(gt("mesh.ply") + " --gt " + (dir_ / "gt").string() + " --samples 0").code, 2);
  std::ofstream(file("bad.ply")) << "not a ply\n";
  EXPECT_EQ(run(file("bad.ply") + " --gt " + (dir_ / "gt").string()).code, 3);
  fs::remove(gt("mesh.ply"));
  const CliRun r = run(file("bad.ply") + " --gt " + (dir_ / "gt").string());
  EXPECT_EQ(r.code, 3);
}

}  // namespace
}  // namespace primrecon
