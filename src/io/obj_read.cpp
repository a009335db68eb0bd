// Wavefront OBJ reader: v, vn, f (v, v/vt, v//vn, v/vt/vn, negative = relative), l polylines;
// polygons fan-triangulated; other statements (vt, g, o, s, usemtl, ...) ignored.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "io/io_detail.hpp"

#include <algorithm>

namespace primrecon::io::detail {

namespace {

// Resolves a 1-based (or negative, relative) OBJ index against `count` items defined so far.
int resolve(const Source& src, std::size_t line, std::string_view tok, std::size_t count, const char* what) {
  std::int64_t i;
  if (!parse_integer(tok, i)) src.fail_line(line, fmt::format("{} is not a {} index", quote(tok), what));
  const std::int64_t n = std::int64_t(count);
  const std::int64_t r = i > 0 ? i - 1 : n + i;
  if (i == 0 || r < 0 || r >= n)
    src.fail_line(line, fmt::format("{} index {} is out of range ({} {} defined before this line)", what, i, count,
                                    std::string_view(what) == "vertex" ? "vertices" : "normals"));
  return int(r);
}

}  // namespace

Parsed read_obj(const Source& src) {
  Parsed out;
  TriangleMesh& m = out.mesh;
  std::vector<Vec3> normals;
  std::vector<int> corner_normal;  // per vertex: the vn a face corner gave it, -1 none
  bool faces_have_normals = false;
  LineReader lines(src.data);
  std::string_view line;
  std::vector<std::string_view> tok;
  std::vector<int> corners;
  while (lines.next(line)) {
    split(strip_comment(line), tok);
    if (tok.empty()) continue;
    const std::string_view key = tok[0];
    if (key == "v" || key == "vn") {
      if (tok.size() < 4) src.fail_line(lines.line(), fmt::format("'{}' needs three numbers", key));
      double v[3];
      for (int k = 0; k < 3; ++k)
        if (!parse_number(tok[std::size_t(k) + 1], v[k]))
          src.fail_line(lines.line(), fmt::format("{} is not a number", quote(tok[std::size_t(k) + 1])));
      const Vec3 p(v[0], v[1], v[2]);
      if (!src.options.drop_invalid && !finite(p))
        src.fail_line(lines.line(), "NaN or infinite coordinate (use --drop-invalid to drop such points)");
      if (key == "v") {
        if (m.vertices.size() >= std::size_t(INT32_MAX)) src.fail_line(lines.line(), "too many vertices");
        m.vertices.push_back(p);
      } else {
        normals.push_back(p);
      }
    } else if (key == "f" || key == "l") {
      const bool face = key == "f";
      if (tok.size() < (face ? 4u : 3u))
        src.fail_line(lines.line(), face ? "a face needs at least 3 vertices" : "a line needs at least 2 vertices");
      corners.clear();
      for (std::size_t j = 1; j < tok.size(); ++j) {
        const std::string_view c = tok[j];
        const std::size_t s1 = c.find('/');
        corners.push_back(resolve(src, lines.line(), c.substr(0, s1), m.vertices.size(), "vertex"));
        if (!face || s1 == std::string_view::npos) continue;
        const std::size_t s2 = c.find('/', s1 + 1);
        if (s2 == std::string_view::npos || s2 + 1 >= c.size()) continue;
        const int vn = resolve(src, lines.line(), c.substr(s2 + 1), normals.size(), "normal");
        corner_normal.resize(m.vertices.size(), -1);
        corner_normal[std::size_t(corners.back())] = vn;
        faces_have_normals = true;
      }
      if (face) add_fan(m.faces, corners.data(), corners.size());
      else
        for (std::size_t j = 0; j + 1 < corners.size(); ++j) out.edges.push_back({corners[j], corners[j + 1]});
    }
  }
  // Normals per vertex: from the face corners when every vertex got one, else paired by index.
  corner_normal.resize(m.vertices.size(), -1);
  const bool all_cornered =
      faces_have_normals && std::find(corner_normal.begin(), corner_normal.end(), -1) == corner_normal.end();
  if (all_cornered) {
    m.vertex_normals.resize(m.vertices.size());
    for (std::size_t i = 0; i < m.vertices.size(); ++i) m.vertex_normals[i] = normals[std::size_t(corner_normal[i])];
  } else if (!normals.empty() && normals.size() == m.vertices.size()) {
    m.vertex_normals = std::move(normals);
  }
  return out;
}

}  // namespace primrecon::io::detail
