#pragma once
// A YAML node that knows its file and key path, so that every error names the file,
// the line and column, the key and the offending value.
#include <array>
#include <initializer_list>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <yaml-cpp/yaml.h>

namespace flexarm::io {

/// What one YAML text may cost: the nodes its aliases add when expanded (an "alias bomb" of a few KB
/// expands to billions) and the nesting depth (yaml-cpp's parser recurses per level).
constexpr long kMaxYamlAliasNodes = 100000;
constexpr int kMaxYamlDepth = 64;

/// The one document of `text`, checked as every flexarm reader wants it: valid UTF-8, one document (a
/// second is refused, not ignored), aliases expanding to at most kMaxYamlAliasNodes nodes and nesting at
/// most kMaxYamlDepth deep (both counted by yaml-cpp's event parser before any node is built), every map
/// key a plain scalar given once. @throws InputError "where:line:column: ..." otherwise. An empty text is
/// a null node.
YAML::Node load_yaml_document(const std::string& text, const std::string& where);

class YamlReader {
 public:
  YamlReader(YAML::Node node, std::string file, std::string path)
      : node_(std::move(node)), file_(std::move(file)), path_(std::move(path)) {}

  /// Parses a whole file (or throws InputError naming it).
  static YamlReader load_file(const std::string& file);
  /// Parses YAML text; errors name `file` (a path or a description of where the text came from).
  static YamlReader load_text(const std::string& text, const std::string& file);

  const YAML::Node& node() const { return node_; }
  const std::string& path() const { return path_; }
  bool is_map() const { return node_.IsMap(); }
  bool is_sequence() const { return node_.IsSequence(); }
  bool has(const std::string& key) const { return node_.IsMap() && node_[key]; }
  std::size_t size() const { return node_.size(); }

  /// Fails unless this node is a map whose keys are all among `allowed`.
  void expect_map(std::initializer_list<const char*> allowed) const;
  void expect_map(const std::vector<std::string>& allowed) const;
  /// Fails unless this node is a sequence (of `count` items if count >= 0).
  void expect_sequence(long count = -1) const;

  YamlReader child(const std::string& key) const;  ///< must exist
  YamlReader item(std::size_t i) const;

  double as_double() const;  ///< finite number
  long as_integer() const;
  bool as_bool() const;
  std::string as_string() const;

  double get_double(const std::string& key, std::optional<double> fallback = std::nullopt) const;
  long get_integer(const std::string& key, std::optional<long> fallback = std::nullopt) const;
  bool get_bool(const std::string& key, std::optional<bool> fallback = std::nullopt) const;
  std::string get_string(const std::string& key, std::optional<std::string> fallback = std::nullopt) const;
  std::vector<double> get_doubles(const std::string& key, long count,
                                  std::optional<std::vector<double>> fallback = std::nullopt) const;
  /// A matrix as a list of equal-length rows of numbers.
  Eigen::MatrixXd get_matrix(const std::string& key) const;
  std::array<double, 2> get_pair(const std::string& key, std::optional<std::array<double, 2>> fallback = std::nullopt) const;

  /// Throws InputError "file:line:col: key 'path': message".
  [[noreturn]] void fail(const std::string& message) const;
  std::string location() const;

 private:
  YAML::Node node_;
  std::string file_, path_;
};

}  // namespace flexarm::io
