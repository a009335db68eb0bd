// Writers: PLY (binary little-endian or ascii, with normals, colours, labels, scalars, faces,
// edges), OBJ, OFF, XYZ. Text numbers use the shortest representation that reads back to the
// same double, so ascii round trips are exact too.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "io/io_detail.hpp"

#include <bit>

namespace primrecon::io::detail {

static_assert(std::endian::native == std::endian::little, "the binary PLY writer assumes a little-endian host");

namespace {

void check_name(std::string_view name, std::initializer_list<std::string_view> reserved, const char* what) {
  bool ok = !name.empty();
  for (char c : name) ok = ok && static_cast<unsigned char>(c) > 32 && static_cast<unsigned char>(c) < 127;
  for (std::string_view r : reserved) ok = ok && name != r;
  if (!ok)
    throw UsageError(fmt::format("cannot write {} attribute {} to PLY: names must be non-empty, without spaces, and "
                                 "not a standard property name",
                                 what, quote(name)));
}

// Packs binary fields into a small staging block, handed to the file in batches.
class Record {
 public:
  explicit Record(AtomicFile& out) : out_(out) {}
  ~Record() = default;
  template <class T>
  void put(T v) {
    if (size_ + sizeof v > sizeof bytes_) flush();
    std::memcpy(bytes_ + size_, &v, sizeof v);
    size_ += sizeof v;
  }
  void flush() {
    out_.write(bytes_, size_);
    size_ = 0;
  }

 private:
  AtomicFile& out_;
  char bytes_[1 << 16];
  std::size_t size_ = 0;
};

}  // namespace

void write_ply(AtomicFile& out, const OutputView& v, const WriteOptions& options) {
  for (const auto& [name, l] : v.labels) check_name(name, {"x", "y", "z", "nx", "ny", "nz", "red", "green", "blue"}, "vertex");
  for (const auto& [name, l] : v.scalars) {
    check_name(name, {"x", "y", "z", "nx", "ny", "nz", "red", "green", "blue"}, "vertex");
    if (v.labels.count(name)) throw UsageError(fmt::format("cannot write '{}' as both a label and a scalar", name));
  }
  if (v.face_labels)
    for (const auto& [name, l] : *v.face_labels) check_name(name, {"vertex_indices", "vertex_index"}, "face");
  if (v.edge_labels)
    for (const auto& [name, l] : *v.edge_labels) check_name(name, {"vertex1", "vertex2"}, "edge");

  const bool ascii = options.ascii, single = options.single_precision;
  const char* real = single ? "float" : "double";
  const std::size_t n = v.positions.size();
  out.print("ply\nformat {} 1.0\ncomment written by primrecon\nelement vertex {}\n",
            ascii ? "ascii" : "binary_little_endian", n);
  out.print("property {0} x\nproperty {0} y\nproperty {0} z\n", real);
  if (!v.normals.empty()) out.print("property {0} nx\nproperty {0} ny\nproperty {0} nz\n", real);
  if (!v.colors.empty()) out.write("property uchar red\nproperty uchar green\nproperty uchar blue\n");
  for (const auto& [name, l] : v.labels) out.print("property int {}\n", name);
  for (const auto& [name, s] : v.scalars) out.print("property double {}\n", name);
  if (v.faces) {
    out.print("element face {}\nproperty list uchar int vertex_indices\n", v.faces->size());
    for (const auto& [name, l] : *v.face_labels) out.print("property int {}\n", name);
  }
  if (v.edges) {
    out.print("element edge {}\nproperty int vertex1\nproperty int vertex2\n", v.edges->size());
    for (const auto& [name, l] : *v.edge_labels) out.print("property int {}\n", name);
  }
  out.write("end_header\n");

  std::vector<const std::vector<int>*> labels;
  std::vector<const std::vector<double>*> scalars;
  for (const auto& [name, l] : v.labels) labels.push_back(&l);
  for (const auto& [name, s] : v.scalars) scalars.push_back(&s);
  Record rec(out);
  const auto real_out = [&](const Vec3& p) {
    if (ascii) {
      if (single) out.print("{} {} {}", float(p.x()), float(p.y()), float(p.z()));
      else out.print("{} {} {}", p.x(), p.y(), p.z());
    } else if (single) {
      rec.put(float(p.x())), rec.put(float(p.y())), rec.put(float(p.z()));
    } else {
      rec.put(p.x()), rec.put(p.y()), rec.put(p.z());
    }
  };
  for (std::size_t i = 0; i < n; ++i) {
    real_out(v.positions[i]);
    if (!v.normals.empty()) {
      if (ascii) out.write(" ");
      real_out(v.normals[i]);
    }
    if (ascii) {
      if (!v.colors.empty()) out.print(" {} {} {}", v.colors[i][0], v.colors[i][1], v.colors[i][2]);
      for (const auto* l : labels) out.print(" {}", (*l)[i]);
      for (const auto* s : scalars) out.print(" {}", (*s)[i]);
      out.write("\n");
      continue;
    }
    if (!v.colors.empty()) rec.put(v.colors[i][0]), rec.put(v.colors[i][1]), rec.put(v.colors[i][2]);
    for (const auto* l : labels) rec.put(std::int32_t((*l)[i]));
    for (const auto* s : scalars) rec.put((*s)[i]);
  }
  const auto int_rows = [&](const auto& items, const std::map<std::string, std::vector<int>>& extra, bool counted) {
    std::vector<const std::vector<int>*> cols;
    for (const auto& [name, l] : extra) cols.push_back(&l);
    for (std::size_t i = 0; i < items.size(); ++i) {
      const auto& item = items[i];
      if (ascii) {
        if (counted) out.print("{} ", item.size());
        out.print("{}", fmt::join(item, " "));
        for (const auto* c : cols) out.print(" {}", (*c)[i]);
        out.write("\n");
        continue;
      }
      if (counted) rec.put(std::uint8_t(item.size()));
      for (int c : item) rec.put(std::int32_t(c));
      for (const auto* c : cols) rec.put(std::int32_t((*c)[i]));
    }
  };
  if (v.faces) int_rows(*v.faces, *v.face_labels, true);
  if (v.edges) int_rows(*v.edges, *v.edge_labels, false);
  rec.flush();
}

void write_obj(AtomicFile& out, const OutputView& v) {
  out.write("# written by primrecon\n");
  for (const Vec3& p : v.positions) out.print("v {} {} {}\n", p.x(), p.y(), p.z());
  for (const Vec3& p : v.normals) out.print("vn {} {} {}\n", p.x(), p.y(), p.z());
  const bool normals = !v.normals.empty();
  if (v.faces)
    for (const Triangle& t : *v.faces) {
      if (normals) out.print("f {0}//{0} {1}//{1} {2}//{2}\n", t[0] + 1, t[1] + 1, t[2] + 1);
      else out.print("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
  if (v.edges)
    for (const Edge& e : *v.edges) out.print("l {} {}\n", e[0] + 1, e[1] + 1);
}

void write_off(AtomicFile& out, const OutputView& v) {
  out.print("OFF\n{} {} 0\n", v.positions.size(), v.faces ? v.faces->size() : 0);
  for (const Vec3& p : v.positions) out.print("{} {} {}\n", p.x(), p.y(), p.z());
  if (v.faces)
    for (const Triangle& t : *v.faces) out.print("3 {} {} {}\n", t[0], t[1], t[2]);
}

void write_xyz(AtomicFile& out, const OutputView& v) {
  for (std::size_t i = 0; i < v.positions.size(); ++i) {
    const Vec3& p = v.positions[i];
    if (v.normals.empty()) {
      out.print("{} {} {}\n", p.x(), p.y(), p.z());
    } else {
      const Vec3& q = v.normals[i];
      out.print("{} {} {} {} {} {}\n", p.x(), p.y(), p.z(), q.x(), q.y(), q.z());
    }
  }
}

}  // namespace primrecon::io::detail
