// Exceptions carry a message a user can act on; each class maps to one CLI exit code.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <stdexcept>
#include <string>

namespace primrecon {

// Documented CLI exit codes (README, "Exit codes").
enum class ExitCode : int { ok = 0, usage = 2, bad_input = 3, internal = 4, cancelled = 5 };

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
  virtual ExitCode exit_code() const { return ExitCode::internal; }
};

// Invalid arguments or parameters given by the caller.
class UsageError : public Error {
 public:
  using Error::Error;
  ExitCode exit_code() const override { return ExitCode::usage; }
};

// Input data that cannot be used: malformed files, NaN coordinates, too few points.
class InputError : public Error {
 public:
  using Error::Error;
  ExitCode exit_code() const override { return ExitCode::bad_input; }
};

// A broken internal invariant: a bug in primrecon, not the user's fault.
class InternalError : public Error {
 public:
  using Error::Error;
};

// The progress callback asked to stop.
class Cancelled : public Error {
 public:
  Cancelled() : Error("cancelled by the caller") {}
  ExitCode exit_code() const override { return ExitCode::cancelled; }
};

}  // namespace primrecon
