#include "flexarm/io/problem_keys.hpp"

#include <cmath>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "flexarm/core/error.hpp"

namespace flexarm {
namespace {

struct Step {
  std::string name;
  std::vector<long> indices;
};

/// "links[0].EI" -> {links, [0]}, {EI}
std::vector<Step> parse_key(const std::string& key) {
  std::vector<Step> steps;
  size_t i = 0;
  while (i < key.size()) {
    Step s;
    while (i < key.size() && key[i] != '.' && key[i] != '[') s.name += key[i++];
    while (i < key.size() && key[i] == '[') {
      const auto close = key.find(']', i);
      if (close == std::string::npos) throw InputError(fmt::format("key '{}': unclosed '['", key));
      const std::string idx = key.substr(i + 1, close - i - 1);
      size_t used = 0;
      long v = -1;
      try {
        v = std::stol(idx, &used);
      } catch (...) {
        used = 0;
      }
      if (used == 0 || used != idx.size() || v < 0)
        throw InputError(fmt::format("key '{}': '[{}]' is not an index >= 0", key, idx));
      s.indices.push_back(v);
      i = close + 1;
    }
    if (s.name.empty()) throw InputError(fmt::format("key '{}': empty name", key));
    steps.push_back(std::move(s));
    if (i < key.size()) {
      if (key[i] != '.') throw InputError(fmt::format("key '{}': unexpected '{}'", key, key[i]));
      ++i;
    }
  }
  if (steps.empty()) throw InputError("empty key");
  return steps;
}

/// The node at the key, which must exist and be a scalar number.
YAML::Node leaf(const YAML::Node& root, const std::string& key) {
  // Walk with reset(): assigning one yaml-cpp node to another writes through to the document.
  YAML::Node n;
  n.reset(root);
  std::string where;
  for (const auto& s : parse_key(key)) {
    where += (where.empty() ? "" : ".") + s.name;
    if (!n.IsMap() || !n[s.name])
      throw InputError(fmt::format("key '{}': '{}' is not in the problem (see problems/README.md)", key, where));
    n.reset(n[s.name]);
    for (const long i : s.indices) {
      if (!n.IsSequence() || i >= static_cast<long>(n.size()))
        throw InputError(fmt::format("key '{}': '{}' has no item [{}]", key, where, i));
      n.reset(n[static_cast<size_t>(i)]);
      where += fmt::format("[{}]", i);
    }
  }
  bool numeric = n.IsScalar();
  if (numeric) {
    try {
      (void)n.as<double>();
    } catch (const YAML::Exception&) {
      numeric = false;
    }
  }
  if (!numeric) throw InputError(fmt::format("key '{}' is not a number in the problem", key));
  return n;
}

}  // namespace

double problem_value(const Problem& p, const std::string& key) {
  return leaf(YAML::Load(to_yaml(p)), key).as<double>();
}

Problem with_problem_values(const Problem& p, const std::vector<std::pair<std::string, double>>& values) {
  YAML::Node root = YAML::Load(to_yaml(p));
  std::string what;
  for (const auto& [key, v] : values) {
    if (!std::isfinite(v)) throw InputError(fmt::format("key '{}': value {} is not finite", key, v));
    YAML::Node n = leaf(root, key);
    n = v;
    what += fmt::format("{}{} = {}", what.empty() ? "" : ", ", key, v);
  }
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << root;
  return load_problem_text(out.c_str(), fmt::format("{} with {}", p.source, what));
}

}  // namespace flexarm
