#pragma once
// The flexarm executable run as a user runs it, for the CLI tests: a shell command line with stdout and
// stderr together, and a file's text.
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace flexarm::testing {

struct CmdResult {
  int code;
  std::string out;
};

/// Runs a shell command line, stdout and stderr together.
inline CmdResult run_shell(const std::string& cmd) {
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  std::string out;
  std::array<char, 4096> buf{};
  while (p && fgets(buf.data(), buf.size(), p)) out += buf.data();
  const int status = p ? pclose(p) : -1;
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

/// `flexarm ARGS` (FLEXARM_BINARY).
inline CmdResult run(const std::string& args) { return run_shell(std::string(FLEXARM_BINARY) + " " + args); }

/// The whole file as text.
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace flexarm::testing
