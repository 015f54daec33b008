#pragma once
/// @file
/// The project's error policy (see docs/ARCHITECTURE.md):
///  1. bad user input at a file or API boundary -> flexarm::InputError, whose message names the file,
///     line/key and the offending value;
///  2. a broken internal invariant -> FLEXARM_CHECK (always on) throws flexarm::InternalError;
///  3. expected numerical outcomes (integrator failure, not converged, ...) are a status in a result
///     struct, never an exception.
#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace flexarm {

/// Bad user input: a problem file, a CSV log, a command-line value.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

/// A bad value of named options of a library call (a job's options struct): the message is
/// "option <name><detail>" ("options <a> and <b><detail>" for a combination); the CLI, whose flag for
/// an option is --<name>, shows message_with("--").
class OptionError : public InputError {
 public:
  OptionError(const std::string& option, const std::string& detail) : OptionError(std::vector<std::string>{option}, detail) {}
  OptionError(std::vector<std::string> options, std::string detail);
  const std::vector<std::string>& options() const { return options_; }
  /// The message with each option named `prefix` + name (underscores as hyphens: t_end -> --t-end),
  /// without the word "option".
  std::string message_with(const std::string& prefix) const;

 private:
  std::vector<std::string> options_;
  std::string detail_;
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

/// `text` fit to be echoed in a message or on a terminal: each control byte (below 0x20, 0x7F) as
/// `\xNN` (a tab and, with `keep_newlines`, a line break kept), and at most `max_bytes` of it, the rest
/// named by its size ("... (289000000 bytes in all)"): a value from a hostile file can neither drive the
/// terminal (ESC sequences, BEL) nor flood it.
std::string printable(std::string_view text, std::size_t max_bytes = 200, bool keep_newlines = false);

namespace detail {
[[noreturn]] void check_failed(const char* expr, const char* file, int line, const std::string& msg);
}  // namespace detail

}  // namespace flexarm

/// Always-on invariant check (not compiled out in release builds).
#define FLEXARM_CHECK(cond, msg)                                                   \
  do {                                                                             \
    if (!(cond)) ::flexarm::detail::check_failed(#cond, __FILE__, __LINE__, (msg)); \
  } while (0)
