#include "flexarm/io/output_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "flexarm/io/atomic_output.hpp"
#include "flexarm/io/interrupt_cleanup.hpp"

namespace flexarm {
namespace fs = std::filesystem;

OutputLock::OutputLock(const fs::path& given) {
  const fs::path target = output_path(given.string());
  path_ = target.string() + ".lock";
  std::error_code ec;
  if (const fs::path parent = fs::absolute(path_, ec).parent_path(); !parent.empty()) fs::create_directories(parent, ec);
  // O_NOFOLLOW: a symbolic link planted at <out>.lock (dangling or not) is refused, never followed to
  // create or lock its target.
  fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
  if (fd_ < 0) {
    const int err = errno;
    throw InputError(fmt::format("{}: cannot create the lock file of {}: {}", path_.string(), target.string(),
                                 err == ELOOP ? "it is a symbolic link (remove it)" : std::strerror(err)));
  }
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    if (err == EWOULDBLOCK)
      throw InputError(fmt::format("{}: another flexarm process is writing there now (its lock {} is held); wait "
                                   "for it to finish, or give another --out",
                                   target.string(), path_.string()));
    throw InputError(fmt::format("{}: cannot lock: {}", path_.string(), std::strerror(err)));
  }
  cleanup_slot_ = register_staging_folder(fs::absolute(path_, ec).string());
}

OutputLock::~OutputLock() {
  unregister_staging_folder(cleanup_slot_);
  if (fd_ >= 0) {
    ::unlink(path_.c_str());  // while still holding the lock: a waiting process then locks a fresh file
    ::close(fd_);
  }
}

void sync_path(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw OutputError(fmt::format("{}: cannot open to sync: {}", path.string(), std::strerror(errno)));
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  // EINVAL: a file system without fsync of folders (some FUSE mounts); nothing more can be done there.
  if (rc != 0 && err != EINVAL)
    throw OutputError(fmt::format("{}: cannot write to disk (fsync): {}", path.string(), std::strerror(err)));
}

}  // namespace flexarm
