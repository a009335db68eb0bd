// OFF reader (also COFF, NOFF, CNOFF): counts, vertex lines, polygon lines; '#' comments.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "io/io_detail.hpp"

namespace primrecon::io::detail {

namespace {

// Next line with tokens, or false at the end of the file.
bool next_tokens(LineReader& lines, std::vector<std::string_view>& tok) {
  std::string_view line;
  while (lines.next(line)) {
    split(strip_comment(line), tok);
    if (!tok.empty()) return true;
  }
  return false;
}

}  // namespace

Parsed read_off(const Source& src) {
  Parsed out;
  TriangleMesh& m = out.mesh;
  LineReader lines(src.data);
  std::vector<std::string_view> tok;
  if (!next_tokens(lines, tok)) src.fail("empty OFF file");
  bool normals = false, colors = false;
  const std::string_view key = tok[0];
  if (key.size() >= 3 && key.substr(key.size() - 3) == "OFF") {
    for (char c : key.substr(0, key.size() - 3)) {
      if (c == 'N') normals = true;
      else if (c == 'C') colors = true;
      else if (c != 'S' && c != 'T')
        src.fail_line(lines.line(), fmt::format("unsupported OFF variant {} (only OFF, COFF, NOFF, CNOFF)", quote(key)));
    }
    if (tok.size() > 1 && tok[1] == "BINARY") src.fail_line(lines.line(), "binary OFF is not supported");
    if (tok.size() > 1) tok.erase(tok.begin());  // counts on the keyword's line
    else if (!next_tokens(lines, tok)) src.fail_line(lines.line(), "the file ends before the counts line");
  }
  std::uint64_t nv = 0, nf = 0;
  if (tok.size() < 2 || tok.size() > 3 || !parse_integer(tok[0], nv) || !parse_integer(tok[1], nf))
    src.fail_line(lines.line(), "expected the counts line '<vertices> <faces> [<edges>]'");
  // Each vertex line takes at least 6 bytes ("0 0 0\n"), each face at least 8 ("3 0 1 2\n").
  if (nv > lines.remaining() / 6 + 1 || nf > lines.remaining() / 8 + 1 || nv > std::uint64_t(INT32_MAX))
    src.fail_line(lines.line(), fmt::format("the header declares {} vertices and {} faces, more than the {} bytes that "
                                            "follow can hold (truncated, or the counts are wrong?)",
                                            nv, nf, lines.remaining()));
  const std::size_t per_vertex = normals ? 6 : 3;
  m.vertices.resize(nv);
  if (normals) m.vertex_normals.resize(nv);
  for (std::size_t i = 0; i < nv; ++i) {
    if (!next_tokens(lines, tok))
      src.fail_line(lines.line(), fmt::format("the file ends after {} of {} vertices (truncated?)", i, nv));
    if (tok.size() < per_vertex)
      src.fail_line(lines.line(), fmt::format("vertex {} has {} values; expected {}", i, tok.size(), per_vertex));
    double v[6];
    for (std::size_t k = 0; k < per_vertex; ++k)
      if (!parse_number(tok[k], v[k])) src.fail_line(lines.line(), fmt::format("{} is not a number", quote(tok[k])));
    if (tok.size() > per_vertex && !colors)
      src.fail_line(lines.line(), fmt::format("vertex {} has {} values; expected {}", i, tok.size(), per_vertex));
    m.vertices[i] = Vec3(v[0], v[1], v[2]);
    if (normals) m.vertex_normals[i] = Vec3(v[3], v[4], v[5]);
    if (!src.options.drop_invalid && (!finite(m.vertices[i]) || (normals && !finite(m.vertex_normals[i]))))
      src.fail_line(lines.line(), fmt::format("vertex {} has a NaN or infinite value (use --drop-invalid to drop such "
                                              "points)", i));
  }
  std::vector<int> corners;
  m.faces.reserve(nf);
  for (std::size_t i = 0; i < nf; ++i) {
    if (!next_tokens(lines, tok))
      src.fail_line(lines.line(), fmt::format("the file ends after {} of {} faces (truncated?)", i, nf));
    std::uint64_t k = 0;
    if (!parse_integer(tok[0], k)) src.fail_line(lines.line(), fmt::format("{} is not a vertex count", quote(tok[0])));
    if (k < 3) src.fail_line(lines.line(), fmt::format("face {} has {} vertices; a face needs at least 3", i, k));
    if (tok.size() < k + 1)
      src.fail_line(lines.line(), fmt::format("face {} declares {} vertices but lists {}", i, k, tok.size() - 1));
    corners.resize(k);
    for (std::size_t j = 0; j < k; ++j) {
      std::int64_t c;
      if (!parse_integer(tok[1 + j], c)) src.fail_line(lines.line(), fmt::format("{} is not a vertex index", quote(tok[1 + j])));
      if (c < 0 || std::uint64_t(c) >= nv)
        src.fail_line(lines.line(), fmt::format("face {} uses vertex {}, out of range (the file has {} vertices)", i, c, nv));
      corners[j] = int(c);
    }
    add_fan(m.faces, corners.data(), k);
  }
  if (next_tokens(lines, tok))
    src.fail_line(lines.line(), "more data than the header declares (its counts are too small?)");
  return out;
}

}  // namespace primrecon::io::detail
