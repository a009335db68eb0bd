// SPDX-License-Identifier: GPL-3.0-or-later
// libFuzzer target for one reader (PRIMRECON_FUZZ_FORMAT): any bytes must give a consistent mesh
// or an InputError, never a crash, a hang, another exception or an absurd allocation.
#include "core/errors.hpp"
#include "io/io.hpp"

#include <cstdint>
#include <string_view>

using namespace primrecon;

namespace {

void check(const TriangleMesh& m) {
  m.check_consistent();
  if (m.vertices.empty()) __builtin_trap();
  for (const Triangle& t : m.faces)
    for (int c : t)
      if (c < 0 || std::size_t(c) >= m.vertices.size()) __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  constexpr io::Format format = io::Format::PRIMRECON_FUZZ_FORMAT;
  for (const bool drop : {false, true}) {
    io::ReadOptions options;
    options.drop_invalid = drop;
    try {
      check(io::read_mesh_from_memory(bytes, format, "fuzz-input", options));
    } catch (const InputError&) {
    }
    if constexpr (format == io::Format::ply || format == io::Format::obj) {
      try {
        const CurveNetwork c = io::read_curves_from_memory(bytes, format, "fuzz-input", options);
        for (const Edge& e : c.edges)
          for (int v : e)
            if (v < 0 || std::size_t(v) >= c.vertices.size()) __builtin_trap();
      } catch (const InputError&) {
      }
    }
  }
  return 0;
}
