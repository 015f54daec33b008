#include "flexarm/io/gnuplot.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "flexarm/core/error.hpp"
#include "flexarm/io/atomic_output.hpp"
#include "flexarm/io/process.hpp"
#include "flexarm/io/script_string.hpp"

namespace flexarm {
namespace {

namespace fs = std::filesystem;

/// A PNG is complete when it ends with the IEND chunk (its last 12 bytes: length 0, "IEND", the CRC
/// AE 42 60 82): a full disk leaves a 0-byte or cut file, which gnuplot does not always report.
bool complete_png(const fs::path& png) {
  std::error_code ec;
  const auto size = fs::file_size(png, ec);
  if (ec || size < 12) return false;
  std::ifstream in(png, std::ios::binary);
  in.seekg(-8, std::ios::end);
  char tail[8] = {};
  in.read(tail, 8);
  return in && std::string(tail, 8) == std::string("IEND\xAE\x42\x60\x82", 8);
}

/// The last lines of gnuplot's log (the staged folder holding it is removed with a failed run).
std::string gnuplot_messages(const fs::path& log) {
  std::ifstream in(log);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  if (text.empty()) return "none";
  if (text.size() > 300) text = "..." + text.substr(text.size() - 300);
  for (auto& c : text)
    if (c == '\n') c = ' ';
  return text;
}

}  // namespace

std::string gnuplot_header(const std::string& png, int w, int h) {
  // `reset` first: one gnuplot process draws several scripts, and a range or log scale one script sets
  // (the payload figure's yrange [0:*]) must not carry over into the next (it cut every overlay's
  // negative half).
  return fmt::format(
      "reset\nset terminal pngcairo noenhanced size {},{} font 'Sans,9'\nset output {}\nset datafile separator ','\n"
      "set datafile columnheaders\nset grid\nset key top right\n",
      w, h, script_string(png));
}

std::vector<std::filesystem::path> script_outputs(const std::string& script, const std::filesystem::path& dir) {
  std::vector<fs::path> out;
  const std::string key = "set output '";
  for (size_t pos = script.find(key); pos != std::string::npos; pos = script.find(key, pos + 1)) {
    std::string path;
    size_t k = pos + key.size();
    for (; k < script.size(); ++k) {
      if (script[k] != '\'') {
        path += script[k];
      } else if (k + 1 < script.size() && script[k + 1] == '\'') {
        path += '\'';
        ++k;
      } else {
        break;
      }
    }
    if (k < script.size()) out.push_back(dir / path);
  }
  return out;
}

void require_figures(const std::vector<std::filesystem::path>& pngs, const std::filesystem::path& log) {
  std::vector<std::string> bad;
  for (const auto& p : pngs)
    if (!complete_png(p)) bad.push_back(p.filename().string());
  if (!bad.empty())
    throw OutputError(fmt::format("{} figure(s) missing or incomplete ({}{}): disk full, or gnuplot failed (its "
                                  "messages: {}); --no-plots skips the figures",
                                  bad.size(), fmt::join(bad.begin(), bad.begin() + std::min<size_t>(bad.size(), 4), ", "),
                                  bad.size() > 4 ? ", ..." : "", gnuplot_messages(log)));
}

Table drawing_table(const Table& log, const std::vector<std::string>& columns, size_t max_rows) {
  Table out;
  out.columns = {"t"};
  std::vector<int> idx = {log.column("t")};
  for (const auto& c : columns)
    if (c != "t" && log.column(c) >= 0 && std::find(out.columns.begin(), out.columns.end(), c) == out.columns.end()) {
      out.columns.push_back(c);
      idx.push_back(log.column(c));
    }
  if (idx[0] < 0) return out;
  const size_t n = log.rows.size(), buckets = std::max<size_t>(1, max_rows / 2);
  if (n <= max_rows) {  // small enough: every row, only the drawn columns
    for (const auto& r : log.rows) {
      std::vector<double> row;
      for (const int i : idx) row.push_back(r[static_cast<size_t>(i)]);
      out.rows.push_back(std::move(row));
    }
    return out;
  }
  // Min–max decimation: per bucket of consecutive rows, one row of each column's minimum at the
  // bucket's first time and one of its maximum at its last, so a line through them covers exactly
  // what the full signal covers in that bucket (a bucket is narrower than a pixel; peaks survive).
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (size_t b = 0; b < buckets; ++b) {
    const size_t lo = b * n / buckets, hi = (b + 1) * n / buckets;
    if (lo >= hi) continue;
    std::vector<double> mn(idx.size(), nan), mx(idx.size(), nan);
    for (size_t k = lo; k < hi; ++k)
      for (size_t j = 1; j < idx.size(); ++j) {
        const double v = log.rows[k][static_cast<size_t>(idx[j])];
        if (std::isnan(v)) continue;
        mn[j] = std::isnan(mn[j]) ? v : std::min(mn[j], v);
        mx[j] = std::isnan(mx[j]) ? v : std::max(mx[j], v);
      }
    mn[0] = log.rows[lo][static_cast<size_t>(idx[0])];
    mx[0] = log.rows[hi - 1][static_cast<size_t>(idx[0])];
    out.rows.push_back(std::move(mn));
    out.rows.push_back(std::move(mx));
  }
  return out;
}

std::string run_gnuplot(const std::filesystem::path& dir, const std::string& name, const std::string& script) {
  if (!program_on_path("gnuplot")) return "gnuplot not found: no figure";
  write_file_atomic(dir / (name + ".gp"), script);
  const int status = wait_program(start_program({"gnuplot", name + ".gp"}, dir, dir / "gnuplot.log"));
  require_figures(script_outputs(script, dir), dir / "gnuplot.log");
  if (status != 0) return "gnuplot failed (see gnuplot.log)";
  return {};
}

}  // namespace flexarm
