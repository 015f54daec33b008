#include "flexarm/io/input_file.hpp"

#include <filesystem>
#include <sstream>

#include <fmt/format.h>

#include "flexarm/core/error.hpp"

namespace flexarm {

std::ifstream open_input(const std::string& path, const std::string& what, std::uintmax_t max_bytes) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const auto st = fs::status(path, ec);
  if (ec || !fs::exists(st)) throw InputError(fmt::format("{}: cannot open the {}: no such file", path, what));
  if (!fs::is_regular_file(st))
    throw InputError(fmt::format("{}: the {} must be a regular file (this is a {})", path, what,
                                 fs::is_directory(st) ? "folder" : "device, pipe or socket"));
  const auto size = fs::file_size(path, ec);
  if (!ec && size > max_bytes)
    throw InputError(fmt::format("{}: the {} has {} bytes, more than the {} allowed", path, what, size, max_bytes));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(fmt::format("{}: cannot open the {}", path, what));
  return in;
}

std::string read_input_text(const std::string& path, const std::string& what, std::uintmax_t max_bytes) {
  std::ifstream in = open_input(path, what, max_bytes);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace flexarm
