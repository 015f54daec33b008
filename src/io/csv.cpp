#include "flexarm/io/csv.hpp"

#include <cmath>
#include <algorithm>
#include <fstream>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "flexarm/core/error.hpp"
#include "flexarm/io/input_file.hpp"

namespace flexarm {
namespace {

/// One line of a log, at most kMaxCsvLineBytes long (std::getline would take a 289 MB "header" whole).
/// @return false at the end of the file.
bool read_line(std::istream& in, std::string& line, const std::string& path, long row) {
  constexpr std::streamsize kMaxCsvLineBytes = 1 << 20;
  static thread_local std::vector<char> buf(static_cast<size_t>(kMaxCsvLineBytes) + 1);
  line.clear();
  in.getline(buf.data(), kMaxCsvLineBytes + 1);
  const std::streamsize got = in.gcount();
  if (in.fail() && !in.eof() && got == kMaxCsvLineBytes)
    throw InputError(fmt::format("{}:{}: the line is longer than {} bytes (is this a CSV log?)", path, row,
                                 kMaxCsvLineBytes));
  if (got == 0 && !in) return false;
  line.assign(buf.data(), static_cast<size_t>(std::max<std::streamsize>(0, got - (in.eof() ? 0 : 1))));
  if (in.eof()) in.clear(std::ios::eofbit);  // the last line without its newline: read, then the end
  return true;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) {
    const auto b = cell.find_first_not_of(" \t\r");
    const auto e = cell.find_last_not_of(" \t\r");
    out.push_back(b == std::string::npos ? "" : cell.substr(b, e - b + 1));
  }
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

/// The header row: a UTF-8 byte-order mark is dropped (it would hide the first column's name), and
/// a column name given twice is an error (which one would be read?).
std::vector<std::string> header_cells(const std::string& path, std::string line) {
  if (line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);
  require_utf8(line, path);
  const auto cells = split(line);
  std::set<std::string> seen;
  for (const auto& c : cells)
    if (!c.empty() && !seen.insert(c).second)
      throw InputError(fmt::format("{}:1: column '{}' appears twice in the header", path, c));
  return cells;
}

}  // namespace

std::string to_csv(const Table& log) {
  std::string out;
  for (size_t i = 0; i < log.columns.size(); ++i) out += (i ? "," : "") + log.columns[i];
  out += '\n';
  fmt::memory_buffer buf;
  for (const auto& row : log.rows) {
    for (size_t i = 0; i < row.size(); ++i) {
      if (i) buf.push_back(',');
      fmt::format_to(std::back_inserter(buf), "{:.10g}", row[i]);
    }
    buf.push_back('\n');
  }
  out.append(buf.data(), buf.size());
  return out;
}

namespace {
/// Every row has the header's number of cells: a row with more is a shifted or merged line, never
/// silently cut; one with fewer is missing values.
void check_row_width(const std::string& path, long row, size_t cells, size_t header) {
  if (cells != header)
    throw InputError(fmt::format("{}:{}: {} cells in this row, the header has {} columns", path, row, cells, header));
}

double parse_cell(const std::string& path, long row, const std::string& name, const std::string& s) {
  // Decimal numbers only: std::stod also reads hexadecimal (0x10, 0x1p3), which has an x or a p, and a
  // decimal number, inf or nan has neither. (A character test: this runs for every cell of a log.)
  if (s.find_first_of("xXpP") != std::string::npos)
    throw InputError(fmt::format("{}:{}: column '{}': not a number: '{}' (decimal numbers only)", path, row, name, s));
  size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(s, &used);
  } catch (...) {
    used = 0;
  }
  if (used == 0 || used != s.size())
    throw InputError(fmt::format("{}:{}: column '{}': not a number: '{}'", path, row, name, s));
  if (!std::isfinite(v)) throw InputError(fmt::format("{}:{}: column '{}': not finite: '{}'", path, row, name, s));
  return v;
}

/// Every data row after the header (blank lines skipped; the row numbers count the header as row 1),
/// checked against the header's width: f(row, the cells at idx, parsed as named).
template <class F>
void for_each_row(std::ifstream& in, const std::string& path, size_t width, const std::vector<size_t>& idx,
                  const std::vector<std::string>& names, F&& f) {
  std::string line;
  std::vector<double> r(idx.size());
  long row = 1;
  while (read_line(in, line, path, row + 1)) {
    ++row;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const auto cells = split(line);
    check_row_width(path, row, cells.size(), width);
    for (size_t k = 0; k < idx.size(); ++k) {
      if (idx[k] >= cells.size())
        throw InputError(fmt::format("{}:{}: column '{}' is missing in this row", path, row, names[k]));
      r[k] = parse_cell(path, row, names[k], cells[idx[k]]);
    }
    f(row, r);
  }
}
}  // namespace

Mat read_csv_columns(const std::string& path, const std::vector<std::string>& names) {
  for (size_t i = 0; i < names.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (names[i] == names[j]) throw InputError(fmt::format("{}: column '{}' is asked for twice", path, names[i]));
  std::ifstream in = open_input(path, "log", kMaxDataInputBytes);
  std::string line;
  if (!read_line(in, line, path, 1)) throw InputError(fmt::format("{}: empty file (expected a header row)", path));
  const auto header = header_cells(path, line);
  std::vector<size_t> idx;
  for (const auto& n : names) {
    const auto it = std::find(header.begin(), header.end(), n);
    if (it == header.end()) throw InputError(fmt::format("{}:1: missing column '{}' in the header '{}'", path, n, printable(line)));
    idx.push_back(static_cast<size_t>(it - header.begin()));
  }
  std::vector<std::vector<double>> rows;
  for_each_row(in, path, header.size(), idx, names, [&](long, const std::vector<double>& r) { rows.push_back(r); });
  Mat M(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(names.size()));
  for (size_t i = 0; i < rows.size(); ++i)
    for (size_t k = 0; k < names.size(); ++k) M(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) = rows[i][k];
  return M;
}

TorqueRows read_torque_profile(const std::string& path) {
  std::ifstream in = open_input(path, "torque profile", kMaxDataInputBytes);
  std::string line;
  if (!read_line(in, line, path, 1)) throw InputError(fmt::format("{}: empty file (expected a header t,tau1,tau2)", path));
  const auto header = header_cells(path, line);
  int it = -1, i1 = -1, i2 = -1;
  for (size_t i = 0; i < header.size(); ++i) {
    if (header[i] == "t") it = static_cast<int>(i);
    if (header[i] == "tau1") i1 = static_cast<int>(i);
    if (header[i] == "tau2") i2 = static_cast<int>(i);
  }
  for (auto [idx, name] : {std::pair{it, "t"}, std::pair{i1, "tau1"}, std::pair{i2, "tau2"}})
    if (idx < 0) throw InputError(fmt::format("{}:1: missing column '{}' in the header '{}'", path, name, printable(line)));
  std::vector<double> times;
  std::vector<Vec2> taus;
  const std::vector<size_t> idx{static_cast<size_t>(it), static_cast<size_t>(i1), static_cast<size_t>(i2)};
  for_each_row(in, path, header.size(), idx, {"t", "tau1", "tau2"}, [&](long row, const std::vector<double>& v) {
    const double t = v[0];
    if (times.empty() && t < 0)
      throw InputError(fmt::format("{}:{}: column 't': the profile starts at t = {}, before the simulation (t >= 0)",
                                   path, row, t));
    if (!times.empty() && !(t > times.back()))
      throw InputError(fmt::format("{}:{}: column 't': times must increase strictly, got {} after {}", path, row, t,
                                   times.back()));
    times.push_back(t);
    taus.emplace_back(v[1], v[2]);
  });
  if (times.empty()) throw InputError(fmt::format("{}: no data rows", path));
  return {std::move(times), std::move(taus)};
}

Mat read_whitespace_columns(const std::string& path, const std::vector<std::string>& names) {
  std::ifstream in = open_input(path, "log", kMaxDataInputBytes);
  std::vector<std::vector<double>> rows;
  std::string line;
  long row = 0;
  while (read_line(in, line, path, row + 1)) {
    ++row;
    std::stringstream ss(line);
    std::vector<std::string> cells;
    for (std::string c; ss >> c;) cells.push_back(c);
    if (cells.empty()) continue;
    if (cells.size() != names.size())
      throw InputError(fmt::format("{}:{}: {} values, expected {} (columns {})", path, row, cells.size(), names.size(),
                                   fmt::join(names, ",")));
    std::vector<double> r;
    for (size_t j = 0; j < cells.size(); ++j) r.push_back(parse_cell(path, row, names[j], cells[j]));
    rows.push_back(std::move(r));
  }
  if (rows.empty()) throw InputError(fmt::format("{}: no data rows", path));
  Mat M(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(names.size()));
  for (size_t i = 0; i < rows.size(); ++i)
    for (size_t j = 0; j < names.size(); ++j) M(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = rows[i][j];
  return M;
}

std::vector<std::string> read_csv_header(const std::string& path) {
  std::ifstream in = open_input(path, "log", kMaxDataInputBytes);
  std::string line;
  if (!read_line(in, line, path, 1) || line.find_first_not_of(" \t\r") == std::string::npos)
    throw InputError(fmt::format("{}: empty file (expected a header row)", path));
  return header_cells(path, line);
}

double uniform_sample_time(const std::string& path, const Vec& t) {
  if (t.size() < 2) throw InputError(fmt::format("{}: {} rows: too few to have a sample time", path, t.size()));
  const double dt = t(1) - t(0);
  for (Eigen::Index i = 1; i < t.size(); ++i) {
    const double step = t(i) - t(i - 1);
    if (!(step > 0))
      throw InputError(fmt::format("{}:{}: column 't': time {} does not increase (previous {})", path, i + 2, t(i),
                                   t(i - 1)));
    if (std::abs(step - dt) > 1e-6 * dt)
      throw InputError(fmt::format("{}:{}: column 't': time step {:.9g} differs from the first one {:.9g} (gap or "
                                   "jitter): the record is not uniformly sampled; cut it into uniform pieces",
                                   path, i + 2, step, dt));
  }
  return dt;
}

}  // namespace flexarm
