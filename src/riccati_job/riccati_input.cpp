#include "flexarm/riccati_job/riccati_input.hpp"

#include <filesystem>
#include <cmath>
#include <fstream>
#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include "flexarm/core/error.hpp"
#include "flexarm/io/input_file.hpp"
#include "flexarm/io/yaml_reader.hpp"
#include "flexarm/riccati/riccati.hpp"

namespace flexarm {
namespace {

// YAML is a superset of JSON: read both with yaml-cpp, so that line numbers are available for errors.
Mat matrix(const YAML::Node& root, const std::string& file, const char* key, bool required) {
  const YAML::Node n = root[key];
  if (!n || n.IsNull()) {
    if (required) throw InputError(fmt::format("{}: missing required key '{}'", file, key));
    return Mat();
  }
  auto where = [&](const YAML::Node& x) { return fmt::format("{}:{}", file, x.Mark().line + 1); };
  if (!n.IsSequence() || n.size() == 0)
    throw InputError(fmt::format("{}: key '{}': must be a non-empty list of rows", where(n), key));
  const size_t rows = n.size();
  const size_t cols = n[0].IsSequence() ? n[0].size() : 0;
  if (cols == 0) throw InputError(fmt::format("{}: key '{}': rows must be lists of numbers", where(n), key));
  Mat M(rows, cols);
  for (size_t i = 0; i < rows; ++i) {
    if (!n[i].IsSequence() || n[i].size() != cols)
      throw InputError(fmt::format("{}: key '{}' row {}: has {} entries, expected {}", where(n[i]), key, i,
                                   n[i].IsSequence() ? n[i].size() : 0, cols));
    for (size_t j = 0; j < cols; ++j)  // decimal and finite, as in every reader (010, 0x10, .nan refused)
      M(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) =
          io::YamlReader(n[i][j], file, fmt::format("{}[{}][{}]", key, i, j)).as_double();
  }
  return M;
}

}  // namespace

RiccatiInput load_riccati_input(const std::string& path) {
  const std::string text = read_input_text(path, "Riccati input", kMaxTextInputBytes);
  // One document, no key twice, aliases and nesting bounded: the problem reader's checks.
  const YAML::Node root = io::load_yaml_document(text, path);
  if (!root.IsMap()) throw InputError(fmt::format("{}: must be an object with keys A, B, Q, R", path));
  // The keys of the CAREX/DAREX collection files (ours read A, B, Q, R, S and X_known; the rest describe
  // the example), of the shared learning runs, and flexarm's own. Any other key is a typo that would be silently ignored.
  static const std::set<std::string> known{
      "name", "collection", "example", "description", "reference", "equation", "n", "m", "p", "params",
      "A", "B", "C", "Q", "R", "S", "G", "W", "Q0", "X_known", "X_known_source", "X_known_note", "X_partial",
      "X_stated_BB02AD", "storage",
      // the learning runs of ../shared/data/rl (their data and printed results are not read here)
      "id", "computed_here", "paper", "problem", "source", "where_found", "algorithm", "x0", "data",
      "exploration_noise", "stopping", "printed_output",
      // flexarm's own
      "kind", "time_domain", "discount", "discount_rate", "initial_gain_K0"};
  for (auto it = root.begin(); it != root.end(); ++it) {
    const std::string key = it->first.IsScalar() ? it->first.Scalar() : "?";
    if (!it->first.IsScalar() || !known.count(key))
      throw InputError(fmt::format("{}:{}: unknown key '{}' (flexarm reads A, B, Q, R, S, X_known, kind, "
                                   "time_domain, discount, discount_rate, initial_gain_K0, and the collection's "
                                   "descriptive keys)",
                                   path, it->first.Mark().line + 1, key));
  }
  RiccatiInput out;
  if (root["name"] && !root["name"].IsScalar())
    throw InputError(fmt::format("{}:{}: key 'name': must be a string", path, root["name"].Mark().line + 1));
  out.name = root["name"] ? root["name"].Scalar() : std::filesystem::path(path).stem().string();
  auto& p = out.problem;
  p.A = matrix(root, path, "A", true);
  p.B = matrix(root, path, "B", true);
  p.Q = matrix(root, path, "Q", true);
  p.R = matrix(root, path, "R", true);
  p.S = matrix(root, path, "S", false);
  std::string domain = "continuous";
  if (root["collection"] && root["collection"].IsScalar()) {
    const std::string c = root["collection"].Scalar();
    if (c.rfind("DAREX", 0) == 0) domain = "discrete";
  }
  std::string given;  // kind and time_domain are one setting: both given, they must agree
  for (const char* k : {"kind", "time_domain"}) {
    if (!root[k]) continue;
    const std::string v = io::YamlReader(root[k], path, k).as_string();
    if (!given.empty() && v != given)
      throw InputError(fmt::format("{}:{}: key 'time_domain': '{}' contradicts kind '{}' (they are one setting; give "
                                   "one of them)",
                                   path, root[k].Mark().line + 1, v, given));
    given = domain = v;
  }
  if (domain != "continuous" && domain != "discrete")
    throw InputError(fmt::format("{}: key 'kind' (or 'time_domain'): must be 'continuous' or 'discrete', got '{}'", path,
                                 domain));
  p.domain = domain == "discrete" ? TimeDomain::kDiscrete : TimeDomain::kContinuous;
  if (root["discount"] && !root["discount"].IsNull()) {
    p.discount = io::YamlReader(root["discount"], path, "discount").as_double();
    if (!(p.discount > 0 && p.discount <= 1))
      throw InputError(fmt::format("{}: key 'discount': must be in (0, 1], got {}", path, p.discount));
  }
  if (root["discount_rate"] && !root["discount_rate"].IsNull()) {
    p.discount_rate = io::YamlReader(root["discount_rate"], path, "discount_rate").as_double();
    if (!(std::isfinite(p.discount_rate) && p.discount_rate >= 0))
      throw InputError(fmt::format("{}: key 'discount_rate': must be finite and >= 0, got {}", path, p.discount_rate));
  }
  const Mat X = matrix(root, path, "X_known", false);
  if (X.size()) out.X_known = X;
  out.K0 = matrix(root, path, "initial_gain_K0", false);
  const auto n = p.A.rows(), m = p.B.cols();
  auto check = [&](const Mat& M, Eigen::Index r, Eigen::Index c, const char* key) {
    if (M.size() && (M.rows() != r || M.cols() != c))
      throw InputError(fmt::format("{}: key '{}' is {}x{}, expected {}x{} (A is {}x{}, B has {} columns)", path, key,
                                   M.rows(), M.cols(), r, c, n, n, m));
  };
  check(p.A, n, n, "A");
  check(p.B, n, m, "B");
  check(p.Q, n, n, "Q");
  check(p.R, m, m, "R");
  check(p.S, n, m, "S");
  check(out.K0, m, n, "initial_gain_K0");
  if (out.X_known) check(*out.X_known, n, n, "X_known");
  if (const std::string why = invalid_riccati_problem(p); !why.empty()) throw InputError(fmt::format("{}: {}", path, why));
  return out;
}

}  // namespace flexarm
