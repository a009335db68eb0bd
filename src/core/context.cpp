// SPDX-License-Identifier: GPL-3.0-or-later
#include "core/context.hpp"

#include "core/errors.hpp"

#include <tbb/task_arena.h>

#include <algorithm>
#include <thread>

namespace primrecon {

Context::Context() = default;
Context::~Context() = default;

void Context::set_threads(int threads) {
  if (threads < 0) throw UsageError("thread count must be 0 (all cores) or positive");
  threads_ = threads;
  arena_.reset();
}

tbb::task_arena& Context::arena() {
  if (!arena_) {
    const int n = threads_ > 0 ? threads_ : int(std::max(1u, std::thread::hardware_concurrency()));
    arena_ = std::make_unique<tbb::task_arena>(n);
  }
  return *arena_;
}

void Context::report(std::string_view stage, double fraction) const {
  if (!on_progress) return;
  bool go_on;
  {
    std::lock_guard lock(progress_mutex_);
    go_on = on_progress(stage, std::clamp(fraction, 0.0, 1.0));
  }
  if (!go_on) throw Cancelled();
}

ProgressScope::ProgressScope(const Context& ctx, std::string stage, std::size_t total)
    : ctx_(ctx), stage_(std::move(stage)), total_(std::max<std::size_t>(total, 1)) {
  ctx_.report(stage_, 0.0);
  next_report_ = std::max<std::size_t>(total_ / 100, 1);
}

ProgressScope::~ProgressScope() = default;

void ProgressScope::advance(std::size_t n) {
  const std::size_t c = count_.fetch_add(n) + n;
  std::size_t next = next_report_.load();
  // One thread wins each 1% step; the others skip the callback.
  while (c >= next && c < total_) {
    if (next_report_.compare_exchange_weak(next, c + std::max<std::size_t>(total_ / 100, 1))) {
      ctx_.report(stage_, double(c) / double(total_));
      break;
    }
  }
}

void ProgressScope::done() {
  if (finished_) return;
  finished_ = true;
  ctx_.report(stage_, 1.0);
}

}  // namespace primrecon
