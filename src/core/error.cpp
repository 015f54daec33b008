#include "flexarm/core/error.hpp"

#include <algorithm>
#include <cstdio>
#include <utility>

namespace flexarm {
namespace {

std::string joined(const std::vector<std::string>& names, const std::string& prefix) {
  std::string out;
  for (size_t i = 0; i < names.size(); ++i)
    out += (i == 0 ? "" : i + 1 == names.size() ? " and " : ", ") + prefix + names[i];
  return out;
}

}  // namespace

OptionError::OptionError(std::vector<std::string> options, std::string detail)
    : InputError((options.size() == 1 ? "option " : "options ") + joined(options, "") + detail),
      options_(std::move(options)),
      detail_(std::move(detail)) {}

std::string OptionError::message_with(const std::string& prefix) const {
  std::vector<std::string> flags = options_;
  for (auto& f : flags) std::replace(f.begin(), f.end(), '_', '-');
  return joined(flags, prefix) + detail_;
}


std::string printable(std::string_view text, std::size_t max_bytes, bool keep_newlines) {
  std::string out;
  const std::size_t n = text.size() <= max_bytes ? text.size() : max_bytes;
  out.reserve(n + 16);
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if ((c < 0x20 && c != '\t' && !(keep_newlines && c == '\n')) || c == 0x7F) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02X", c);
      out += hex;
    } else {
      out += static_cast<char>(c);
    }
  }
  if (n < text.size()) out += "... (" + std::to_string(text.size()) + " bytes in all)";
  return out;
}

}  // namespace flexarm

namespace flexarm::detail {

void check_failed(const char* expr, const char* file, int line, const std::string& msg) {
  throw InternalError(std::string("internal error: ") + msg + " [check '" + expr + "' failed at " + file +
                      ":" + std::to_string(line) + "]");
}

}  // namespace flexarm::detail
