// primitives.json (ground-truth folder and stage 2 output): {"primitives": [{"id", "type",
// "origin", "axis", "radius", "angle", ...}]} with the conventions of primitives/primitive.hpp.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "primitives/primitive.hpp"

#include <nlohmann/json.hpp>

#include <map>
#include <string>

namespace primrecon {

// Primitives by id. Entries of a type we do not model (torus, bspline, other) are skipped.
// Throws InputError naming `where` and the entry for a malformed one (missing field, zero axis,
// non-positive radius, cone angle outside (0, π/2), duplicate id).
std::map<int, Primitive> parse_primitives_json(const nlohmann::json& j, const std::string& where);
// Reads the file; InputError when it cannot be opened or is not valid JSON.
std::map<int, Primitive> read_primitives_json(const std::string& path);

}  // namespace primrecon
