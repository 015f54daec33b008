#pragma once
/// @file A named-column numeric table (simulation logs, learning traces).
#include <string>
#include <vector>

namespace flexarm {

struct Table {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  /// Column index by name, or -1.
  int column(const std::string& name) const {
    for (size_t i = 0; i < columns.size(); ++i)
      if (columns[i] == name) return static_cast<int>(i);
    return -1;
  }
  /// One column's values (empty if absent).
  std::vector<double> values(const std::string& name) const {
    std::vector<double> v;
    const int c = column(name);
    if (c < 0) return v;
    v.reserve(rows.size());
    for (const auto& r : rows) v.push_back(r[static_cast<size_t>(c)]);
    return v;
  }
};

}  // namespace flexarm
