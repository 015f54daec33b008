#pragma once
/// @file What an interrupted run cleans up: on SIGINT, SIGTERM or SIGHUP the staged output folders
/// still being written are removed and the helper processes (gnuplot) are stopped, then the signal
/// takes its default action (the exit status says which signal). The handler uses only
/// async-signal-safe calls (kill, fork/execve of rm, waitpid); the registry is fixed-size. SIGKILL
/// cannot be caught: a `<out>.tmp-<pid>` folder it leaves is named by its pid and is never results.
#include <string>

namespace flexarm {

/// Registers a staging folder (installs the handlers on first use). @return a slot for unregister, or
/// -1 when the registry is full (the folder is then not removed on a signal).
int register_staging_folder(const std::string& path);
void unregister_staging_folder(int slot);

/// The rename that puts results in place (StagedDirectory::commit): a terminating signal that arrives
/// between begin and end is held. end_commit_window re-raises it when the results did not get into place;
/// when they did and that was the job's `final` act, it is dropped, and so is every later one: the job
/// ends with its own exit status, never 128 + signal beside complete results (nor with `<out>.old-<pid>`
/// left from a replace).
void begin_commit_window();
void end_commit_window(bool committed, bool final);

/// A line written to stderr before the cleanup on a signal (tune: how to --resume). Async-signal-safe to
/// print: kept in a fixed buffer (cut at 1 KB).
void set_interrupt_note(const std::string& text);

/// Registers a child process to stop (SIGTERM) on a signal.
int register_child(int pid);
void unregister_child(int slot);

}  // namespace flexarm
