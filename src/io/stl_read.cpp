// STL reader, ascii and binary. A file is binary when its size is exactly 84 + 50 n for the
// triangle count n in its header, whatever its first bytes say: binary files that start with
// "solid" are common. Exactly coincident corners are merged so the mesh is indexed.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "io/io_detail.hpp"

#include <algorithm>
#include <unordered_map>

namespace primrecon::io::detail {

namespace {

struct Key {
  double x, y, z;
  bool operator==(const Key& o) const {
    return std::memcmp(this, &o, sizeof *this) == 0;
  }
};
struct KeyHash {
  std::size_t operator()(const Key& k) const {
    std::uint64_t h[3];
    std::memcpy(h, &k, sizeof h);
    std::uint64_t r = h[0] * 0x9e3779b97f4a7c15ULL;
    r = (r ^ (r >> 29) ^ h[1]) * 0xbf58476d1ce4e5b9ULL;
    r = (r ^ (r >> 31) ^ h[2]) * 0x94d049bb133111ebULL;
    return std::size_t(r ^ (r >> 32));
  }
};

// Indexes corners by their exact coordinates (-0 and +0 are the same point).
class VertexMerger {
 public:
  explicit VertexMerger(TriangleMesh& m, std::size_t expected) : m_(m) { map_.reserve(expected); }
  int add(const Vec3& p) {
    const Key k{p.x() + 0.0, p.y() + 0.0, p.z() + 0.0};
    const auto [it, fresh] = map_.try_emplace(k, int(m_.vertices.size()));
    if (fresh) m_.vertices.push_back(p);
    return it->second;
  }

 private:
  TriangleMesh& m_;
  std::unordered_map<Key, int, KeyHash> map_;
};

float load_float(const char* p) {
  float f;
  std::memcpy(&f, p, 4);
  return f;
}

Parsed read_binary(const Source& src, std::size_t n) {
  Parsed out;
  TriangleMesh& m = out.mesh;
  VertexMerger merger(m, n);
  m.faces.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const char* rec = src.data.data() + 84 + 50 * i;
    for (int c = 0; c < 3; ++c) {
      const char* v = rec + 12 + 12 * c;
      const Vec3 p(load_float(v), load_float(v + 4), load_float(v + 8));
      if (!src.options.drop_invalid && !finite(p))
        src.fail_offset(std::size_t(v - src.data.data()),
                        fmt::format("triangle {} has a NaN or infinite coordinate (use --drop-invalid to drop such "
                                    "points)", i));
      m.faces[i][std::size_t(c)] = merger.add(p);
    }
  }
  out.merged_vertices = 3 * n - m.vertices.size();
  return out;
}

Parsed read_ascii(const Source& src) {
  Parsed out;
  TriangleMesh& m = out.mesh;
  VertexMerger merger(m, src.data.size() / 200);
  TokenScanner s(src.data);
  std::string_view tok;
  const auto expect = [&](std::string_view word) {
    if (!s.next(tok)) src.fail_line(s.line(), fmt::format("the file ends where '{}' was expected (truncated?)", word));
    if (tok != word) src.fail_line(s.line(), fmt::format("expected '{}', found {}", word, quote(tok)));
  };
  const auto number = [&]() {
    double v;
    if (!s.next(tok)) src.fail_line(s.line(), "the file ends inside a facet (truncated?)");
    if (!parse_number(tok, v)) src.fail_line(s.line(), fmt::format("{} is not a number", quote(tok)));
    return v;
  };
  std::vector<int> corners;
  bool in_solid = false;
  while (s.next(tok)) {
    if (!in_solid) {
      if (tok != "solid") src.fail_line(s.line(), fmt::format("expected 'solid', found {}", quote(tok)));
      s.skip_line();  // the solid's name
      in_solid = true;
      continue;
    }
    if (tok == "endsolid") {
      s.skip_line();
      in_solid = false;
      continue;
    }
    if (tok != "facet") src.fail_line(s.line(), fmt::format("expected 'facet' or 'endsolid', found {}", quote(tok)));
    expect("normal");
    for (int k = 0; k < 3; ++k) number();
    expect("outer");
    expect("loop");
    corners.clear();
    for (;;) {
      if (!s.next(tok)) src.fail_line(s.line(), "the file ends inside a facet (truncated?)");
      if (tok == "endloop") break;
      if (tok != "vertex") src.fail_line(s.line(), fmt::format("expected 'vertex' or 'endloop', found {}", quote(tok)));
      const double x = number(), y = number(), z = number();
      const Vec3 p(x, y, z);
      if (!src.options.drop_invalid && !finite(p))
        src.fail_line(s.line(), "NaN or infinite coordinate (use --drop-invalid to drop such points)");
      corners.push_back(merger.add(p));
    }
    if (corners.size() < 3) src.fail_line(s.line(), fmt::format("a facet with {} vertices; at least 3 needed", corners.size()));
    expect("endfacet");
    add_fan(m.faces, corners.data(), corners.size());
    out.merged_vertices += corners.size();
  }
  if (in_solid) src.fail_line(s.line(), "the file ends before 'endsolid' (truncated?)");
  out.merged_vertices -= m.vertices.size();
  return out;
}

}  // namespace

Parsed read_stl(const Source& src) {
  const std::string_view d = src.data;
  if (d.size() >= 84) {
    std::uint32_t n;
    std::memcpy(&n, d.data() + 80, 4);
    if (84 + 50 * std::uint64_t(n) == d.size()) return read_binary(src, n);
  }
  std::size_t i = 0;
  while (i < d.size() && is_space(d[i])) ++i;
  if (d.substr(i, 5) == "solid") {
    // "solid" then a binary body with a wrong count is a broken binary file, not ascii.
    const std::size_t probe = std::min<std::size_t>(d.size(), 512);
    bool text = true;
    for (std::size_t k = 0; k < probe && text; ++k) {
      const unsigned char c = static_cast<unsigned char>(d[k]);
      text = c >= 32 || is_space(char(c));
    }
    if (text) return read_ascii(src);
  }
  if (d.size() < 84) src.fail(fmt::format("too short for an STL file ({} bytes; a binary STL has at least 84)", d.size()));
  std::uint32_t n;
  std::memcpy(&n, d.data() + 80, 4);
  src.fail_offset(80, fmt::format("the binary STL header declares {} triangles ({} bytes) but the file has {} bytes "
                                  "(truncated, or the count is wrong?)",
                                  n, 84 + 50 * std::uint64_t(n), d.size()));
}

}  // namespace primrecon::io::detail
