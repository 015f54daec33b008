#include "flexarm/io/script_string.hpp"

#include <cstdint>

#include "flexarm/io/input_file.hpp"

namespace flexarm {

std::string script_text(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (size_t i = 0; i < text.size();) {
    const auto c = static_cast<std::uint8_t>(text[i]);
    const size_t n = (c < 0x20 || c == 0x7F) ? 0 : utf8_sequence_length(text, i);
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
    if (at > from) out.append("'").append(t, from, at - from).append("'.");
    out += "sprintf('%c',39).";
  }
  out.append("'").append(t, from, std::string::npos).append("')");
  return out;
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
