// SPDX-License-Identifier: GPL-3.0-or-later
#include "core/errors.hpp"
#include "rpd/restricted_power_diagram.hpp"

#include <fmt/format.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <system_error>

namespace primrecon {

void write_cells_obj(const std::string& path, const std::vector<RestrictedCell>& cells) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw InputError(fmt::format("cannot write '{}': cannot create the file", path));
    out << "# restricted power diagram cells: one face per (seed, surface triangle) piece\n";
    std::size_t next = 1;
    int group = -1;
    for (const RestrictedCell& c : cells) {
      if (c.polygon.size() < 3) continue;
      if (c.seed != group) {
        out << "g seed_" << c.seed << '\n';
        group = c.seed;
      }
      for (const Vec3& p : c.polygon) out << fmt::format("v {:.17g} {:.17g} {:.17g}\n", p.x(), p.y(), p.z());
      out << 'f';
      for (std::size_t k = 0; k < c.polygon.size(); ++k) out << ' ' << next + k;
      out << '\n';
      next += c.polygon.size();
    }
    out.flush();
    if (!out) {
      out.close();
      std::remove(tmp.c_str());
      throw InputError(fmt::format("cannot write '{}': write failed (disk full?)", path));
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throw InputError(fmt::format("cannot write '{}': {}", path, ec.message()));
  }
}

std::vector<double> cell_areas(const std::vector<RestrictedCell>& cells, std::size_t seed_count) {
  std::vector<double> area(seed_count, 0.0);
  for (const RestrictedCell& c : cells) {
    if (c.seed < 0 || std::size_t(c.seed) >= seed_count) continue;
    Vec3 sum = Vec3::Zero();
    for (std::size_t k = 1; k + 1 < c.polygon.size(); ++k)
      sum += (c.polygon[k] - c.polygon[0]).cross(c.polygon[k + 1] - c.polygon[0]);
    area[std::size_t(c.seed)] += 0.5 * sum.norm();
  }
  return area;
}

}  // namespace primrecon
