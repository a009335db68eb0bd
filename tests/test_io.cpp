// SPDX-License-Identifier: GPL-3.0-or-later
// Round trips for every format, hand-made files of known content, and atomic writes.
#include "core/errors.hpp"
#include "core/random.hpp"
#include "io/io.hpp"

#include <gtest/gtest.h>

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <sys/stat.h>
#include <unistd.h>

using namespace primrecon;
namespace fs = std::filesystem;

namespace {

const std::string data_dir = PRIMRECON_TEST_DATA "/io/";

// A fresh directory per test, removed afterwards.
class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() /
            ("primrecon_test_io_" + std::to_string(::getpid()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  std::size_t entries() const { return std::size_t(std::distance(fs::directory_iterator(path_), fs::directory_iterator())); }

 private:
  fs::path path_;
};

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void spit(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

bool same_bits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

void expect_same_bits(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    for (int k = 0; k < 3; ++k) ASSERT_TRUE(same_bits(a[i][k], b[i][k])) << i << " " << k << ": " << a[i][k] << " vs " << b[i][k];
}

// Values that break naive text or float conversions.
TriangleMesh awkward_mesh() {
  TriangleMesh m;
  Rng rng = make_rng(7);
  const double special[] = {0.1, 1.0 / 3.0, -0.0, 1e-300, 4.9e-324, 1.7976931348623157e308, -123456789.123456789, 2.5};
  for (int i = 0; i < 40; ++i) {
    Vec3 p(uniform01(rng) * 2 - 1, std::ldexp(uniform01(rng), int(uniform01(rng) * 80) - 40), special[i % 8]);
    m.vertices.push_back(p);
    m.vertex_normals.push_back(Vec3(uniform01(rng), uniform01(rng), uniform01(rng)).normalized());
    m.vertex_colors.push_back({std::uint8_t(i), std::uint8_t(255 - i), std::uint8_t(3 * i)});
    m.vertex_labels["segment"].push_back(i % 5 - 2);
    m.vertex_labels["is_feature"].push_back(i % 2);
    m.vertex_scalars["residual"].push_back(uniform01(rng) * 1e-7);
  }
  for (int f = 0; f < 30; ++f) {
    m.faces.push_back({f, f + 1, f + 7});
    m.face_labels["patch"].push_back(f / 4);
  }
  return m;
}

void expect_equal_meshes(const TriangleMesh& a, const TriangleMesh& b) {
  expect_same_bits(a.vertices, b.vertices);
  expect_same_bits(a.vertex_normals, b.vertex_normals);
  EXPECT_EQ(a.vertex_colors, b.vertex_colors);
  EXPECT_EQ(a.vertex_labels, b.vertex_labels);
  ASSERT_EQ(a.vertex_scalars.size(), b.vertex_scalars.size());
  for (const auto& [name, v] : a.vertex_scalars) {
    ASSERT_EQ(b.vertex_scalars.count(name), 1u) << name;
    const auto& w = b.vertex_scalars.at(name);
    ASSERT_EQ(v.size(), w.size());
    for (std::size_t i = 0; i < v.size(); ++i) EXPECT_TRUE(same_bits(v[i], w[i]));
  }
  EXPECT_EQ(a.faces, b.faces);
  EXPECT_EQ(a.face_labels, b.face_labels);
}

}  // namespace

TEST(IoFormat, FromExtension) {
  EXPECT_EQ(io::format_from_path("a/b.PLY"), io::Format::ply);
  EXPECT_EQ(io::format_from_path("x.pts"), io::Format::xyz);
  EXPECT_EQ(io::format_from_path("x.txt"), io::Format::xyz);
  EXPECT_EQ(io::format_from_path("x.Stl"), io::Format::stl);
  EXPECT_THROW(io::format_from_path("x.ply.gz"), UsageError);
  EXPECT_THROW(io::format_from_path("dir.ply/file"), UsageError);
}

TEST(IoPly, BinaryRoundTripIsBitExact) {
  TempDir dir;
  const TriangleMesh m = awkward_mesh();
  io::write_mesh(dir.file("m.ply"), m);
  expect_equal_meshes(m, io::read_mesh(dir.file("m.ply")));
  EXPECT_EQ(dir.entries(), 1u);  // no temporary left behind
}

TEST(IoPly, AsciiRoundTripIsExact) {
  TempDir dir;
  const TriangleMesh m = awkward_mesh();
  io::WriteOptions o;
  o.ascii = true;
  io::write_mesh(dir.file("m.ply"), m, o);
  EXPECT_EQ(slurp(dir.file("m.ply")).substr(0, 21), "ply\nformat ascii 1.0\n");
  expect_equal_meshes(m, io::read_mesh(dir.file("m.ply")));
}

TEST(IoPly, SinglePrecisionRoundTrip) {
  TempDir dir;
  TriangleMesh m = awkward_mesh();
  m.vertices.resize(10), m.vertex_normals.resize(10), m.vertex_colors.clear(), m.vertex_labels.clear(),
      m.vertex_scalars.clear(), m.faces.clear(), m.face_labels.clear();
  m.vertices[5] = Vec3(0.1, 1.0 / 3.0, 1e20);
  for (bool ascii : {false, true}) {
    io::WriteOptions o;
    o.single_precision = true;
    o.ascii = ascii;
    io::write_point_cloud(dir.file("f.ply"), io::to_point_cloud(m), o);
    const PointCloud c = io::read_point_cloud(dir.file("f.ply"));
    ASSERT_EQ(c.size(), 10u);
    for (std::size_t i = 0; i < 10; ++i)
      for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(c.positions[i][k], double(float(m.vertices[i][k])));
        EXPECT_EQ(c.normals[i][k], double(float(m.vertex_normals[i][k])));
      }
    EXPECT_NE(c.positions[5].x(), 0.1);  // really went through float
  }
}

TEST(IoPly, BigEndianWrittenHere) {
  // Doubles, floats, shorts and a uint list, all big-endian.
  std::string f = "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty double x\nproperty float y\n"
                  "property float z\nproperty int16 segment\nelement face 1\n"
                  "property list uchar uint vertex_indices\nend_header\n";
  const auto be = [&](auto v) {
    char b[sizeof v];
    std::memcpy(b, &v, sizeof v);
    std::reverse(b, b + sizeof v);
    f.append(b, sizeof v);
  };
  const double xs[] = {0.1, -2.5e100, 1.0 / 3.0};
  const float ys[] = {1.5f, -0.25f, 3e-30f};
  for (int i = 0; i < 3; ++i) be(xs[i]), be(ys[i]), be(float(i)), be(std::int16_t(-300 * i));
  be(std::uint8_t(3)), be(std::uint32_t(2)), be(std::uint32_t(0)), be(std::uint32_t(1));
  const TriangleMesh m = io::read_mesh_from_memory(f, io::Format::ply, "be.ply");
  ASSERT_EQ(m.vertices.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_TRUE(same_bits(m.vertices[std::size_t(i)].x(), xs[i]));
    EXPECT_EQ(m.vertices[std::size_t(i)].y(), double(ys[i]));
    EXPECT_EQ(m.vertices[std::size_t(i)].z(), double(i));
    EXPECT_EQ(m.vertex_labels.at("segment")[std::size_t(i)], -300 * i);
  }
  ASSERT_EQ(m.faces.size(), 1u);
  EXPECT_EQ(m.faces[0], (Triangle{2, 0, 1}));
}

TEST(IoPly, AsciiFileWithEverything) {
  const TriangleMesh m = io::read_mesh(data_dir + "tetra_ascii.ply");
  ASSERT_EQ(m.vertices.size(), 4u);
  EXPECT_EQ(m.vertices[3], Vec3(0, 0, 1));
  EXPECT_NEAR(m.vertex_normals[0].x(), -0.57735, 1e-7);
  EXPECT_EQ(m.vertex_colors[2], (Rgb{20, 40, 60}));
  EXPECT_EQ(m.vertex_labels.at("segment"), (std::vector<int>{1, 2, 3, 4}));
  EXPECT_EQ(m.vertex_scalars.at("quality"), (std::vector<double>{0, 0.5, 1, 1.5}));
  EXPECT_EQ(m.faces.size(), 4u);
  EXPECT_EQ(m.faces[3], (Triangle{1, 2, 3}));
  EXPECT_EQ(m.face_labels.at("patch"), (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(m.vertex_labels.count("id"), 0u);  // the unknown element was skipped, not merged
  const CurveNetwork c = io::read_curves(data_dir + "tetra_ascii.ply");
  EXPECT_EQ(c.edges, (std::vector<Edge>{{0, 1}, {2, 3}}));
  EXPECT_EQ(c.edge_labels.at("curve"), (std::vector<int>{5, 6}));
}

TEST(IoPly, PolygonsAreFannedInBothEndiannesses) {
  for (const char* name : {"quad_le.ply", "quad_be.ply"}) {
    const TriangleMesh m = io::read_mesh(data_dir + name);
    ASSERT_EQ(m.vertices.size(), 4u) << name;
    EXPECT_EQ(m.vertices[1], Vec3(1, 0, 0));
    EXPECT_EQ(m.faces, (std::vector<Triangle>{{0, 1, 2}, {0, 2, 3}, {1, 2, 3}})) << name;
    EXPECT_EQ(m.vertex_labels.at("segment"), (std::vector<int>{0, -1, -2, -3}));
    EXPECT_EQ(m.vertex_labels.at("mark"), (std::vector<int>{0, 1, 2, 3}));
  }
}

TEST(IoPly, CurvesRoundTrip) {
  TempDir dir;
  CurveNetwork c;
  c.vertices = {Vec3(0, 0, 0), Vec3(1, 0.1, 0), Vec3(2, 0, 1.0 / 7.0)};
  c.edges = {{0, 1}, {1, 2}};
  c.edge_labels["curve"] = {4, 9};
  for (const char* name : {"c.ply", "c.obj"}) {
    io::write_curves(dir.file(name), c);
    const CurveNetwork r = io::read_curves(dir.file(name));
    expect_same_bits(r.vertices, c.vertices);
    EXPECT_EQ(r.edges, c.edges);
    if (std::string(name) == "c.ply") {
      EXPECT_EQ(r.edge_labels, c.edge_labels);
    }
  }
  EXPECT_THROW(io::read_curves(data_dir + "quad_le.ply"), InputError);  // no edges
}

TEST(IoText, RoundTripsAreExact) {
  TempDir dir;
  TriangleMesh m = awkward_mesh();
  m.vertex_colors.clear(), m.vertex_labels.clear(), m.vertex_scalars.clear(), m.face_labels.clear();
  for (const char* name : {"m.obj", "m.off", "m.xyz"}) {
    io::write_mesh(dir.file(name), m);
    const TriangleMesh r = io::read_mesh(dir.file(name));
    expect_same_bits(r.vertices, m.vertices);
    if (std::string(name) != "m.off") expect_same_bits(r.vertex_normals, m.vertex_normals);
    if (std::string(name) != "m.xyz") {
      EXPECT_EQ(r.faces, m.faces) << name;
    } else {
      EXPECT_TRUE(r.faces.empty());
    }
  }
}

TEST(IoText, XyzSeparatorsCommentsAndPts) {
  const TriangleMesh m = io::read_mesh(data_dir + "points.xyz");
  ASSERT_EQ(m.vertices.size(), 3u);
  EXPECT_EQ(m.vertices[1], Vec3(1, 0, 0));
  EXPECT_EQ(m.vertices[2], Vec3(0, 1, 0));
  EXPECT_EQ(m.vertex_normals[2], Vec3(0, 0, 1));
  const TriangleMesh p = io::read_mesh(data_dir + "points.pts");
  ASSERT_EQ(p.vertices.size(), 3u);
  EXPECT_EQ(p.vertex_scalars.at("intensity"), (std::vector<double>{10, 20, 30}));
  EXPECT_EQ(p.vertex_colors[2], (Rgb{7, 8, 9}));
}

TEST(IoText, ObjAndOff) {
  const TriangleMesh o = io::read_mesh(data_dir + "tetra.obj");
  ASSERT_EQ(o.vertices.size(), 4u);
  EXPECT_EQ(o.faces, (std::vector<Triangle>{{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}}));
  ASSERT_EQ(o.vertex_normals.size(), 4u);
  EXPECT_EQ(o.vertex_normals[3], Vec3(0, 0, 1));
  EXPECT_EQ(io::read_curves(data_dir + "tetra.obj").edges, (std::vector<Edge>{{0, 1}, {1, 2}}));
  const TriangleMesh f = io::read_mesh(data_dir + "tetra.off");
  EXPECT_EQ(f.vertices, o.vertices);
  EXPECT_EQ(f.faces, o.faces);
}

TEST(IoStl, AsciiAndBinaryWithSolidHeaderAreIndexed) {
  for (const char* name : {"tetra_ascii.stl", "tetra_binary_solid.stl"}) {
    io::ReadReport r;
    const TriangleMesh m = io::read_mesh(data_dir + name, {}, &r);
    ASSERT_EQ(m.vertices.size(), 4u) << name;
    ASSERT_EQ(m.faces.size(), 4u);
    EXPECT_EQ(r.merged_vertices, 8u);
    const TriangleMesh off = io::read_mesh(data_dir + "tetra.off");
    // Same triangles on the same coordinates, whatever the vertex numbering.
    for (std::size_t f = 0; f < 4; ++f)
      for (int k = 0; k < 3; ++k) EXPECT_EQ(m.vertices[std::size_t(m.faces[f][std::size_t(k)])], off.vertices[std::size_t(off.faces[f][std::size_t(k)])]);
  }
}

TEST(IoStl, NegativeZeroMergesWithZero) {
  std::string s = "solid z\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n"
                  "facet normal 0 0 1\nouter loop\nvertex -0 0 0\nvertex 0 1 0\nvertex -1 0 0\nendloop\nendfacet\nendsolid z\n";
  const TriangleMesh m = io::read_mesh_from_memory(s, io::Format::stl, "z.stl");
  EXPECT_EQ(m.vertices.size(), 4u);
}

TEST(IoInvalid, NanRejectedOrDroppedWithFaces) {
  const std::string off = "OFF\n4 2 0\n0 0 0\n1 0 0\n0 nan 0\n0 0 1\n3 0 1 2\n3 0 1 3\n";
  try {
    io::read_mesh_from_memory(off, io::Format::off, "n.off");
    FAIL() << "NaN accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("n.off: line 5"), std::string::npos) << e.what();
  }
  io::ReadOptions o;
  o.drop_invalid = true;
  io::ReadReport r;
  const TriangleMesh m = io::read_mesh_from_memory(off, io::Format::off, "n.off", o, &r);
  EXPECT_EQ(r.dropped_invalid_points, 1u);
  EXPECT_EQ(r.dropped_faces, 1u);
  EXPECT_EQ(m.vertices, (std::vector<Vec3>{Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 0, 1)}));
  EXPECT_EQ(m.faces, (std::vector<Triangle>{{0, 1, 2}}));
  EXPECT_THROW(io::read_mesh_from_memory("nan 0 0\ninf 1 1\n", io::Format::xyz, "all.xyz", o), InputError);
}

TEST(IoInvalid, BinaryErrorsNameTheOffset) {
  std::string f = "ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                  "property float z\nend_header\n";
  const std::size_t body = f.size();
  const float v[6] = {0, 0, 0, 1, std::numeric_limits<float>::infinity(), 0};
  f.append(reinterpret_cast<const char*>(v), sizeof v);
  try {
    io::read_mesh_from_memory(f, io::Format::ply, "inf.ply");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(fmt::format("inf.ply: byte offset {}", body + 12)), std::string::npos) << e.what();
  }
}

TEST(IoWrite, FailuresLeaveNoFile) {
  TempDir dir;
  const TriangleMesh m = awkward_mesh();
  EXPECT_THROW(io::write_mesh(dir.file("missing/m.ply"), m), UsageError);
  EXPECT_FALSE(fs::exists(dir.file("missing")));
  EXPECT_THROW(io::write_mesh(dir.file("m.stl"), m), UsageError);
  EXPECT_THROW(io::write_mesh(dir.file("m.unknown"), m), UsageError);
  EXPECT_EQ(dir.entries(), 0u);

  // A failure after the temporary was created (a label name PLY cannot hold) keeps the old file.
  spit(dir.file("old.ply"), "previous content");
  TriangleMesh bad = m;
  bad.face_labels["two words"] = std::vector<int>(m.faces.size(), 1);
  EXPECT_THROW(io::write_mesh(dir.file("old.ply"), bad), UsageError);
  EXPECT_EQ(slurp(dir.file("old.ply")), "previous content");
  EXPECT_EQ(dir.entries(), 1u);

  TriangleMesh out_of_range = m;
  out_of_range.faces.push_back({0, 1, int(m.vertices.size())});
  EXPECT_THROW(io::write_mesh(dir.file("r.obj"), out_of_range), InternalError);
  EXPECT_EQ(dir.entries(), 1u);

  // A directory in the way, and a non-regular target, are refused rather than replaced.
  fs::create_directories(dir.file("d.ply"));
  EXPECT_THROW(io::write_mesh(dir.file("d.ply"), m), UsageError);
  ASSERT_EQ(::mkfifo(dir.file("fifo.ply").c_str(), 0600), 0);
  EXPECT_THROW(io::write_mesh(dir.file("fifo.ply"), m), UsageError);
  EXPECT_EQ(dir.entries(), 3u);
}

TEST(IoRead, ErrorsNameFileAndLine) {
  const auto message = [](const std::string& bytes, io::Format f) {
    try {
      io::read_mesh_from_memory(bytes, f, "mem");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message("0 0 0\n1 0 x\n", io::Format::xyz), "mem: line 2: 'x' is not a number");
  EXPECT_EQ(message("v 0 0 0\nf 1 1 2\n", io::Format::obj).substr(0, 12), "mem: line 2:");
  EXPECT_EQ(message("", io::Format::stl), "mem: the file is empty");
  EXPECT_NE(message("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
                    "end_header\n1 2 3\n4 5 6\n",
                    io::Format::ply)
                .find("mem: line 9: more data than the header declares"),
            std::string::npos);
}
