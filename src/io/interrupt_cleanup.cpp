#include "flexarm/io/interrupt_cleanup.hpp"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <mutex>

namespace flexarm {
namespace {

constexpr int kSlots = 32;
constexpr size_t kPathMax = 4096;
char g_paths[kSlots][kPathMax];
volatile sig_atomic_t g_path_used[kSlots];
volatile sig_atomic_t g_child_pid[kSlots];
std::mutex g_mutex;  // registration only (never taken in the handler)
std::once_flag g_installed;
volatile sig_atomic_t g_in_window = 0, g_pending = 0, g_final = 0;
char g_note[1024] = "";

extern "C" void on_terminating_signal(int sig) {
  if (g_final) return;  // the results are in place and the job is ending: it keeps its exit status
  if (g_in_window) {
    g_pending = sig;
    return;
  }
  if (g_note[0]) (void)!::write(STDERR_FILENO, g_note, std::strlen(g_note));
  for (int i = 0; i < kSlots; ++i)
    if (g_child_pid[i] > 0) ::kill(static_cast<pid_t>(g_child_pid[i]), SIGTERM);
  for (int i = 0; i < kSlots; ++i)  // let them end before their folder goes
    if (g_child_pid[i] > 0) {
      int status = 0;
      ::waitpid(static_cast<pid_t>(g_child_pid[i]), &status, 0);
    }
  for (int i = 0; i < kSlots; ++i) {
    if (!g_path_used[i]) continue;
    const pid_t pid = ::_Fork();  // async-signal-safe (glibc >= 2.34): no atfork handlers, no locks
    if (pid == 0) {
      char* const argv[] = {const_cast<char*>("rm"), const_cast<char*>("-rf"), const_cast<char*>("--"), g_paths[i],
                            nullptr};
      char* const envp[] = {nullptr};
      ::execve("/bin/rm", argv, envp);
      ::_exit(127);
    }
    if (pid > 0) {
      int status = 0;
      ::waitpid(pid, &status, 0);
    }
  }
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

void install() {
  struct sigaction sa {};
  sa.sa_handler = on_terminating_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  for (const int s : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction old {};
    ::sigaction(s, nullptr, &old);
    if (old.sa_handler == SIG_IGN) continue;  // e.g. nohup: keep ignoring
    ::sigaction(s, &sa, nullptr);
  }
}

}  // namespace

int register_staging_folder(const std::string& path) {
  std::call_once(g_installed, install);
  if (path.size() >= kPathMax) return -1;
  std::lock_guard<std::mutex> lock(g_mutex);
  for (int i = 0; i < kSlots; ++i)
    if (!g_path_used[i]) {
      std::memcpy(g_paths[i], path.c_str(), path.size() + 1);
      g_path_used[i] = 1;
      return i;
    }
  return -1;
}

void unregister_staging_folder(int slot) {
  if (slot < 0 || slot >= kSlots) return;
  std::lock_guard<std::mutex> lock(g_mutex);
  g_path_used[slot] = 0;
}

void begin_commit_window() {
  std::call_once(g_installed, install);
  g_pending = 0;
  g_in_window = 1;
}

void end_commit_window(bool committed, bool final) {
  if (committed && final) g_final = 1;
  g_in_window = 0;
  if (g_final || !g_pending) return;
  const int sig = g_pending;
  g_pending = 0;
  ::raise(sig);
}

void set_interrupt_note(const std::string& text) {
  std::call_once(g_installed, install);
  std::lock_guard<std::mutex> lock(g_mutex);
  const size_t n = std::min(text.size(), sizeof g_note - 1);
  std::memcpy(g_note, text.data(), n);
  g_note[n] = 0;
}

int register_child(int pid) {
  std::lock_guard<std::mutex> lock(g_mutex);
  for (int i = 0; i < kSlots; ++i)
    if (g_child_pid[i] <= 0) {
      g_child_pid[i] = pid;
      return i;
    }
  return -1;
}

void unregister_child(int slot) {
  if (slot < 0 || slot >= kSlots) return;
  std::lock_guard<std::mutex> lock(g_mutex);
  g_child_pid[slot] = 0;
}

}  // namespace flexarm
