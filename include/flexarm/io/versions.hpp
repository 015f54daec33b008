#pragma once
/// @file Versions of flexarm and of every library it was built against (written beside each result).
#include <map>
#include <string>

namespace flexarm {
/// name -> version string, e.g. {"sundials", "6.4.1"}.
std::map<std::string, std::string> library_versions();
/// library_versions() as the JSON object of versions.json (2-space indent, a final newline).
std::string versions_json();
}  // namespace flexarm
