// Reflection for the stages' Params structs. Each Params struct lists its fields once, in
// `void visit(ParamVisitor&)`; that one list drives the CLI flags, the JSON config and the
// parameters echoed into reports, so the three cannot disagree.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <nlohmann/json.hpp>

#include <functional>
#include <string>
#include <string_view>

namespace primrecon {

class ParamVisitor {
 public:
  virtual ~ParamVisitor() = default;
  // `help` says what the field is and its unit; the default is the field's current value.
  virtual void field(std::string_view name, double& value, std::string_view help) = 0;
  virtual void field(std::string_view name, int& value, std::string_view help) = 0;
  virtual void field(std::string_view name, bool& value, std::string_view help) = 0;
  virtual void field(std::string_view name, std::string& value, std::string_view help) = 0;
};

// Writes every field of `params` into a JSON object.
template <class Params>
nlohmann::json params_to_json(Params params);  // by value: visit() needs a mutable object

// Sets the fields named in `j` (an object); throws UsageError naming an unknown key or a value
// of the wrong type, prefixed with `where` (e.g. "config.json: poisson").
template <class Params>
void params_from_json(const nlohmann::json& j, Params& params, std::string_view where);

namespace detail {
void visit_to_json(nlohmann::json& out, const std::function<void(ParamVisitor&)>& visit);
void visit_from_json(const nlohmann::json& in, const std::function<void(ParamVisitor&)>& visit,
                     std::string_view where);
}  // namespace detail


template <class Params>
nlohmann::json params_to_json(Params params) {
  nlohmann::json out = nlohmann::json::object();
  detail::visit_to_json(out, [&](ParamVisitor& v) { params.visit(v); });
  return out;
}

template <class Params>
void params_from_json(const nlohmann::json& j, Params& params, std::string_view where) {
  detail::visit_from_json(j, [&](ParamVisitor& v) { params.visit(v); }, where);
}

}  // namespace primrecon
