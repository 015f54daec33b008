#pragma once
/// @file Running a helper program (gnuplot) without a shell: an argument vector, a working directory
/// and a log file, so no name or path from a problem file or the command line is ever parsed by a
/// shell.
#include <filesystem>
#include <string>
#include <vector>

namespace flexarm {

/// A started child process.
struct ChildProcess {
  int pid{-1};
  int cleanup_slot{-1};  ///< stopped on SIGINT/SIGTERM/SIGHUP until waited for (io/interrupt_cleanup)
};

/// Starts `argv[0]` (searched on PATH) with `argv`, in `cwd`, with stdout and stderr appended to `log`.
/// @return the child; pid -1 when it could not be started.
ChildProcess start_program(const std::vector<std::string>& argv, const std::filesystem::path& cwd,
                           const std::filesystem::path& log);

/// Waits for the child. @return its exit status; 127 when the program was not found or could not be
/// run; 128 + signal number when a signal ended it; -1 for an invalid child.
int wait_program(const ChildProcess& child);

/// Whether `name` is an executable file on PATH.
bool program_on_path(const std::string& name);

}  // namespace flexarm
