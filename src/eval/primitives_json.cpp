// SPDX-License-Identifier: GPL-3.0-or-later
#include "eval/primitives_json.hpp"

#include "core/errors.hpp"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <numbers>

namespace primrecon {

namespace {

Vec3 vec3(const nlohmann::json& e, const char* key, const std::string& where) {
  const auto it = e.find(key);
  if (it == e.end() || !it->is_array() || it->size() != 3)
    throw InputError(fmt::format("{}: field '{}' must be an array of 3 numbers", where, key));
  Vec3 v;
  for (int k = 0; k < 3; ++k) {
    if (!(*it)[std::size_t(k)].is_number()) throw InputError(fmt::format("{}: field '{}' must hold numbers", where, key));
    v[k] = (*it)[std::size_t(k)].get<double>();
  }
  if (!v.allFinite()) throw InputError(fmt::format("{}: field '{}' is not finite", where, key));
  return v;
}

double number(const nlohmann::json& e, const char* key, const std::string& where) {
  const auto it = e.find(key);
  if (it == e.end() || !it->is_number()) throw InputError(fmt::format("{}: field '{}' must be a number", where, key));
  return it->get<double>();
}

}  // namespace

std::map<int, Primitive> parse_primitives_json(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object() || !j.contains("primitives") || !j["primitives"].is_array())
    throw InputError(fmt::format("{}: expected an object with an array \"primitives\"", where));
  std::map<int, Primitive> out;
  std::size_t index = 0;
  for (const auto& e : j["primitives"]) {
    const std::string at = fmt::format("{}: primitives[{}]", where, index++);
    if (!e.is_object() || !e.contains("id") || !e["id"].is_number_integer() || !e.contains("type") ||
        !e["type"].is_string())
      throw InputError(fmt::format("{}: each primitive needs an integer \"id\" and a string \"type\"", at));
    const std::string type = e["type"].get<std::string>();
    if (type == "torus" || type == "bspline" || type == "other") continue;
    Primitive p;
    try {
      p.type = primitive_type_from_string(type);
    } catch (const UsageError&) {
      throw InputError(fmt::format("{}: unknown type '{}' (expected plane, sphere, cylinder, cone, torus, bspline, other)",
                                   at, type));
    }
    p.origin = vec3(e, "origin", at);
    if (p.type != PrimitiveType::sphere) {
      p.axis = vec3(e, "axis", at);
      if (!(p.axis.norm() > 0.0)) throw InputError(fmt::format("{}: the axis is zero", at));
      p.axis.normalize();
    }
    if (p.type == PrimitiveType::sphere || p.type == PrimitiveType::cylinder) {
      p.radius = number(e, "radius", at);
      if (!(p.radius > 0.0) || !std::isfinite(p.radius)) throw InputError(fmt::format("{}: radius must be > 0", at));
    }
    if (p.type == PrimitiveType::cone) {
      p.angle = number(e, "angle", at);
      if (!(p.angle > 0.0 && p.angle < std::numbers::pi / 2))
        throw InputError(fmt::format("{}: cone half-angle must be in (0, pi/2) radians (got {})", at, p.angle));
    }
    const int id = e["id"].get<int>();
    if (!out.emplace(id, p).second) throw InputError(fmt::format("{}: duplicate id {}", at, id));
  }
  return out;
}

std::map<int, Primitive> read_primitives_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(fmt::format("{}: cannot open the primitives file", path));
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(fmt::format("{}: invalid JSON at byte {}", path, e.byte));
  }
  return parse_primitives_json(j, path);
}

}  // namespace primrecon
