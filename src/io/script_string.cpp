#include "flexarm/io/script_string.hpp"

#include <cstdint>

namespace flexarm {
namespace {

/// The length of the well-formed UTF-8 sequence at `s[i]` (RFC 3629: no overlong forms, no surrogates,
/// nothing above U+10FFFF), 0 when there is none.
size_t utf8_length(std::string_view s, size_t i) {
  const auto b = [&](size_t k) { return static_cast<std::uint8_t>(s[k]); };
  const std::uint8_t c = b(i);
  if (c < 0x80) return 1;
  auto cont = [&](size_t k, std::uint8_t lo = 0x80, std::uint8_t hi = 0xBF) {
    return k < s.size() && b(k) >= lo && b(k) <= hi;
  };
  if (c >= 0xC2 && c <= 0xDF) return cont(i + 1) ? 2 : 0;
  if (c == 0xE0) return cont(i + 1, 0xA0) && cont(i + 2) ? 3 : 0;
  if (c == 0xED) return cont(i + 1, 0x80, 0x9F) && cont(i + 2) ? 3 : 0;
  if (c >= 0xE1 && c <= 0xEF) return cont(i + 1) && cont(i + 2) ? 3 : 0;
  if (c == 0xF0) return cont(i + 1, 0x90) && cont(i + 2) && cont(i + 3) ? 4 : 0;
  if (c >= 0xF1 && c <= 0xF3) return cont(i + 1) && cont(i + 2) && cont(i + 3) ? 4 : 0;
  if (c == 0xF4) return cont(i + 1, 0x80, 0x8F) && cont(i + 2) && cont(i + 3) ? 4 : 0;
  return 0;
}

}  // namespace

std::string script_text(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (size_t i = 0; i < text.size();) {
    const auto c = static_cast<std::uint8_t>(text[i]);
    const size_t n = (c < 0x20 || c == 0x7F) ? 0 : utf8_length(text, i);
    if (n == 0) {
      out += '?';
      ++i;
    } else {
      out.append(text.substr(i, n));
      i += n;
    }
  }
  return out;
}

namespace {

std::string single_quoted(std::string_view text) {
  std::string out = "'";
  for (const char c : text) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

}  // namespace

std::string script_string(std::string_view text) {
  const std::string t = script_text(text);
  if (t.find('\'') == std::string::npos) return "'" + t + "'";
  // The text between quotes single-quoted (no quote inside), each quote the character 39, joined by
  // gnuplot's concatenation: ('it'.sprintf('%c',39).'s').
  std::string out = "(";
  size_t from = 0;
  for (size_t at = t.find('\''); at != std::string::npos; from = at + 1, at = t.find('\'', from)) {
    if (at > from) out += "'" + t.substr(from, at - from) + "'.";
    out += "sprintf('%c',39).";
  }
  out += "'" + t.substr(from) + "'";
  return out + ")";
}

std::string yaml_string(std::string_view text) {
  std::string out = "\"";
  for (const char c : script_text(text)) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

std::string yaml_list(const std::vector<std::string>& items) {
  std::string out = "[";
  for (size_t i = 0; i < items.size(); ++i) out += (i ? ", " : "") + yaml_string(items[i]);
  return out + "]";
}

std::string octave_string(std::string_view text) { return single_quoted(script_text(text)); }

}  // namespace flexarm
