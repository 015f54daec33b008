#pragma once
/// @file Opening an input file the same way everywhere: it must be a regular file (not a folder, a
/// device such as /dev/zero, or a pipe) no larger than a limit, so a wrong path is a clear error and
/// never a hang or an exhausted memory.
#include <cstdint>
#include <fstream>
#include <string>
#include <string_view>

namespace flexarm {

constexpr std::uintmax_t kMaxTextInputBytes = 64ull << 20;  ///< problem, job and Riccati files: 64 MiB
constexpr std::uintmax_t kMaxDataInputBytes = 4ull << 30;   ///< logs and profiles: 4 GiB

/// @throws InputError naming `path` and `what` when it is missing, not a regular file, or too large.
std::ifstream open_input(const std::string& path, const std::string& what, std::uintmax_t max_bytes);

/// The whole file as text (through open_input), which must be valid UTF-8 (require_utf8).
std::string read_input_text(const std::string& path, const std::string& what, std::uintmax_t max_bytes);

/// The length of the well-formed UTF-8 sequence that starts at `text[i]` (RFC 3629: no overlong forms,
/// no surrogates, nothing above U+10FFFF), 0 when none does.
std::size_t utf8_sequence_length(std::string_view text, std::size_t i);

/// @throws InputError "where:line:column: not valid UTF-8 (byte 0x..)" unless `text` is well-formed UTF-8
/// (no overlong forms, no surrogates, nothing above U+10FFFF). Every name read from a file ends up in
/// JSON results, whose writer refuses anything else.
void require_utf8(const std::string& text, const std::string& where);

}  // namespace flexarm
