// Parallel loops that honour Context::threads() and stay deterministic: each index is
// processed independently, so results never depend on scheduling.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/context.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <cstddef>

namespace primrecon {

// Calls body(i) for i in [0, n) on the Context's arena.
template <class Body>
void parallel_for(Context& ctx, std::size_t n, const Body& body, std::size_t grain = 256) {
  ctx.arena().execute([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, grain), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t i = r.begin(); i != r.end(); ++i) body(i);
    });
  });
}

}  // namespace primrecon
