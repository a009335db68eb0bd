// SPDX-License-Identifier: GPL-3.0-or-later
#include "cli.hpp"

#include "core/errors.hpp"

#include <fmt/format.h>

#include <atomic>
#include <cctype>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <new>
#include <unistd.h>

namespace primrecon::cli {

GlobalOptions& globals() {
  static GlobalOptions g;
  return g;
}

int& exit_status() {
  static int status = 0;
  return status;
}

namespace {

std::string flag_name(const std::string& prefix, std::string_view field) {
  std::string name = prefix.empty() ? std::string(field) : prefix + "-" + std::string(field);
  for (char& c : name)
    if (c == '_') c = '-';
  return "--" + name;
}

// Adds one CLI option per field, bound to the field itself.
class Binder final : public ParamVisitor {
 public:
  Binder(CLI::App* cmd, const std::string& group, const std::string& prefix,
         std::vector<std::pair<std::string, CLI::Option*>>& out)
      : cmd_(cmd), group_(group), prefix_(prefix), out_(out) {}
  void field(std::string_view n, double& v, std::string_view h) override { add(n, v, h); }
  void field(std::string_view n, int& v, std::string_view h) override { add(n, v, h); }
  void field(std::string_view n, std::string& v, std::string_view h) override { add(n, v, h); }
  void field(std::string_view n, bool& v, std::string_view h) override {
    // Booleans take an explicit value so a default of true can be switched off: --flag=false.
    // CLI11 alone reads "2x" as true; only the words below are accepted.
    static const CLI::Validator boolean(
        [](std::string& s) -> std::string {
          std::string l = s;
          for (char& c : l) c = char(std::tolower(static_cast<unsigned char>(c)));
          for (const char* w : {"true", "false", "1", "0", "yes", "no", "on", "off"})
            if (l == w) return {};
          return "'" + s + "' is not a boolean (use true/false, 1/0, yes/no or on/off)";
        },
        "");
    auto* o = cmd_->add_option(flag_name(prefix_, n), v, std::string(h))
                  ->check(boolean)
                  ->capture_default_str()
                  ->group(group_);
    out_.emplace_back(std::string(n), o);
  }

 private:
  template <class T>
  void add(std::string_view n, T& v, std::string_view h) {
    auto* o = cmd_->add_option(flag_name(prefix_, n), v, std::string(h))->capture_default_str()->group(group_);
    out_.emplace_back(std::string(n), o);
  }
  CLI::App* cmd_;
  const std::string group_;  // by value: callers pass a temporary
  const std::string& prefix_;
  std::vector<std::pair<std::string, CLI::Option*>>& out_;
};

std::atomic<bool> interrupted{false};
extern "C" void on_sigint(int) { interrupted = true; }

// Draws a bar on a terminal, or prints a line per 10% otherwise.
class ProgressPrinter {
 public:
  bool update(std::string_view stage, double f) {
    std::lock_guard lock(mutex_);
    if (stage != stage_) {
      if (tty_ && !stage_.empty()) std::fputc('\n', stderr);
      stage_ = std::string(stage);
      last_tenth_ = -1;
      last_draw_ = {};
    }
    if (tty_) {
      const auto now = std::chrono::steady_clock::now();
      if (f < 1.0 && now - last_draw_ < std::chrono::milliseconds(100)) return !interrupted;
      last_draw_ = now;
      const int width = 30, filled = int(f * width);
      std::fprintf(stderr, "\r%-28.28s [%s%s] %3d%%", stage_.c_str(), std::string(std::size_t(filled), '#').c_str(),
                   std::string(std::size_t(width - filled), ' ').c_str(), int(f * 100));
      if (f >= 1.0) {
        std::fputc('\n', stderr);
        stage_.clear();
      }
      std::fflush(stderr);
    } else {
      const int tenth = int(f * 10);
      if (tenth > last_tenth_) {
        last_tenth_ = tenth;
        std::fprintf(stderr, "%s: %d%%\n", stage_.c_str(), tenth * 10);
      }
    }
    return !interrupted;
  }

 private:
  std::mutex mutex_;
  bool tty_ = isatty(fileno(stderr)) != 0;
  std::string stage_;
  int last_tenth_ = -1;
  std::chrono::steady_clock::time_point last_draw_{};
};

}  // namespace

ParamGroup::ParamGroup(CLI::App* cmd, std::string group, std::function<void(ParamVisitor&)> visit, std::string prefix)
    : group_(std::move(group)), visit_(std::move(visit)) {
  Binder b(cmd, group_ + " parameters", prefix, options_);
  visit_(b);
}

void ParamGroup::apply(const nlohmann::json& config) const {
  auto it = config.find(group_);
  if (it == config.end()) return;
  if (!it->is_object()) throw UsageError(fmt::format("config: '{}' must be an object", group_));
  nlohmann::json section = *it;
  for (const auto& [name, option] : options_)
    if (option->count() > 0) section.erase(name);  // the command line wins over the file
  detail::visit_from_json(section, visit_, fmt::format("config {}: {}", globals().config_path, group_));
}

nlohmann::json ParamGroup::to_json() const {
  nlohmann::json out = nlohmann::json::object();
  detail::visit_to_json(out, visit_);
  return out;
}

nlohmann::json load_config(const std::vector<std::string>& known_groups) {
  const std::string& path = globals().config_path;
  if (path.empty()) return nlohmann::json::object();
  std::ifstream in(path);
  if (!in) throw UsageError(fmt::format("{}: cannot open the config file", path));
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw UsageError(fmt::format("{}: invalid JSON at byte {}: {}", path, e.byte, e.what()));
  }
  if (!j.is_object()) throw UsageError(fmt::format("{}: the config must be a JSON object of parameter groups", path));
  for (const auto& [key, value] : j.items()) {
    if (std::find(known_groups.begin(), known_groups.end(), key) == known_groups.end())
      throw UsageError(fmt::format("{}: unknown parameter group '{}' for this command (known: {})", path, key,
                                   fmt::join(known_groups, ", ")));
  }
  return j;
}

void configure_context(Context& ctx) {
  const GlobalOptions& g = globals();
  ctx.set_threads(g.threads);
  ctx.seed = g.seed;
  const bool verbose = g.verbose, quiet = g.quiet;
  ctx.on_log = [verbose, quiet](LogLevel level, std::string_view msg) {
    if (level == LogLevel::debug && !verbose) return;
    if (quiet && level < LogLevel::warning) return;
    static const char* names[] = {"debug", "info", "warning", "error"};
    std::fprintf(stderr, "%s: %.*s\n", names[int(level)], int(msg.size()), msg.data());
  };
  std::signal(SIGINT, on_sigint);
  auto printer = std::make_shared<ProgressPrinter>();
  ctx.on_progress = [printer, quiet](std::string_view stage, double f) {
    if (quiet) return !interrupted;
    return printer->update(stage, f);
  };
}

int run_guarded(const std::function<void()>& body) {
  try {
    body();
    return 0;
  } catch (const Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return int(e.exit_code());
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "error: out of memory\n");
    return int(ExitCode::internal);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "internal error: %s\n", e.what());
    return int(ExitCode::internal);
  }
}

void check_output_directory(const std::string& path) {
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  if (!dir.empty() && !std::filesystem::is_directory(dir))
    throw UsageError(path + ": cannot write: the directory '" + dir.string() + "' does not exist");
}

}  // namespace primrecon::cli
