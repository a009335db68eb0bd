// SPDX-License-Identifier: GPL-3.0-or-later
#include "rpd/restricted_power_diagram.hpp"

#include "core/errors.hpp"

namespace primrecon {

RpdResult restricted_power_diagram(Context&, const TriangleMesh&, const std::vector<Vec3>&,
                                   const std::vector<double>&, const RpdParams&) {
  throw InternalError("restricted_power_diagram: not implemented yet");
}

void write_cells_obj(const std::string&, const std::vector<RestrictedCell>&) {
  throw InternalError("write_cells_obj: not implemented yet");
}

std::vector<double> cell_areas(const std::vector<RestrictedCell>&, std::size_t seed_count) {
  return std::vector<double>(seed_count, 0.0);
}

}  // namespace primrecon
