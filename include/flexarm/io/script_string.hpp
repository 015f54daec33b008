#pragma once
/// @file Text inside the scripts flexarm generates (gnuplot figures, the Octave/MATLAB model file): every
/// name, title, legend and path passes one quoting function per language, so that no text from a
/// problem, a job or a log can end a literal and become a command.
#include <string>
#include <string_view>
#include <vector>

namespace flexarm {

/// The text a literal stands for: `text` with each control byte (below 0x20, or 0x7F) as `?` (it would
/// end the command line) and each byte that is not part of well-formed UTF-8 as `?` (cairo's text layer
/// warns about it). One line.
std::string script_text(std::string_view text);

/// script_text(text) as a gnuplot string expression: `'text'` when it holds no quote, else the text
/// between quotes single-quoted and each quote as the character 39, joined by gnuplot's `.` in
/// parentheses: `('it'.sprintf('%c',39).'s')`. Inside single quotes gnuplot substitutes nothing (no
/// backslash escapes, no `command`, no @macro) as long as its line scanner sees the quotes balanced; so no
/// quote character is ever inside a literal. Measured on gnuplot 5.4: its `''` escape fails when a literal
/// opens with it or holds two in a row, and a `"'"` desynchronises the scanner that expands @macros.
/// Valid wherever gnuplot takes a string (titles, labels, legends, file names, print).
std::string script_string(std::string_view text);

/// script_text(text) as a YAML double-quoted scalar (`\\` and `\"` escaped): a name or path written
/// into a generated YAML file (model.yaml, job.yaml) stays one value, whatever its commas, colons or
/// brackets.
std::string yaml_string(std::string_view text);

/// Each item through yaml_string, as a YAML flow list: ["a", "b"].
std::string yaml_list(const std::vector<std::string>& items);

/// script_text(text) as an Octave/MATLAB single-quoted literal (`''` for one `'`, nothing else special).
std::string octave_string(std::string_view text);

}  // namespace flexarm
