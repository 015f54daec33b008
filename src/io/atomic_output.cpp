#include "flexarm/io/atomic_output.hpp"

#include <unistd.h>

#include <chrono>
#include <ctime>
#include <fstream>

#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "flexarm/io/interrupt_cleanup.hpp"

namespace flexarm {
namespace fs = std::filesystem;

void write_file_atomic(const fs::path& path, const std::string& content) {
  const fs::path tmp = path.string() + fmt::format(".tmp-{}", ::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw OutputError(fmt::format("{}: cannot write", tmp.string()));
    out << content;
    out.flush();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw OutputError(fmt::format("{}: write failed (disk full?)", tmp.string()));
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw InputError(fmt::format("{}: cannot rename into place: {}", path.string(), ec.message()));
  }
}

ExistingOutputError::ExistingOutputError(fs::path p, bool not_folder)
    : InputError("output folder " + p.string() +
                 (not_folder ? ": exists and is not a folder"
                             : ": exists and is not empty (replacing it deletes everything in it)")),
      path(std::move(p)),
      not_a_folder(not_folder) {}

void check_output_folder(const fs::path& path, ExistingOutput existing) {
  std::error_code ec;
  const auto st = fs::symlink_status(path, ec);
  if (ec || !fs::exists(st)) return;
  if (!fs::is_directory(fs::status(path, ec)))
    throw ExistingOutputError(path, true);
  if (existing == ExistingOutput::kRefuse && !fs::is_empty(path, ec)) throw ExistingOutputError(path, false);
}

std::string path_component(const std::string& name) {
  std::string out;
  for (const char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
                    c == '_' || c == '-';
    out += ok ? c : '_';
  }
  while (!out.empty() && out.front() == '.') out.erase(out.begin());
  if (out.size() > 96) out.resize(96);
  return out.empty() ? "run" : out;
}

StagedDirectory::StagedDirectory(fs::path final_path, ExistingOutput existing)
    : final_(std::move(final_path)), existing_(existing) {
  check_output_folder(final_, existing_);
  staging_ = final_.string() + fmt::format(".tmp-{}", ::getpid());
  std::error_code ec;
  fs::remove_all(staging_, ec);
  cleanup_slot_ = register_staging_folder(fs::absolute(staging_, ec).string());
  fs::create_directories(staging_, ec);
  if (ec) {
    unregister_staging_folder(cleanup_slot_);
    throw InputError(fmt::format("{}: cannot create the output folder: {}", staging_.string(), ec.message()));
  }
}

StagedDirectory::~StagedDirectory() {
  unregister_staging_folder(cleanup_slot_);
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(staging_, ec);
  }
}

void StagedDirectory::commit() {
  std::error_code ec;
  fs::path old;
  if (fs::exists(final_) && existing_ == ExistingOutput::kRefuse && !fs::is_empty(final_, ec)) {
    committed_ = true;  // keep the staged results: nothing is lost either way
    throw InputError(fmt::format("{}: appeared and is not empty while this run worked; its results are in {}",
                                 final_.string(), staging_.string()));
  }
  if (fs::exists(final_)) {
    old = final_.string() + fmt::format(".old-{}", ::getpid());
    fs::remove_all(old, ec);
    fs::rename(final_, old, ec);
    if (ec) throw InputError(fmt::format("{}: cannot replace the existing folder: {}", final_.string(), ec.message()));
  }
  fs::rename(staging_, final_, ec);
  if (!ec) unregister_staging_folder(cleanup_slot_);  // results in place: nothing to clean any more
  if (ec) {
    if (!old.empty()) fs::rename(old, final_, ec);
    throw InputError(fmt::format("{}: cannot move the results into place", final_.string()));
  }
  committed_ = true;
  if (!old.empty()) fs::remove_all(old, ec);
}

fs::path new_run_path(const fs::path& root, const std::string& name) {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", &tm);
  const std::string safe = path_component(name);
  fs::path p = root / fmt::format("{}-{}", safe, stamp);
  for (int k = 2; fs::exists(p) || fs::exists(p.string() + fmt::format(".tmp-{}", ::getpid())); ++k)
    p = root / fmt::format("{}-{}-{}", safe, stamp, k);
  return p;
}

}  // namespace flexarm
