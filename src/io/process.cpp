#include "flexarm/io/process.hpp"

#include "flexarm/io/interrupt_cleanup.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>

namespace flexarm {

ChildProcess start_program(const std::vector<std::string>& argv, const std::filesystem::path& cwd,
                           const std::filesystem::path& log) {
  if (argv.empty()) return {};
  // Everything the child needs is prepared before fork(): after it, only async-signal-safe calls.
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  // Absolute, since the child changes directory before it opens the log.
  std::error_code ec;
  const std::string dir = std::filesystem::absolute(cwd, ec).string(),
                    logfile = std::filesystem::absolute(log, ec).string();
  // The terminating signals are blocked across fork(): the parent registers the child before its own
  // handler can run (io/interrupt_cleanup), and the child drops that handler before it can run there
  // (a child interrupted inside fork() that forked again would deadlock on glibc's atfork lock).
  sigset_t block, old;
  sigemptyset(&block);
  for (const int s : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&block, s);
  ::sigprocmask(SIG_BLOCK, &block, &old);
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::sigprocmask(SIG_SETMASK, &old, nullptr);
    return {};
  }
  if (pid == 0) {
    for (const int s : {SIGINT, SIGTERM, SIGHUP}) ::signal(s, SIG_DFL);
    ::sigprocmask(SIG_SETMASK, &old, nullptr);
    if (::chdir(dir.c_str()) != 0) ::_exit(127);
    const int fd = ::open(logfile.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (fd < 0) ::_exit(127);
    ::dup2(fd, STDOUT_FILENO);
    ::dup2(fd, STDERR_FILENO);
    const int devnull = ::open("/dev/null", O_RDONLY);
    if (devnull >= 0) ::dup2(devnull, STDIN_FILENO);
    ::execvp(args[0], args.data());
    ::_exit(127);
  }
  const ChildProcess child{static_cast<int>(pid), register_child(static_cast<int>(pid))};
  ::sigprocmask(SIG_SETMASK, &old, nullptr);
  return child;
}

int wait_program(const ChildProcess& child) {
  if (child.pid <= 0) return -1;
  int status = 0;
  while (::waitpid(child.pid, &status, 0) < 0)
    if (errno != EINTR) {
      unregister_child(child.cleanup_slot);
      return -1;
    }
  unregister_child(child.cleanup_slot);
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

bool program_on_path(const std::string& name) {
  const char* path = std::getenv("PATH");
  if (!path || name.empty() || name.find('/') != std::string::npos) return false;
  std::string p = path;
  size_t start = 0;
  while (start <= p.size()) {
    const size_t end = p.find(':', start);
    const std::string dir = p.substr(start, end == std::string::npos ? std::string::npos : end - start);
    const std::string file = (dir.empty() ? std::string(".") : dir) + "/" + name;
    struct stat st {};
    if (::stat(file.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(file.c_str(), X_OK) == 0) return true;
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return false;
}

}  // namespace flexarm
