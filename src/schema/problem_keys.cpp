#include "flexarm/schema/problem_keys.hpp"

#include <cctype>
#include <cmath>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "flexarm/core/error.hpp"
#include "flexarm/io/yaml_reader.hpp"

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

bool is_number(const YAML::Node& n) {
  if (!n.IsScalar()) return false;
  try {
    (void)n.as<double>();
    return true;
  } catch (const YAML::Exception&) {
    return false;
  }
}

/// The node at the key, which must exist; with `create`, a missing map entry along the way (not a list
/// item) is made, so that a documented optional key can be set on a problem that leaves it out (the
/// reload then refuses a key the reader does not know, listing those it does).
YAML::Node node_at(const YAML::Node& root, const std::string& key, bool create = false) {
  // Walk with reset(): assigning one yaml-cpp node to another writes through to the document.
  YAML::Node n;
  n.reset(root);
  std::string where;
  for (const auto& s : parse_key(key)) {
    where += (where.empty() ? "" : ".") + s.name;
    if (!n.IsMap() || !n[s.name]) {
      if (!create || !n.IsMap() || !s.indices.empty())
        throw InputError(fmt::format("key '{}': '{}' is not in the problem (see problems/README.md)", key, where));
      n[s.name] = YAML::Node(YAML::NodeType::Map);  // a placeholder: the value or the next step replaces it
    }
    n.reset(n[s.name]);
    for (const long i : s.indices) {
      if (!n.IsSequence() || i >= static_cast<long>(n.size()))
        throw InputError(fmt::format("key '{}': '{}' has no item [{}]", key, where, i));
      n.reset(n[static_cast<size_t>(i)]);
      where += fmt::format("[{}]", i);
    }
  }
  return n;
}

/// The node at the key, which must exist and be a scalar number.
YAML::Node leaf(const YAML::Node& root, const std::string& key) {
  YAML::Node n = node_at(root, key);
  if (!is_number(n)) throw InputError(fmt::format("key '{}' is not a number in the problem", key));
  return n;
}

Problem reload(const YAML::Node& root, const Problem& p, const std::string& what) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << root;
  const std::string source = fmt::format("{} with {}", p.source, what);
  try {
    return load_problem_text(out.c_str(), source);
  } catch (const InputError& e) {
    // The line and column are those of the re-emitted text, not of any file the user has: drop them
    // (the key path and the values set name the place).
    std::string m = e.what();
    if (m.rfind(source + ":", 0) == 0) {
      size_t i = source.size();
      for (int field = 0; field < 2 && i < m.size() && m[i] == ':'; ++field) {
        size_t j = i + 1;
        while (j < m.size() && std::isdigit(static_cast<unsigned char>(m[j]))) ++j;
        if (j == i + 1) break;
        i = j;
      }
      m = source + m.substr(i);
    }
    throw InputError(m);
  }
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
  return reload(root, p, what);
}

ProblemSetting parse_problem_setting(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size())
    throw InputError(fmt::format("--set '{}': expected KEY=VALUE, e.g. plant.payload.mass=0.5", text));
  return {text.substr(0, eq), text.substr(eq + 1)};
}

Problem with_problem_settings(const Problem& p, const std::vector<ProblemSetting>& settings) {
  if (settings.empty()) return p;
  YAML::Node root = YAML::Load(to_yaml(p));
  std::string what;
  for (const auto& s : settings) {
    const std::string named = fmt::format("--set {}={}", s.key, s.value);
    // One document, aliases and nesting bounded (a 356-byte alias bomb expands to billions of nodes).
    const YAML::Node value = io::load_yaml_document(s.value, named);
    // controller_model is optional: a setting under it starts from a copy of the plant (what the
    // controllers would know without it).
    if (s.key.rfind("controller_model", 0) == 0 && !root["controller_model"]) root["controller_model"] = YAML::Clone(root["plant"]);
    YAML::Node n;
    bool created = false;
    try {
      n = node_at(root, s.key);
    } catch (const InputError&) {
      try {
        n = node_at(root, s.key, true);  // an optional key the problem leaves out: the reload checks it
        created = true;
      } catch (const InputError& e) {
        throw InputError(fmt::format("{}: {}", named, e.what()));
      }
    }
    // An existing value keeps its kind; a created one is checked by the reload alone.
    if (!created && is_number(n)) {
      if (!is_number(value) || !std::isfinite(value.as<double>()))
        throw InputError(fmt::format("{}: '{}' holds a number; '{}' is not a finite number", named, s.key, s.value));
    } else if (!created && (n.IsScalar() != value.IsScalar() || n.IsSequence() != value.IsSequence())) {
      throw InputError(fmt::format("{}: '{}' holds a {}; the value is a {}", named, s.key,
                                   n.IsSequence() ? "list" : n.IsMap() ? "map" : "scalar",
                                   value.IsSequence() ? "list" : value.IsMap() ? "map" : "scalar"));
    }
    n = value;
    what += fmt::format("{}{} = {}", what.empty() ? "" : ", ", s.key, s.value);
    if (created) {  // checked at once, so that the message names this setting
      try {
        (void)reload(root, p, what);
      } catch (const InputError& e) {
        throw InputError(fmt::format("{}: '{}' is not in the problem, and as an addition it is refused: {}", named,
                                     s.key, e.what()));
      }
    }
  }
  return reload(root, p, what);
}

}  // namespace flexarm
