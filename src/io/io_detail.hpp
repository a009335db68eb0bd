// Internals shared by the readers and writers: error helpers with file positions, text
// scanning with line numbers, number parsing, the parsed-data record and atomic output.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/errors.hpp"
#include "core/types.hpp"
#include "io/io.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace primrecon::io::detail {

// The bytes of one input and the name used in messages.
struct Source {
  std::string_view data;
  const std::string& name;
  const ReadOptions& options;

  [[noreturn]] void fail_line(std::size_t line, std::string_view what) const {
    throw InputError(fmt::format("{}: line {}: {}", name, line, what));
  }
  [[noreturn]] void fail_offset(std::size_t offset, std::string_view what) const {
    throw InputError(fmt::format("{}: byte offset {}: {}", name, offset, what));
  }
  [[noreturn]] void fail(std::string_view what) const { throw InputError(fmt::format("{}: {}", name, what)); }
};

// What a reader produces before invalid points are dropped and the result is checked.
struct Parsed {
  TriangleMesh mesh;
  std::vector<Edge> edges;
  std::map<std::string, std::vector<int>> edge_labels;
  std::size_t merged_vertices = 0;
};

Parsed read_ply(const Source& src);
Parsed read_xyz(const Source& src);
Parsed read_off(const Source& src);
Parsed read_obj(const Source& src);
Parsed read_stl(const Source& src);

// Rejects a point with a NaN/inf coordinate or normal unless drop_invalid (then it is kept and
// dropped later, with the faces and edges that use it).
inline bool finite(const Vec3& p) { return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z()); }

// Splits text into lines, counting them from 1; strips '\r' of CRLF files.
class LineReader {
 public:
  explicit LineReader(std::string_view data) : data_(data) {}
  bool next(std::string_view& line) {
    if (pos_ >= data_.size()) return false;
    const std::size_t end = data_.find('\n', pos_);
    const std::size_t stop = end == std::string_view::npos ? data_.size() : end;
    line = data_.substr(pos_, stop - pos_);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos_ = stop + 1;
    ++line_;
    return true;
  }
  std::size_t line() const { return line_; }
  std::size_t offset() const { return pos_ > data_.size() ? data_.size() : pos_; }
  std::size_t remaining() const { return data_.size() - offset(); }

 private:
  std::string_view data_;
  std::size_t pos_ = 0;
  std::size_t line_ = 0;
};

inline bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f'; }

// Splits a line into tokens at whitespace (and commas with `commas`), up to `max` tokens;
// returns how many there were (possibly more than max, which are not stored).
inline std::size_t split(std::string_view line, std::string_view* out, std::size_t max, bool commas = false) {
  std::size_t n = 0, i = 0;
  const auto sep = [&](char c) { return is_space(c) || (commas && c == ','); };
  while (i < line.size()) {
    while (i < line.size() && sep(line[i])) ++i;
    if (i >= line.size()) break;
    const std::size_t b = i;
    while (i < line.size() && !sep(line[i])) ++i;
    if (n < max) out[n] = line.substr(b, i - b);
    ++n;
  }
  return n;
}

// The same into a growable vector (polygons of any size).
inline void split(std::string_view line, std::vector<std::string_view>& out, bool commas = false) {
  out.clear();
  std::size_t i = 0;
  const auto sep = [&](char c) { return is_space(c) || (commas && c == ','); };
  while (i < line.size()) {
    while (i < line.size() && sep(line[i])) ++i;
    if (i >= line.size()) break;
    const std::size_t b = i;
    while (i < line.size() && !sep(line[i])) ++i;
    out.push_back(line.substr(b, i - b));
  }
}

// Whitespace-separated tokens across lines, with the line of the last token.
class TokenScanner {
 public:
  explicit TokenScanner(std::string_view data, std::size_t pos = 0, std::size_t line = 1)
      : data_(data), pos_(pos), line_(line) {}
  // False at the end of the data.
  bool next(std::string_view& tok) {
    while (pos_ < data_.size() && is_space(data_[pos_])) {
      if (data_[pos_] == '\n') ++line_;
      ++pos_;
    }
    if (pos_ >= data_.size()) return false;
    const std::size_t b = pos_;
    while (pos_ < data_.size() && !is_space(data_[pos_])) ++pos_;
    tok = data_.substr(b, pos_ - b);
    return true;
  }
  void skip_line() {
    while (pos_ < data_.size() && data_[pos_] != '\n') ++pos_;
  }
  std::size_t line() const { return line_; }

 private:
  std::string_view data_;
  std::size_t pos_;
  std::size_t line_;
};

// Drops everything from a '#' on.
inline std::string_view strip_comment(std::string_view line) {
  const std::size_t h = line.find('#');
  return h == std::string_view::npos ? line : line.substr(0, h);
}

// The whole token must be a number; "nan"/"inf" parse (and are rejected later as invalid points).
template <class Real>
bool parse_number(std::string_view t, Real& v) {
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  if (t.empty()) return false;
  const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
  return r.ec == std::errc() && r.ptr == t.data() + t.size();
}
template <class Int>
bool parse_integer(std::string_view t, Int& v) {
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  if (t.empty()) return false;
  const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
  return r.ec == std::errc() && r.ptr == t.data() + t.size();
}

inline std::string quote(std::string_view token) {
  constexpr std::size_t max = 40;
  std::string s(token.substr(0, max));
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) c = '?';
  return "'" + s + (token.size() > max ? "...'" : "'");
}

// Fan-triangulates a polygon of corner vertex indices.
inline void add_fan(std::vector<Triangle>& faces, const int* corners, std::size_t n) {
  for (std::size_t k = 1; k + 1 < n; ++k) faces.push_back({corners[0], corners[k], corners[k + 1]});
}

// Buffered output to a temporary file beside `path`, renamed over it by commit(). Destroying an
// uncommitted file removes the temporary. UsageError when the directory does not exist or is not
// writable, or the target is not a regular file; InputError for write failures (e.g. disk full).
class AtomicFile {
 public:
  explicit AtomicFile(const std::string& path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  void write(const void* data, std::size_t n) {
    if (used_ + n > buffer_.size()) {
      flush();
      if (n > buffer_.size()) return write_direct(data, n);
    }
    std::memcpy(buffer_.data() + used_, data, n);
    used_ += n;
  }
  void write(std::string_view s) { write(s.data(), s.size()); }
  template <class... Args>
  void print(fmt::format_string<Args...> f, Args&&... args) {
    if (buffer_.size() - used_ < 512) flush();
    // fmt writes straight into the buffer; long lines spill into a string first.
    const auto r = fmt::format_to_n(buffer_.data() + used_, buffer_.size() - used_, f, std::forward<Args>(args)...);
    if (r.size <= buffer_.size() - used_) {
      used_ += r.size;
    } else {
      write(fmt::format(f, std::forward<Args>(args)...));
    }
  }
  template <class T>
  void put(T v) {
    write(&v, sizeof v);
  }
  void commit();

 private:
  void flush();
  void write_direct(const void* data, std::size_t n);
  std::string path_, temp_;
  int fd_ = -1;
  std::vector<char> buffer_;
  std::size_t used_ = 0;
  bool committed_ = false;
};

// What a writer sees: a point cloud, a mesh or a curve network, without copying it.
struct OutputView {
  const std::vector<Vec3>& positions;
  const std::vector<Vec3>& normals;
  const std::vector<Rgb>& colors;
  const std::map<std::string, std::vector<int>>& labels;
  const std::map<std::string, std::vector<double>>& scalars;
  const std::vector<Triangle>* faces = nullptr;
  const std::map<std::string, std::vector<int>>* face_labels = nullptr;
  const std::vector<Edge>* edges = nullptr;
  const std::map<std::string, std::vector<int>>* edge_labels = nullptr;
};

void write_ply(AtomicFile& out, const OutputView& v, const WriteOptions& options);
void write_obj(AtomicFile& out, const OutputView& v);
void write_off(AtomicFile& out, const OutputView& v);
void write_xyz(AtomicFile& out, const OutputView& v);

}  // namespace primrecon::io::detail
