#pragma once
/// @file One writer per output: `<path>.lock` beside a run directory, held (flock) for as long as a
/// flexarm process writes there. A second `tune --resume` of the same folder, or two runs with the same
/// `--out`, are refused at once instead of redoing or interleaving each other's work. The lock dies with
/// its process (the kernel releases flock), so a lock file left by SIGKILL blocks nothing; it is removed
/// on release and by the SIGINT/SIGTERM/SIGHUP cleanup (io/interrupt_cleanup).
#include <filesystem>

namespace flexarm {

class OutputLock {
 public:
  /// @throws InputError naming `target` when another process holds its lock, or the lock file cannot
  /// be created (the folder that would hold it is missing or read-only).
  explicit OutputLock(const std::filesystem::path& target);
  ~OutputLock();
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;

  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  int fd_{-1};
  int cleanup_slot_{-1};
};

/// fsync of a file or folder by path (a folder: its entries, after a rename into it).
/// @throws OutputError naming `path` when the data could not be made durable.
void sync_path(const std::filesystem::path& path);

}  // namespace flexarm
