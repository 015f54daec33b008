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
  std::string text = ss.str();
  require_utf8(text, path);
  return text;
}

std::size_t utf8_sequence_length(std::string_view text, std::size_t i) {
  const auto* s = reinterpret_cast<const unsigned char*>(text.data());
  const unsigned char c = s[i];
  std::size_t len = 0;
  unsigned lo = 0x80, hi = 0xBF;  // the allowed range of the second byte (RFC 3629, table 3-7 of Unicode)
  if (c < 0x80)
    len = 1;
  else if (c >= 0xC2 && c <= 0xDF)
    len = 2;
  else if (c >= 0xE0 && c <= 0xEF) {
    len = 3;
    if (c == 0xE0) lo = 0xA0;  // overlong
    if (c == 0xED) hi = 0x9F;  // surrogates
  } else if (c >= 0xF0 && c <= 0xF4) {
    len = 4;
    if (c == 0xF0) lo = 0x90;  // overlong
    if (c == 0xF4) hi = 0x8F;  // above U+10FFFF
  }
  if (len == 0 || i + len > text.size()) return 0;
  for (std::size_t k = 1; k < len; ++k) {
    const unsigned b = s[i + k];
    if (!(k == 1 ? (b >= lo && b <= hi) : (b >= 0x80 && b <= 0xBF))) return 0;
  }
  return len;
}

void require_utf8(const std::string& text, const std::string& where) {
  std::size_t line = 1, column = 1;
  for (std::size_t i = 0; i < text.size();) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    const std::size_t len = utf8_sequence_length(text, i);
    if (len == 0)
      throw InputError(fmt::format("{}:{}:{}: not valid UTF-8 (byte 0x{:02X}); save the file as UTF-8", where, line,
                                   column, static_cast<unsigned>(c)));
    if (c == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
    i += len;
  }
}

}  // namespace flexarm
