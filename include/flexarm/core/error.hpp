#pragma once
/// @file
/// The project's error policy (see docs/ARCHITECTURE.md):
///  1. bad user input at a file or API boundary -> flexarm::InputError, whose message names the file,
///     line/key and the offending value;
///  2. a broken internal invariant -> FLEXARM_CHECK (always on) throws flexarm::InternalError;
///  3. expected numerical outcomes (integrator failure, not converged, ...) are a status in a result
///     struct, never an exception.
#include <stdexcept>
#include <string>

namespace flexarm {

/// Bad user input: a problem file, a CSV log, a command-line value.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

/// An output that could not be written (a full disk, no permission). An InputError for the command
/// line (exit 2, nothing committed), but never swallowed: a search stops at the first one instead of
/// scoring it as a failed evaluation (solvers/nlopt_optimizer).
class OutputError : public InputError {
 public:
  explicit OutputError(const std::string& what) : InputError(what) {}
};

/// A broken internal invariant: a bug in flexarm, never the user's fault.
class InternalError : public std::logic_error {
 public:
  explicit InternalError(const std::string& what) : std::logic_error(what) {}
};

namespace detail {
[[noreturn]] void check_failed(const char* expr, const char* file, int line, const std::string& msg);
}  // namespace detail

}  // namespace flexarm

/// Always-on invariant check (not compiled out in release builds).
#define FLEXARM_CHECK(cond, msg)                                                   \
  do {                                                                             \
    if (!(cond)) ::flexarm::detail::check_failed(#cond, __FILE__, __LINE__, (msg)); \
  } while (0)
