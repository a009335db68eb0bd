// SPDX-License-Identifier: GPL-3.0-or-later
#include "core/params.hpp"

#include "core/errors.hpp"

#include <fmt/format.h>

#include <set>

namespace primrecon::detail {

namespace {

class ToJson final : public ParamVisitor {
 public:
  explicit ToJson(nlohmann::json& out) : out_(out) {}
  void field(std::string_view n, double& v, std::string_view) override { out_[std::string(n)] = v; }
  void field(std::string_view n, int& v, std::string_view) override { out_[std::string(n)] = v; }
  void field(std::string_view n, bool& v, std::string_view) override { out_[std::string(n)] = v; }
  void field(std::string_view n, std::string& v, std::string_view) override { out_[std::string(n)] = v; }

 private:
  nlohmann::json& out_;
};

class FromJson final : public ParamVisitor {
 public:
  FromJson(const nlohmann::json& in, std::string_view where) : in_(in), where_(where) {}
  void field(std::string_view n, double& v, std::string_view) override {
    if (const auto* j = find(n)) {
      if (!j->is_number()) fail(n, "a number");
      v = j->get<double>();
    }
  }
  void field(std::string_view n, int& v, std::string_view) override {
    if (const auto* j = find(n)) {
      if (!j->is_number_integer()) fail(n, "an integer");
      v = j->get<int>();
    }
  }
  void field(std::string_view n, bool& v, std::string_view) override {
    if (const auto* j = find(n)) {
      if (!j->is_boolean()) fail(n, "true or false");
      v = j->get<bool>();
    }
  }
  void field(std::string_view n, std::string& v, std::string_view) override {
    if (const auto* j = find(n)) {
      if (!j->is_string()) fail(n, "a string");
      v = j->get<std::string>();
    }
  }
  std::set<std::string> seen;

 private:
  const nlohmann::json* find(std::string_view n) {
    seen.insert(std::string(n));
    auto it = in_.find(std::string(n));
    return it == in_.end() ? nullptr : &*it;
  }
  [[noreturn]] void fail(std::string_view n, const char* expected) {
    throw UsageError(fmt::format("{}: '{}' must be {}", where_, n, expected));
  }
  const nlohmann::json& in_;
  std::string_view where_;
};

}  // namespace

void visit_to_json(nlohmann::json& out, const std::function<void(ParamVisitor&)>& visit) {
  ToJson v(out);
  visit(v);
}

void visit_from_json(const nlohmann::json& in, const std::function<void(ParamVisitor&)>& visit,
                     std::string_view where) {
  if (!in.is_object()) throw UsageError(fmt::format("{}: expected a JSON object", where));
  FromJson v(in, where);
  visit(v);
  for (const auto& [key, value] : in.items())
    if (!v.seen.count(key)) throw UsageError(fmt::format("{}: unknown parameter '{}'", where, key));
}

}  // namespace primrecon::detail
