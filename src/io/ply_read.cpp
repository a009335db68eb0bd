// PLY reader: ascii and binary (either endianness), any scalar type, vertex/face/edge elements,
// other elements skipped. Binary bodies are decoded straight from the bytes with memcpy.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "io/io_detail.hpp"

#include <algorithm>
#include <bit>
#include <limits>
#include <type_traits>

namespace primrecon::io::detail {

namespace {

enum class Type : std::uint8_t { i8, u8, i16, u16, i32, u32, f32, f64 };

bool type_from_name(std::string_view s, Type& t) {
  static const std::pair<std::string_view, Type> names[] = {
      {"char", Type::i8},   {"int8", Type::i8},     {"uchar", Type::u8},  {"uint8", Type::u8},
      {"short", Type::i16}, {"int16", Type::i16},   {"ushort", Type::u16}, {"uint16", Type::u16},
      {"int", Type::i32},   {"int32", Type::i32},   {"uint", Type::u32},  {"uint32", Type::u32},
      {"float", Type::f32}, {"float32", Type::f32}, {"double", Type::f64}, {"float64", Type::f64}};
  for (const auto& [n, v] : names)
    if (n == s) {
      t = v;
      return true;
    }
  return false;
}

std::size_t type_size(Type t) {
  switch (t) {
    case Type::i8: case Type::u8: return 1;
    case Type::i16: case Type::u16: return 2;
    case Type::i32: case Type::u32: case Type::f32: return 4;
    case Type::f64: return 8;
  }
  return 0;
}

bool is_integer(Type t) { return t != Type::f32 && t != Type::f64; }

template <class T>
T load_as(const char* p, bool swap) {
  using U = std::conditional_t<sizeof(T) == 1, std::uint8_t,
                               std::conditional_t<sizeof(T) == 2, std::uint16_t,
                                                  std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>>>;
  U u;
  std::memcpy(&u, p, sizeof u);
  if constexpr (sizeof(T) == 2) {
    if (swap) u = U((u >> 8) | (u << 8));
  } else if constexpr (sizeof(T) == 4) {
    if (swap) u = __builtin_bswap32(u);
  } else if constexpr (sizeof(T) == 8) {
    if (swap) u = __builtin_bswap64(u);
  }
  return std::bit_cast<T>(u);
}

double load(const char* p, Type t, bool swap) {
  switch (t) {
    case Type::i8: return load_as<std::int8_t>(p, swap);
    case Type::u8: return load_as<std::uint8_t>(p, swap);
    case Type::i16: return load_as<std::int16_t>(p, swap);
    case Type::u16: return load_as<std::uint16_t>(p, swap);
    case Type::i32: return load_as<std::int32_t>(p, swap);
    case Type::u32: return load_as<std::uint32_t>(p, swap);
    case Type::f32: return load_as<float>(p, swap);
    case Type::f64: return load_as<double>(p, swap);
  }
  return 0;
}

struct Property {
  std::string name;
  Type type = Type::f32;
  bool list = false;
  Type count_type = Type::u8;
};

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> props;
  std::size_t line = 0;
  bool fixed_size() const {
    return std::none_of(props.begin(), props.end(), [](const Property& p) { return p.list; });
  }
  std::size_t min_size() const {
    std::size_t s = 0;
    for (const Property& p : props) s += p.list ? type_size(p.count_type) : type_size(p.type);
    return s;
  }
};

enum class Encoding { ascii, little, big };

// Where each decoded property value goes.
enum class Sink : std::uint8_t { skip, position, normal, color, label, scalar, corners, edge_end };
struct Target {
  Sink sink = Sink::skip;
  int component = 0;          // x/y/z, r/g/b, edge end 0/1
  std::vector<int>* ints = nullptr;
  std::vector<double>* doubles = nullptr;
};

int clamp_int(double v) {
  if (!(v > double(std::numeric_limits<int>::min()))) return std::numeric_limits<int>::min();
  if (v >= double(std::numeric_limits<int>::max())) return std::numeric_limits<int>::max();
  return int(v);
}

constexpr std::uint64_t max_elements = std::uint64_t(std::numeric_limits<int>::max());

// Decodes one body in the given encoding; `at` is the current byte offset (binary) and the
// token scanner keeps line numbers (ascii).
class Body {
 public:
  Body(const Source& src, std::size_t start, Encoding enc, std::size_t first_line)
      : src_(src), pos_(start), enc_(enc), line_(first_line) {}

  bool ascii() const { return enc_ == Encoding::ascii; }
  std::size_t offset() const { return pos_; }
  std::size_t line() const { return line_; }
  std::size_t remaining() const { return src_.data.size() - pos_; }

  [[noreturn]] void fail(std::string_view what) const {
    if (ascii()) src_.fail_line(line_, what);
    src_.fail_offset(pos_, what);
  }

  // Next value of type t (ascii: next token), or fails naming `what` as the element being read.
  double value(Type t, const std::string& what) {
    if (ascii()) {
      const std::string_view tok = token(what);
      double v;
      float f;
      // A float property's text is the shortest form of a float: parsing it as a double would
      // give a different value.
      const bool ok = t == Type::f32 ? parse_number(tok, f) : parse_number(tok, v);
      if (!ok) fail(fmt::format("{} is not a number (in {})", quote(tok), what));
      if (t == Type::f32) v = f;
      if (is_integer(t) && v != std::floor(v)) fail(fmt::format("{} is not an integer (in {})", quote(tok), what));
      return v;
    }
    const std::size_t n = type_size(t);
    if (remaining() < n) fail(fmt::format("the file ends inside {} (truncated?)", what));
    const double v = load(src_.data.data() + pos_, t, enc_ == Encoding::big);
    pos_ += n;
    return v;
  }

  // Fixed-size binary records: bounds checked once for the whole element.
  const char* take(std::size_t n) {
    const char* p = src_.data.data() + pos_;
    pos_ += n;
    return p;
  }
  bool big() const { return enc_ == Encoding::big; }

  // A list length read as `c`; more items than bytes left is a lie caught before looping.
  std::size_t list_length(double c, Type item, std::string_view what) {
    const double room = ascii() ? double(remaining()) : double(remaining()) / double(type_size(item));
    if (!(c >= 0) || c > room) fail(fmt::format("bad list length {} in {} (truncated?)", c, what));
    return std::size_t(c);
  }

  // After the last element: anything but whitespace means the header's counts are too small.
  void expect_end() {
    if (ascii()) {
      skip_space();
      if (pos_ < src_.data.size()) fail("more data than the header declares (its element counts are too small?)");
      return;
    }
    for (std::size_t i = pos_; i < src_.data.size(); ++i) {
      const char c = src_.data[i];
      if (!is_space(c) && c != '\0') {
        pos_ = i;
        fail(fmt::format("{} bytes of data after the last element the header declares (its element counts are too "
                         "small?)",
                         src_.data.size() - i));
      }
    }
  }

 private:
  void skip_space() {
    const std::string_view d = src_.data;
    while (pos_ < d.size()) {
      const char c = d[pos_];
      if (c == '\n') ++line_;
      else if (!is_space(c)) break;
      ++pos_;
    }
  }
  std::string_view token(const std::string& what) {
    skip_space();
    const std::string_view d = src_.data;
    if (pos_ >= d.size()) fail(fmt::format("the file ends inside {} (truncated, or the header's counts are too large?)", what));
    const std::size_t b = pos_;
    while (pos_ < d.size() && !is_space(d[pos_])) ++pos_;
    return d.substr(b, pos_ - b);
  }

  const Source& src_;
  std::size_t pos_;
  Encoding enc_;
  std::size_t line_;
};

struct Header {
  Encoding encoding = Encoding::ascii;
  std::vector<Element> elements;
  std::size_t body_offset = 0;
  std::size_t body_line = 0;
};

Header parse_header(const Source& src) {
  Header h;
  LineReader lines(src.data);
  std::string_view line;
  if (!lines.next(line) || line != "ply") src.fail_line(1, "not a PLY file (the first line must be 'ply')");
  bool have_format = false;
  for (;;) {
    if (!lines.next(line)) src.fail_line(lines.line(), "the header has no 'end_header' line (truncated?)");
    std::string_view tok[6];
    const std::size_t n = split(line, tok, 6);
    if (n == 0) continue;
    const auto bad = [&](std::string_view why) { src.fail_line(lines.line(), why); };
    if (tok[0] == "comment" || tok[0] == "obj_info") continue;
    if (tok[0] == "end_header") break;
    if (tok[0] == "format") {
      if (n != 3) bad("expected 'format <ascii|binary_little_endian|binary_big_endian> 1.0'");
      if (tok[1] == "ascii") h.encoding = Encoding::ascii;
      else if (tok[1] == "binary_little_endian") h.encoding = Encoding::little;
      else if (tok[1] == "binary_big_endian") h.encoding = Encoding::big;
      else bad(fmt::format("unknown PLY format {}", quote(tok[1])));
      have_format = true;
    } else if (tok[0] == "element") {
      Element e;
      if (n != 3 || !parse_integer(tok[2], e.count)) bad("expected 'element <name> <count>'");
      if (e.count > max_elements) bad(fmt::format("element '{}' has {} entries, more than primrecon supports", tok[1], e.count));
      e.name = std::string(tok[1]);
      e.line = lines.line();
      h.elements.push_back(std::move(e));
    } else if (tok[0] == "property") {
      if (h.elements.empty()) bad("'property' before any 'element'");
      Property p;
      if (n >= 2 && tok[1] == "list") {
        if (n != 5 || !type_from_name(tok[2], p.count_type) || !type_from_name(tok[3], p.type))
          bad("expected 'property list <count type> <item type> <name>' with PLY scalar types");
        if (!is_integer(p.count_type)) bad("a list's count type must be an integer type");
        p.list = true;
        p.name = std::string(tok[4]);
      } else {
        if (n != 3 || !type_from_name(tok[1], p.type))
          bad(n == 3 ? fmt::format("unknown property type {}", quote(tok[1])) : "expected 'property <type> <name>'");
        p.name = std::string(tok[2]);
      }
      h.elements.back().props.push_back(std::move(p));
    } else {
      bad(fmt::format("unknown header keyword {}", quote(tok[0])));
    }
  }
  if (!have_format) src.fail_line(lines.line(), "the header has no 'format' line");
  h.body_offset = lines.offset();
  h.body_line = lines.line() + 1;
  return h;
}

const Element* find_element(const Header& h, std::string_view name) {
  for (const Element& e : h.elements)
    if (e.name == name) return &e;
  return nullptr;
}

// Maps the vertex element's properties to the mesh arrays.
std::vector<Target> vertex_targets(const Source& src, const Element& e, TriangleMesh& m) {
  const auto index_of = [&](std::string_view n) -> int {
    for (std::size_t i = 0; i < e.props.size(); ++i)
      if (!e.props[i].list && e.props[i].name == n) return int(i);
    return -1;
  };
  const bool normals = index_of("nx") >= 0 && index_of("ny") >= 0 && index_of("nz") >= 0;
  const bool colors = index_of("red") >= 0 && index_of("green") >= 0 && index_of("blue") >= 0;
  if (index_of("x") < 0 || index_of("y") < 0 || index_of("z") < 0)
    src.fail_line(e.line, "the vertex element lacks one of the properties x, y, z");
  std::vector<Target> t(e.props.size());
  for (std::size_t i = 0; i < e.props.size(); ++i) {
    const Property& p = e.props[i];
    if (p.list) continue;
    static constexpr std::string_view xyz[] = {"x", "y", "z"}, nxyz[] = {"nx", "ny", "nz"},
                                      rgb[] = {"red", "green", "blue"};
    bool done = false;
    for (int c = 0; c < 3 && !done; ++c) {
      if (p.name == xyz[c]) t[i] = {Sink::position, c}, done = true;
      else if (normals && p.name == nxyz[c]) t[i] = {Sink::normal, c}, done = true;
      else if (colors && p.name == rgb[c]) t[i] = {Sink::color, c}, done = true;
    }
    if (done) continue;
    if (is_integer(p.type)) t[i] = {Sink::label, 0, &m.vertex_labels[p.name]};
    else t[i] = {Sink::scalar, 0, nullptr, &m.vertex_scalars[p.name]};
  }
  const std::size_t n = std::size_t(e.count);
  m.vertices.resize(n);
  if (normals) m.vertex_normals.resize(n);
  if (colors) m.vertex_colors.resize(n);
  for (auto& [name, v] : m.vertex_labels) v.resize(n);
  for (auto& [name, v] : m.vertex_scalars) v.resize(n);
  return t;
}

std::uint8_t to_channel(double v, Type t) {
  if (!is_integer(t)) v *= 255.0;  // float colours are in [0, 1]
  if (!(v > 0)) return 0;
  return v >= 255 ? 255 : std::uint8_t(std::lround(v));
}

void store_vertex(const Target& t, std::size_t i, double v, Type type, TriangleMesh& m) {
  switch (t.sink) {
    case Sink::position: m.vertices[i][t.component] = v; break;
    case Sink::normal: m.vertex_normals[i][t.component] = v; break;
    case Sink::color: m.vertex_colors[i][std::size_t(t.component)] = to_channel(v, type); break;
    case Sink::label: (*t.ints)[i] = clamp_int(v); break;
    case Sink::scalar: (*t.doubles)[i] = v; break;
    default: break;
  }
}

template <class T>
void decode_uniform(const char* base, std::size_t n, const std::vector<Target>& targets, TriangleMesh& m) {
  const std::size_t k = targets.size();
  for (std::size_t i = 0; i < n; ++i) {
    const char* rec = base + i * k * sizeof(T);
    for (std::size_t j = 0; j < k; ++j) {
      T v;
      std::memcpy(&v, rec + j * sizeof(T), sizeof(T));
      const Target& t = targets[j];
      if (t.sink == Sink::position) m.vertices[i][t.component] = double(v);
      else if (t.sink == Sink::normal) m.vertex_normals[i][t.component] = double(v);
      else store_vertex(t, i, double(v), std::is_same_v<T, float> ? Type::f32 : Type::f64, m);
    }
  }
}

void check_vertex(Body& body, const Source& src, const TriangleMesh& m, std::size_t i, std::size_t record_start) {
  if (src.options.drop_invalid) return;
  const bool bad_pos = !finite(m.vertices[i]);
  if (!bad_pos && (m.vertex_normals.empty() || finite(m.vertex_normals[i]))) return;
  const std::string what = fmt::format("vertex {} has a NaN or infinite {} (use --drop-invalid to drop such points)", i,
                                       bad_pos ? "coordinate" : "normal");
  if (body.ascii()) src.fail_line(body.line(), what);
  src.fail_offset(record_start, what);
}

void read_vertices(Body& body, const Source& src, const Element& e, TriangleMesh& m) {
  const std::vector<Target> targets = vertex_targets(src, e, m);
  const std::string what = "the vertex element";
  const std::size_t n = std::size_t(e.count);
  if (!body.ascii() && e.fixed_size()) {
    // The hot path of big binary files: one bounds check, then plain loads.
    std::vector<std::size_t> offset(e.props.size());
    std::size_t stride = 0;
    for (std::size_t k = 0; k < e.props.size(); ++k) offset[k] = stride, stride += type_size(e.props[k].type);
    const std::size_t start = body.offset();
    const char* base = body.take(stride * n);
    const bool swap = body.big();
    const Type t0 = e.props[0].type;
    const bool uniform = std::all_of(e.props.begin(), e.props.end(), [&](const Property& p) { return p.type == t0; });
    if (uniform && !swap && (t0 == Type::f64 || t0 == Type::f32)) {
      // The usual layout (all double or all float, little-endian): loads the compiler can inline.
      if (t0 == Type::f64) decode_uniform<double>(base, n, targets, m);
      else decode_uniform<float>(base, n, targets, m);
      for (std::size_t i = 0; i < n; ++i) check_vertex(body, src, m, i, start + i * stride);
      return;
    }
    for (std::size_t i = 0; i < n; ++i) {
      const char* rec = base + i * stride;
      for (std::size_t k = 0; k < e.props.size(); ++k)
        store_vertex(targets[k], i, load(rec + offset[k], e.props[k].type, swap), e.props[k].type, m);
      check_vertex(body, src, m, i, start + i * stride);
    }
    return;
  }
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t start = body.offset();
    for (std::size_t k = 0; k < e.props.size(); ++k) {
      const Property& p = e.props[k];
      if (p.list) {
        const std::size_t c = body.list_length(body.value(p.count_type, what), p.type, what);
        for (std::size_t j = 0; j < c; ++j) body.value(p.type, what);
      } else {
        store_vertex(targets[k], i, body.value(p.type, what), p.type, m);
      }
    }
    check_vertex(body, src, m, i, start);
  }
}

int vertex_index(Body& body, double v, std::size_t vertex_count, std::string_view what, std::size_t i) {
  if (!(v >= 0) || v >= double(vertex_count))
    body.fail(fmt::format("{} {} uses vertex {}, out of range (the file has {} vertices)", what, i, v, vertex_count));
  return int(v);
}

void read_faces(Body& body, const Element& e, std::size_t vertex_count, TriangleMesh& m) {
  int corners_prop = -1;
  for (std::size_t k = 0; k < e.props.size(); ++k)
    if (e.props[k].list && (e.props[k].name == "vertex_indices" || e.props[k].name == "vertex_index"))
      corners_prop = int(k);
  if (corners_prop < 0 && e.count > 0) body.fail("the face element has no 'vertex_indices' list property");
  std::vector<std::vector<int>*> labels(e.props.size(), nullptr);
  for (std::size_t k = 0; k < e.props.size(); ++k)
    if (!e.props[k].list && is_integer(e.props[k].type)) labels[k] = &m.face_labels[e.props[k].name];
  m.faces.reserve(std::size_t(e.count));
  const std::string what = "the face element";
  std::vector<int> corners;
  std::vector<int> values(e.props.size(), 0);
  for (std::size_t i = 0; i < std::size_t(e.count); ++i) {
    for (std::size_t k = 0; k < e.props.size(); ++k) {
      const Property& p = e.props[k];
      if (!p.list) {
        values[k] = clamp_int(body.value(p.type, what));
        continue;
      }
      const std::size_t count = body.list_length(body.value(p.count_type, what), p.type, what);
      if (int(k) != corners_prop) {
        for (std::size_t j = 0; j < count; ++j) body.value(p.type, what);
        continue;
      }
      if (count < 3) body.fail(fmt::format("face {} has {} vertices; a face needs at least 3", i, count));
      corners.resize(count);
      for (std::size_t j = 0; j < count; ++j) corners[j] = vertex_index(body, body.value(p.type, what), vertex_count, "face", i);
      add_fan(m.faces, corners.data(), count);
    }
    for (std::size_t k = 0; k < e.props.size(); ++k)
      if (labels[k]) labels[k]->resize(m.faces.size(), values[k]);
  }
}

void read_edges(Body& body, const Element& e, std::size_t vertex_count, Parsed& out) {
  int ends[2] = {-1, -1};
  std::vector<std::vector<int>*> labels(e.props.size(), nullptr);
  for (std::size_t k = 0; k < e.props.size(); ++k) {
    const Property& p = e.props[k];
    if (p.list) continue;
    if (p.name == "vertex1") ends[0] = int(k);
    else if (p.name == "vertex2") ends[1] = int(k);
    else if (is_integer(p.type)) labels[k] = &out.edge_labels[p.name];
  }
  if ((ends[0] < 0 || ends[1] < 0) && e.count > 0) body.fail("the edge element lacks 'vertex1' or 'vertex2'");
  out.edges.resize(std::size_t(e.count));
  for (auto& [name, v] : out.edge_labels) v.resize(std::size_t(e.count));
  const std::string what = "the edge element";
  for (std::size_t i = 0; i < std::size_t(e.count); ++i) {
    for (std::size_t k = 0; k < e.props.size(); ++k) {
      const Property& p = e.props[k];
      if (p.list) {
        const std::size_t c = body.list_length(body.value(p.count_type, what), p.type, what);
        for (std::size_t j = 0; j < c; ++j) body.value(p.type, what);
        continue;
      }
      const double v = body.value(p.type, what);
      if (int(k) == ends[0] || int(k) == ends[1])
        out.edges[i][int(k) == ends[0] ? 0 : 1] = vertex_index(body, v, vertex_count, "edge", i);
      else if (labels[k]) (*labels[k])[i] = clamp_int(v);
    }
  }
}

void skip_element(Body& body, const Element& e) {
  const std::string what = fmt::format("the '{}' element", e.name);
  if (!body.ascii() && e.fixed_size()) {
    body.take(e.min_size() * std::size_t(e.count));  // size checked by the caller
    return;
  }
  for (std::size_t i = 0; i < std::size_t(e.count); ++i)
    for (const Property& p : e.props) {
      if (!p.list) {
        body.value(p.type, what);
        continue;
      }
      const std::size_t c = body.list_length(body.value(p.count_type, what), p.type, what);
      for (std::size_t j = 0; j < c; ++j) body.value(p.type, what);
    }
}

// A header that promises more data than the file holds fails here, before anything is allocated.
void check_room(Body& body, const Element& e) {
  const std::size_t rest = body.remaining();
  if (body.ascii()) {
    // Every value takes at least one character and one separator.
    const std::size_t values = std::max<std::size_t>(1, e.props.size());
    if (e.count > 0 && std::size_t(e.count) > (rest + 1) / (2 * values))
      body.fail(fmt::format("the header declares {} '{}' entries but only {} bytes remain (truncated, or the count "
                            "is wrong?)",
                            e.count, e.name, rest));
    return;
  }
  const std::size_t need = e.min_size();
  if (need > 0 && std::size_t(e.count) > rest / need)
    body.fail(fmt::format("the header declares {} '{}' entries of at least {} bytes but only {} bytes remain "
                          "(truncated, or the count is wrong?)",
                          e.count, e.name, need, rest));
}

}  // namespace

Parsed read_ply(const Source& src) {
  const Header h = parse_header(src);
  const Element* vertex = find_element(h, "vertex");
  if (!vertex) src.fail("the PLY header declares no 'vertex' element");
  Parsed out;
  Body body(src, h.body_offset, h.encoding, h.body_line);
  for (const Element& e : h.elements) {
    check_room(body, e);
    if (&e == vertex) read_vertices(body, src, e, out.mesh);
    else if (e.name == "face") read_faces(body, e, std::size_t(vertex->count), out.mesh);
    else if (e.name == "edge") read_edges(body, e, std::size_t(vertex->count), out);
    else skip_element(body, e);
  }
  body.expect_end();
  return out;
}

}  // namespace primrecon::io::detail
