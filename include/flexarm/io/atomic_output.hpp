#pragma once
/// @file Output that never leaves partial results: files are written to a temporary name and renamed;
/// a run directory is filled under a temporary name and renamed into place on commit().
#include <filesystem>
#include <string>

namespace flexarm {

/// Writes `content` to `path` via a temporary file in the same folder and a rename.
void write_file_atomic(const std::filesystem::path& path, const std::string& content);

/// A run directory staged under `<final>.tmp-<pid>`; removed unless commit() is called.
class StagedDirectory {
 public:
  explicit StagedDirectory(std::filesystem::path final_path);
  ~StagedDirectory();
  StagedDirectory(const StagedDirectory&) = delete;
  StagedDirectory& operator=(const StagedDirectory&) = delete;

  /// Where to write now.
  const std::filesystem::path& path() const { return staging_; }
  /// Where the results will be after commit().
  const std::filesystem::path& final_path() const { return final_; }
  /// Moves the staged folder into place; an existing folder of that name is replaced only then.
  void commit();

 private:
  std::filesystem::path final_, staging_;
  bool committed_{false};
};

/// A fresh results/<name>-<UTC timestamp> path under `root` (suffix -2, -3, ... if taken).
std::filesystem::path new_run_path(const std::filesystem::path& root, const std::string& name);

}  // namespace flexarm
