#pragma once
/// @file Output that never leaves partial results: files are written to a temporary name and renamed;
/// a run directory is filled under a temporary name and renamed into place on commit().
#include <filesystem>
#include <memory>
#include <string>

#include "flexarm/core/error.hpp"
#include "flexarm/io/output_lock.hpp"

namespace flexarm {

/// Writes `content` to `path` via a temporary file in the same folder, fsync and a rename (then an
/// fsync of the folder): after a crash the file has its old or its new content, never a torn one.
/// @throws OutputError naming the path when it cannot be written (disk full, read-only).
void write_file_atomic(const std::filesystem::path& path, const std::string& content);

/// What to do with an existing, non-empty output folder.
enum class ExistingOutput {
  kRefuse,   ///< an InputError before any work (the default: nothing a user has is deleted)
  kReplace,  ///< replaced on commit() (the CLI's `--force`)
};

/// The output folder exists and may not be used: not a folder, or not empty and not to be replaced.
/// The message names the path; the CLI says which flags change that.
class ExistingOutputError : public InputError {
 public:
  ExistingOutputError(std::filesystem::path path, bool not_a_folder);
  std::filesystem::path path;
  bool not_a_folder;
};

/// A run directory staged under `<final>.tmp-<pid>`; removed unless commit() is called. Holds the
/// output's lock (io/output_lock.hpp) from construction to commit; commit() makes every file durable
/// (syncfs) before the rename.
class StagedDirectory {
 public:
  /// @throws ExistingOutputError when `final_path` exists and is not a folder, or is a non-empty folder
  /// and `existing` is kRefuse.
  explicit StagedDirectory(std::filesystem::path final_path, ExistingOutput existing = ExistingOutput::kRefuse);
  ~StagedDirectory();
  StagedDirectory(const StagedDirectory&) = delete;
  StagedDirectory& operator=(const StagedDirectory&) = delete;

  /// Where to write now.
  const std::filesystem::path& path() const { return staging_; }
  /// Where the results will be after commit().
  const std::filesystem::path& final_path() const { return final_; }
  /// Moves the staged folder into place; an existing folder of that name is replaced only then (with
  /// kReplace, or when it is empty). If a non-empty folder appeared there meanwhile and may not be
  /// replaced, throws InputError and keeps the staged results, naming where. The renames are one
  /// commit window (io/interrupt_cleanup): with `final` (the job's results, not a folder inside them),
  /// a terminating signal from then on no longer changes the job's exit status.
  void commit(bool final = true);

 private:
  std::filesystem::path final_, staging_;
  ExistingOutput existing_;
  bool committed_{false};
  int cleanup_slot_{-1};  ///< registered for removal on SIGINT/SIGTERM/SIGHUP (io/interrupt_cleanup)
  std::unique_ptr<OutputLock> lock_;  ///< `<final>.lock`: one writer per output folder
};

/// An output folder's path in the one spelling that every check, lock and rename uses: lexically
/// normal, without a trailing separator ("DIR/", "DIR/." and "./DIR" are all "DIR"), so `--out DIR/` and
/// `--out DIR` share one lock and one staging folder beside DIR. @throws InputError naming `what` (when not
/// empty) and the text when it is empty or names no folder of its own (".", "..", a path ending in "..", "/").
std::filesystem::path output_path(const std::string& text, const std::string& what = "output folder");

/// Checks an output folder before any work: @throws ExistingOutputError when `path` exists and is not a folder,
/// or is a non-empty folder and `existing` is kRefuse.
void check_output_folder(const std::filesystem::path& path, ExistingOutput existing);

/// A name made safe as one path component: letters, digits, '.', '_' and '-' kept, every other byte
/// '_', no leading dot, at most 96 bytes; "run" when nothing is left.
std::string path_component(const std::string& name);

/// A fresh `<root>/<name>-<UTC date>-<time>.<milliseconds>-<pid>` path (suffix -2, -3, ... if taken):
/// unique per process, so simultaneous runs of a sweep never share a default folder; `name` through
/// path_component(), so a problem's name never leaves `root`.
std::filesystem::path new_run_path(const std::filesystem::path& root, const std::string& name);

}  // namespace flexarm
