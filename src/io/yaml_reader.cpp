#include "flexarm/io/yaml_reader.hpp"

#include <cmath>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include <fmt/format.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/parser.h>

#include "flexarm/core/error.hpp"
#include "flexarm/io/input_file.hpp"

namespace flexarm::io {

YamlReader YamlReader::load_file(const std::string& file) {
  return load_text(read_input_text(file, "problem file", kMaxTextInputBytes), file);
}

namespace {

std::string where(const std::string& file, const YAML::Node& n) {
  const auto m = n.Mark();
  return m.line < 0 ? file : fmt::format("{}:{}:{}", file, m.line + 1, m.column + 1);
}

// Every map of the tree: keys are plain scalars and appear once (yaml-cpp would keep the first of two
// equal keys and ignore the second silently).
void check_keys(const YAML::Node& n, const std::string& file, const std::string& path) {
  if (n.IsMap()) {
    std::map<std::string, YAML::Node> seen;
    for (auto it = n.begin(); it != n.end(); ++it) {
      if (!it->first.IsScalar())
        throw InputError(fmt::format("{}: {}a key must be a plain name, not a list or a map", where(file, it->first),
                                     path.empty() ? "" : "in '" + path + "': "));
      const std::string key = it->first.Scalar();
      const std::string p = path.empty() ? key : path + "." + key;
      const auto first = seen.find(key);
      if (first != seen.end())
        throw InputError(fmt::format("{}: key '{}' appears twice (first at {}); give it once", where(file, it->first), p,
                                     where(file, first->second)));
      seen.emplace(key, it->first);
      check_keys(it->second, file, p);
    }
  } else if (n.IsSequence()) {
    for (std::size_t i = 0; i < n.size(); ++i) check_keys(n[i], file, fmt::format("{}[{}]", path, i));
  }
}

}  // namespace

namespace {

/// Where each document of the stream starts, and what its nodes would cost expanded, by yaml-cpp's event
/// parser (no nodes built): an alias adds the size of its anchored node, nesting deepens per collection.
struct DocumentShape : YAML::EventHandler {
  std::string file;
  std::vector<YAML::Mark> starts;
  std::map<YAML::anchor_t, long> anchored;  ///< expanded size of each anchored node
  struct Open {
    YAML::anchor_t anchor;
    long first;  ///< `nodes` when it opened
  };
  std::vector<Open> open;
  long nodes = 0, alias_nodes = 0;

  explicit DocumentShape(std::string f) : file(std::move(f)) {}
  void node(const YAML::Mark&, YAML::anchor_t anchor) {
    ++nodes;
    if (anchor) anchored[anchor] = 1;
  }
  void start(const YAML::Mark& m, YAML::anchor_t anchor) {
    ++nodes;
    open.push_back({anchor, nodes - 1});
    if (static_cast<int>(open.size()) > kMaxYamlDepth)
      throw InputError(fmt::format("{}:{}:{}: YAML nested more than {} levels deep", file, m.line + 1, m.column + 1,
                                   kMaxYamlDepth));
  }
  void end() {
    if (open.empty()) return;
    if (open.back().anchor) anchored[open.back().anchor] = nodes - open.back().first;
    open.pop_back();
  }
  void OnDocumentStart(const YAML::Mark& m) override { starts.push_back(m); }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& m, YAML::anchor_t a) override { node(m, a); }
  void OnAlias(const YAML::Mark& m, YAML::anchor_t a) override {
    const auto it = anchored.find(a);
    const long size = it == anchored.end() ? 1 : it->second;
    nodes += size;
    alias_nodes += size;
    if (alias_nodes > kMaxYamlAliasNodes)
      throw InputError(fmt::format("{}:{}:{}: YAML aliases expand to more than {} nodes here (an alias of an alias "
                                   "of ...); write the values out, or use fewer aliases",
                                   file, m.line + 1, m.column + 1, kMaxYamlAliasNodes));
  }
  void OnScalar(const YAML::Mark& m, const std::string&, YAML::anchor_t a, const std::string&) override { node(m, a); }
  void OnSequenceStart(const YAML::Mark& m, const std::string&, YAML::anchor_t a, YAML::EmitterStyle::value) override {
    start(m, a);
  }
  void OnSequenceEnd() override { end(); }
  void OnMapStart(const YAML::Mark& m, const std::string&, YAML::anchor_t a, YAML::EmitterStyle::value) override {
    start(m, a);
  }
  void OnMapEnd() override { end(); }
};

}  // namespace

/// One document, or InputError. Not YAML::LoadAll: in yaml-cpp 0.7 it loops for ever, allocating, on a
/// token no rule consumes (a line starting with ',': each round yields a null document at the same place;
/// found by fuzzing, fixed upstream after 0.8 by jbeder/yaml-cpp#1319). The event parser is asked for at
/// most three documents: a second one is refused, and a document starting where the previous one did is
/// that stuck token, a syntax error at its place.
YAML::Node load_yaml_document(const std::string& text, const std::string& file) {
  require_utf8(text, file);
  YAML::Node root;
  try {
    std::stringstream in(text);
    YAML::Parser parser(in);
    DocumentShape docs(file);
    while (docs.starts.size() < 3 && parser.HandleNextDocument(docs)) {
      const auto& s = docs.starts;
      if (s.size() >= 2 && s[s.size() - 1].pos == s[s.size() - 2].pos) {
        const YAML::Mark m = s.back();
        const char c = m.pos >= 0 && static_cast<size_t>(m.pos) < text.size() ? text[static_cast<size_t>(m.pos)] : '?';
        throw InputError(fmt::format("{}:{}:{}: YAML syntax error: unexpected '{}'", file, m.line + 1, m.column + 1,
                                     printable(std::string(1, c))));
      }
      if (s.size() == 2)
        throw InputError(fmt::format("{}:{}:{}: a second YAML document starts here; a file holds one", file,
                                     s[1].line + 1, s[1].column + 1));
    }
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(fmt::format("{}:{}:{}: YAML syntax error: {}", file, e.mark.line + 1, e.mark.column + 1, e.msg));
  }
  check_keys(root, file, "");
  return root;
}

YamlReader YamlReader::load_text(const std::string& text, const std::string& file) {
  const YAML::Node root = load_yaml_document(text, file);
  if (!root || root.IsNull()) throw InputError(fmt::format("{}: the problem file is empty", file));
  YamlReader r(root, file, "");
  if (!root.IsMap()) r.fail("the top level of a problem file must be a map of sections");
  return r;
}

std::string YamlReader::location() const {
  const auto m = node_.Mark();
  if (m.line < 0) return file_;
  return fmt::format("{}:{}:{}", file_, m.line + 1, m.column + 1);
}

void YamlReader::fail(const std::string& message) const {
  if (path_.empty()) throw InputError(fmt::format("{}: {}", location(), message));
  throw InputError(fmt::format("{}: key '{}': {}", location(), path_, message));
}

void YamlReader::expect_map(std::initializer_list<const char*> allowed) const {
  expect_map(std::vector<std::string>(allowed.begin(), allowed.end()));
}

void YamlReader::expect_map(const std::vector<std::string>& allowed) const {
  if (!node_.IsMap()) fail("must be a map");
  for (auto it = node_.begin(); it != node_.end(); ++it) {
    const std::string key = it->first.as<std::string>();
    bool ok = false;
    for (const auto& a : allowed) ok = ok || key == a;
    if (!ok) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      YamlReader(it->first, file_, path_.empty() ? key : path_ + "." + key)
          .fail(fmt::format("unknown key '{}' (allowed here: {})", key, list));
    }
  }
}

void YamlReader::expect_sequence(long count) const {
  if (!node_.IsSequence()) fail("must be a list");
  if (count >= 0 && static_cast<long>(node_.size()) != count)
    fail(fmt::format("must have exactly {} entries, got {}", count, node_.size()));
}

YamlReader YamlReader::child(const std::string& key) const {
  const std::string p = path_.empty() ? key : path_ + "." + key;
  if (!node_.IsMap() || !node_[key]) fail(fmt::format("missing required key '{}'", key));
  return YamlReader(node_[key], file_, p);
}

YamlReader YamlReader::item(std::size_t i) const { return YamlReader(node_[i], file_, fmt::format("{}[{}]", path_, i)); }

double YamlReader::as_double() const {
  if (!node_.IsScalar()) fail("must be a number");
  double v = 0.0;
  const std::string text = node_.Scalar();
  // Decimal numbers only: yaml-cpp would also read 0x10 as 16 and 010 as 8. YAML's .nan/.inf pass on to
  // the finiteness check below, which names them.
  static const std::regex decimal(R"([+-]?([0-9]+(\.[0-9]*)?|\.[0-9]+)([eE][+-]?[0-9]+)?)");
  static const std::regex special(R"([+-]?\.(inf|Inf|INF|nan|NaN|NAN))");
  if (!std::regex_match(text, special)) {
    if (!std::regex_match(text, decimal)) fail(fmt::format("must be a number (decimal: 0.5, 2, 1e-3), got '{}'", text));
    static const std::regex leading_zero(R"([+-]?0[0-9]+)");
    if (std::regex_match(text, leading_zero))
      fail(fmt::format("must not have a leading zero (YAML would read '{}' as an octal number)", text));
  }
  try {
    v = node_.as<double>();
  } catch (const YAML::Exception&) {
    fail(fmt::format("must be a number, got '{}'", text));
  }
  if (!std::isfinite(v)) fail(fmt::format("must be finite, got '{}'", text));
  return v;
}

long YamlReader::as_integer() const {
  if (!node_.IsScalar()) fail("must be an integer");
  const std::string text = node_.Scalar();
  static const std::regex integer(R"([+-]?(0|[1-9][0-9]*))");
  if (!std::regex_match(text, integer))
    fail(fmt::format("must be a decimal integer without leading zeros (YAML would read 0x10 as 16 and 010 as 8), got '{}'",
                     text));
  try {
    return node_.as<long>();
  } catch (const YAML::Exception&) {
    fail(fmt::format("must be an integer, got '{}'", text));
  }
}

bool YamlReader::as_bool() const {
  if (!node_.IsScalar()) fail("must be true or false");
  try {
    return node_.as<bool>();
  } catch (const YAML::Exception&) {
    fail(fmt::format("must be true or false, got '{}'", node_.Scalar()));
  }
}

std::string YamlReader::as_string() const {
  if (!node_.IsScalar()) fail("must be a string");
  return node_.Scalar();
}

double YamlReader::get_double(const std::string& key, std::optional<double> fallback) const {
  if (!has(key) && fallback) return *fallback;
  return child(key).as_double();
}
long YamlReader::get_integer(const std::string& key, std::optional<long> fallback) const {
  if (!has(key) && fallback) return *fallback;
  return child(key).as_integer();
}
bool YamlReader::get_bool(const std::string& key, std::optional<bool> fallback) const {
  if (!has(key) && fallback) return *fallback;
  return child(key).as_bool();
}
std::string YamlReader::get_string(const std::string& key, std::optional<std::string> fallback) const {
  if (!has(key) && fallback) return *fallback;
  return child(key).as_string();
}

std::vector<double> YamlReader::get_doubles(const std::string& key, long count,
                                            std::optional<std::vector<double>> fallback) const {
  if (!has(key) && fallback) return *fallback;
  const YamlReader c = child(key);
  c.expect_sequence(count);
  std::vector<double> out;
  for (std::size_t i = 0; i < c.size(); ++i) out.push_back(c.item(i).as_double());
  return out;
}

std::array<double, 2> YamlReader::get_pair(const std::string& key, std::optional<std::array<double, 2>> fallback) const {
  std::optional<std::vector<double>> fb;
  if (fallback) fb = std::vector<double>{(*fallback)[0], (*fallback)[1]};
  const auto v = get_doubles(key, 2, fb);
  return {v[0], v[1]};
}

Eigen::MatrixXd YamlReader::get_matrix(const std::string& key) const {
  const YamlReader c = child(key);
  if (!c.is_sequence() || c.size() == 0) c.fail("must be a non-empty list of rows");
  const YamlReader first = c.item(0);
  if (!first.is_sequence() || first.size() == 0) first.fail("must be a list of numbers (a row)");
  const std::size_t cols = first.size();
  Eigen::MatrixXd M(static_cast<Eigen::Index>(c.size()), static_cast<Eigen::Index>(cols));
  for (std::size_t i = 0; i < c.size(); ++i) {
    const YamlReader row = c.item(i);
    if (!row.is_sequence()) row.fail("must be a list of numbers (a row)");
    if (row.size() != cols) row.fail(fmt::format("has {} entries, the first row has {}", row.size(), cols));
    for (std::size_t j = 0; j < cols; ++j)
      M(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = row.item(j).as_double();
  }
  return M;
}

}  // namespace flexarm::io
