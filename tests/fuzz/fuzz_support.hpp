#pragma once
// What every flexarm fuzz harness shares (tests/fuzz/README.md). The contract under test: a reader
// either returns a value or throws InputError (a message naming the file, line, key and value: exit 2 of
// the CLI). Any other exception is an internal error (exit 1) and escapes to libFuzzer as a finding;
// so does a sanitizer report, a crash, a hang (-timeout) or a memory blow-up (-rss_limit_mb).
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "flexarm/core/error.hpp"

namespace flexarm::fuzz {

inline std::string text_of(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

/// The input as a file (the path readers take), in a folder of this process; rewritten per input.
inline std::string as_file(const std::string& text, const char* name) {
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() / ("flexarm-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(std::filesystem::temp_directory_path() / ("flexarm-fuzz-" + std::to_string(::getpid())), ec);
    });
    return d;
  }();
  const auto path = dir / name;
  std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
  return path.string();
}

/// A property the reader promises, violated: report it and abort (a libFuzzer finding).
[[noreturn]] inline void violated(const std::string& what) {
  std::fprintf(stderr, "flexarm fuzz: property violated: %s\n", what.c_str());
  std::abort();
}

/// Runs `read`; an InputError is the expected refusal, anything else propagates (a finding).
template <typename F>
void refused_or_read(F&& read) {
  try {
    read();
  } catch (const InputError&) {
  }
}

}  // namespace flexarm::fuzz
