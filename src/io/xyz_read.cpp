// XYZ / PTS / TXT reader: one point per line, x y z [nx ny nz] (also x y z intensity [r g b], as
// PTS scanners write), separated by spaces, tabs or commas; '#' comments and blank lines allowed.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "io/io_detail.hpp"

#include <algorithm>

namespace primrecon::io::detail {

Parsed read_xyz(const Source& src) {
  Parsed out;
  TriangleMesh& m = out.mesh;
  LineReader lines(src.data);
  std::string_view line, tok[8];
  std::size_t columns = 0;
  bool first = true;
  std::vector<double>* intensity = nullptr;
  while (lines.next(line)) {
    const std::size_t n = split(strip_comment(line), tok, 8, true);
    if (n == 0) continue;
    if (first && n == 1) {
      // PTS files start with their point count.
      std::uint64_t count;
      if (!parse_integer(tok[0], count)) src.fail_line(lines.line(), fmt::format("{} is not a point count", quote(tok[0])));
      first = false;
      continue;
    }
    first = false;
    if (columns == 0) {
      if (n != 3 && n != 4 && n != 6 && n != 7)
        src.fail_line(lines.line(), fmt::format("{} columns; expected 3 (x y z) or 6 (x y z nx ny nz)", n));
      columns = n;
      if (n == 4 || n == 7) intensity = &m.vertex_scalars["intensity"];
    } else if (n != columns) {
      src.fail_line(lines.line(), fmt::format("{} columns, but the first point had {}", n, columns));
    }
    double v[7];
    for (std::size_t k = 0; k < n; ++k)
      if (!parse_number(tok[k], v[k])) src.fail_line(lines.line(), fmt::format("{} is not a number", quote(tok[k])));
    const Vec3 p(v[0], v[1], v[2]);
    m.vertices.push_back(p);
    if (columns == 6) m.vertex_normals.emplace_back(v[3], v[4], v[5]);
    if (intensity) intensity->push_back(v[3]);
    if (columns == 7) {
      Rgb c;
      for (int k = 0; k < 3; ++k) c[std::size_t(k)] = std::uint8_t(std::clamp(v[4 + k], 0.0, 255.0));
      m.vertex_colors.push_back(c);
    }
    if (!src.options.drop_invalid && (!finite(p) || (columns == 6 && !finite(m.vertex_normals.back()))))
      src.fail_line(lines.line(), "NaN or infinite coordinate (use --drop-invalid to drop such points)");
  }
  return out;
}

}  // namespace primrecon::io::detail
