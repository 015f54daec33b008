#include "flexarm/io/atomic_output.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <chrono>
#include <ctime>
#include <fstream>

#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "flexarm/io/interrupt_cleanup.hpp"
#include "flexarm/io/output_lock.hpp"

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
  try {
    sync_path(tmp);  // the data on disk before the name points at it (a crash leaves old or new, never empty)
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw OutputError(fmt::format("{}: cannot rename into place: {}", path.string(), ec.message()));
  }
  sync_path(path.parent_path().empty() ? fs::path(".") : path.parent_path());
}

ExistingOutputError::ExistingOutputError(fs::path p, bool not_folder)
    : InputError("output folder " + p.string() +
                 (not_folder ? ": exists and is not a folder"
                             : ": exists and is not empty (replacing it deletes everything in it)")),
      path(std::move(p)),
      not_a_folder(not_folder) {}

fs::path output_path(const std::string& text, const std::string& what) {
  const std::string named = what.empty() ? std::string() : what + " ";
  if (text.empty()) throw InputError(named + "'': an empty path");
  fs::path p = fs::path(text).lexically_normal();
  while (!p.empty() && !p.has_filename() && p.has_parent_path() && p != p.root_path()) p = p.parent_path();
  const std::string last = p.filename().string();
  if (p.empty() || last.empty() || last == "." || last == "..")
    throw InputError(fmt::format("{}'{}': names no folder of its own (give a new folder's path)", named,
                                 printable(text)));
  return p;
}

void check_output_folder(const fs::path& given, ExistingOutput existing) {
  const fs::path path = output_path(given.string());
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
    : final_(output_path(final_path.string())), existing_(existing) {
  check_output_folder(final_, existing_);
  lock_ = std::make_unique<OutputLock>(final_);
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

void StagedDirectory::commit(bool final) {
  std::error_code ec;
  fs::path old;
  if (fs::exists(final_) && existing_ == ExistingOutput::kRefuse && !fs::is_empty(final_, ec)) {
    committed_ = true;  // keep the staged results: nothing is lost either way
    throw InputError(fmt::format("{}: appeared and is not empty while this run worked; its results are in {}",
                                 final_.string(), staging_.string()));
  }
  // Every file of the run on disk before the folder gets its final name: one syncfs for the whole
  // file system (batched: a run writes dozens of files; gnuplot's figures included), then the rename
  // and an fsync of the parent folder for the new name.
  {
    const int fd = ::open(staging_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    const int rc = fd >= 0 ? ::syncfs(fd) : -1;
    const int err = errno;
    if (fd >= 0) ::close(fd);
    if (rc != 0)
      throw OutputError(fmt::format("{}: cannot write the results to disk (syncfs): {}", staging_.string(),
                                    std::strerror(err)));
  }
  // The window: a signal from here to the end is held, so that a replace never stops half-way (the
  // old folder moved aside, the new one not yet in place).
  begin_commit_window();
  struct Window {
    bool committed{false}, final;
    ~Window() { end_commit_window(committed, final); }
  } window{false, final};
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
  const fs::path parent = fs::absolute(final_, ec).parent_path();
  sync_path(parent);
  lock_.reset();
  window.committed = true;
}

fs::path new_run_path(const fs::path& root, const std::string& name) {
  const auto now = std::chrono::system_clock::now();
  const std::time_t secs = std::chrono::system_clock::to_time_t(now);
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", &tm);
  const std::string base = fmt::format("{}-{}.{:03d}-{}", path_component(name), stamp, ms, ::getpid());
  fs::path p = root / base;
  for (int k = 2; fs::exists(p) || fs::exists(p.string() + fmt::format(".tmp-{}", ::getpid())); ++k)
    p = root / fmt::format("{}-{}", base, k);
  return p;
}

}  // namespace flexarm
