// gmsh keeps global state: one GmshSession at a time owns it (a process-wide mutex), with a
// fresh, silent, single-threaded model. gmsh reports errors by throwing std::string;
// gmsh_guard turns those into InputError.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/errors.hpp"

#include <exception>
#include <mutex>
#include <string>
#include <utility>

namespace primrecon::synth {

class GmshSession {
 public:
  GmshSession();
  ~GmshSession();
  GmshSession(const GmshSession&) = delete;
  GmshSession& operator=(const GmshSession&) = delete;

 private:
  std::unique_lock<std::mutex> lock_;
};

// Runs f, rethrowing gmsh's failures as InputError prefixed by `what`.
template <class F>
auto gmsh_guard(const std::string& what, F&& f) -> decltype(f()) {
  try {
    return std::forward<F>(f)();
  } catch (const primrecon::Error&) {
    throw;
  } catch (const std::string& e) {
    throw InputError(what + ": " + e);
  } catch (const std::exception& e) {
    throw InputError(what + ": " + e.what());
  }
}

}  // namespace primrecon::synth
