// The one Context every stage takes: logging, progress with cancellation, seed, thread count.
// The library prints nothing itself; a front end installs the sinks it wants.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>

#include <fmt/format.h>

#include <tbb/task_arena.h>

namespace primrecon {

enum class LogLevel { debug, info, warning, error };

// Receives (stage, fraction in [0,1]); returns false to cancel the running stage.
using ProgressCallback = std::function<bool(std::string_view stage, double fraction)>;
using LogCallback = std::function<void(LogLevel, std::string_view message)>;

class Context {
 public:
  Context();
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  // Seed of every random choice a stage makes (default 1). The same seed gives the same output
  // whatever the thread count.
  std::uint64_t seed = 1;

  LogCallback on_log;            // empty: logs are dropped
  ProgressCallback on_progress;  // empty: no progress, no cancellation

  // Worker threads for parallel loops; 0 = all hardware threads (default 0).
  void set_threads(int threads);
  int threads() const { return threads_; }
  tbb::task_arena& arena();

  template <class... Args>
  void log(LogLevel level, fmt::format_string<Args...> f, Args&&... args) const {
    if (on_log) on_log(level, fmt::format(f, std::forward<Args>(args)...));
  }
  template <class... Args>
  void info(fmt::format_string<Args...> f, Args&&... args) const {
    log(LogLevel::info, f, std::forward<Args>(args)...);
  }
  template <class... Args>
  void warn(fmt::format_string<Args...> f, Args&&... args) const {
    log(LogLevel::warning, f, std::forward<Args>(args)...);
  }
  template <class... Args>
  void debug(fmt::format_string<Args...> f, Args&&... args) const {
    log(LogLevel::debug, f, std::forward<Args>(args)...);
  }

  // Reports progress; throws Cancelled when the callback returns false. Thread-safe.
  void report(std::string_view stage, double fraction) const;

 private:
  int threads_ = 0;
  std::unique_ptr<tbb::task_arena> arena_;
  mutable std::mutex progress_mutex_;
};

// Counts work items of one stage and reports to the Context about every 1%, from any thread.
class ProgressScope {
 public:
  ProgressScope(const Context& ctx, std::string stage, std::size_t total);
  ~ProgressScope();
  void advance(std::size_t n = 1);
  void done();

 private:
  const Context& ctx_;
  std::string stage_;
  std::size_t total_;
  std::atomic<std::size_t> count_{0};
  std::atomic<std::size_t> next_report_{0};
  bool finished_ = false;
};

}  // namespace primrecon
