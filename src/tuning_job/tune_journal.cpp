#include "flexarm/tuning_job/tune_journal.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "flexarm/core/error.hpp"
#include "flexarm/io/atomic_output.hpp"
#include "flexarm/io/json.hpp"

namespace flexarm {
namespace {
EvalStatus journal_status(const std::string& s) {
  if (const auto v = parse_eval_status(s)) return *v;
  throw InputError(fmt::format("status '{}' is not ok, infeasible or failed", s));
}
}  // namespace
namespace {

using nlohmann::json;

double number_or_nan(const json& j) { return j.is_null() ? std::numeric_limits<double>::quiet_NaN() : j.get<double>(); }

json to_json(const std::map<std::string, double>& m) {
  json j = json::object();
  for (const auto& [k, v] : m) j[k] = json_number(v);
  return j;
}
std::map<std::string, double> map_from(const json& j) {
  std::map<std::string, double> m;
  for (auto it = j.begin(); it != j.end(); ++it) m[it.key()] = number_or_nan(it.value());
  return m;
}

}  // namespace

/// FNV-1a (64 bit) of a line's text, as 16 hex digits: what a line's "check" holds.
std::string line_check(const std::string& text) {
  std::uint64_t h = 14695981039346656037ull;
  for (const char c : text) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  return fmt::format("{:016x}", h);
}

std::string journal_line(const JournalEntry& e) {
  json j;
  j["start"] = e.start;
  j["index"] = e.index;
  j["x"] = std::vector<double>(e.eval.x.data(), e.eval.x.data() + e.eval.x.size());
  j["status"] = to_string(e.eval.status);
  j["reason"] = e.eval.reason;
  j["objective"] = json_number(e.eval.objective);
  j["value"] = json_number(e.eval.value);
  j["wall_time_s"] = e.eval.wall_time_s;
  json sc = json::array();
  for (const auto& o : e.eval.scenarios)
    sc.push_back({{"name", o.name},
                  {"status", to_string(o.status)},
                  {"reason", o.reason},
                  {"objective", json_number(o.objective)},
                  {"wall_time_s", o.wall_time_s},
                  {"terms", to_json(o.terms)},
                  {"constraints", to_json(o.constraints)}});
  j["scenarios"] = sc;
  // The line's checksum over the rest of it: a line edited to another valid entry (a value by hand, a
  // bit flipped on disk) is refused on resume and merge instead of steering the replay.
  j["check"] = line_check(j.dump());
  return j.dump();
}

JournalEntry parse_journal_line(const std::string& line, const std::string& where) {
  JournalEntry e;
  try {
    json j = json::parse(line);
    if (!j.is_object() || !j.contains("check") || !j["check"].is_string())
      throw InputError(fmt::format("{}: a journal entry without its checksum (\"check\"): edited, or written by "
                                   "another version of flexarm",
                                   where));
    const std::string check = j["check"].get<std::string>();
    j.erase("check");
    if (line_check(j.dump()) != check)
      throw InputError(fmt::format("{}: the entry does not match its checksum: the line was edited or is corrupt "
                                   "(remove it and the lines after it to redo those evaluations)",
                                   where));
    e.start = j.at("start").get<int>();
    e.index = j.at("index").get<int>();
    const auto x = j.at("x").get<std::vector<double>>();
    e.eval.x = Eigen::Map<const Vec>(x.data(), static_cast<Eigen::Index>(x.size()));
    e.eval.status = journal_status(j.at("status").get<std::string>());
    e.eval.reason = j.at("reason").get<std::string>();
    e.eval.objective = number_or_nan(j.at("objective"));
    e.eval.value = number_or_nan(j.at("value"));
    e.eval.wall_time_s = j.at("wall_time_s").get<double>();
    for (const auto& s : j.at("scenarios")) {
      ScenarioOutcome o;
      o.name = s.at("name").get<std::string>();
      o.status = journal_status(s.at("status").get<std::string>());
      o.reason = s.at("reason").get<std::string>();
      o.objective = number_or_nan(s.at("objective"));
      o.wall_time_s = s.at("wall_time_s").get<double>();
      o.terms = map_from(s.at("terms"));
      o.constraints = map_from(s.at("constraints"));
      e.eval.scenarios.push_back(std::move(o));
    }
  } catch (const json::exception& ex) {
    throw InputError(fmt::format("{}: not a journal entry ({})", where, ex.what()));
  }
  return e;
}

std::vector<JournalEntry> read_journal(const std::string& path, int* torn) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(fmt::format("{}: cannot open the journal", path));
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<JournalEntry> out;
  if (torn) *torn = 0;
  size_t pos = 0;
  int line = 0;
  while (pos < text.size()) {
    ++line;
    const size_t end = text.find('\n', pos);
    if (end == std::string::npos) {  // no newline: the write was cut short
      if (torn) *torn = 1;
      break;
    }
    const std::string l = text.substr(pos, end - pos);
    if (!l.empty()) out.push_back(parse_journal_line(l, fmt::format("{}:{}", path, line)));
    pos = end + 1;
  }
  return out;
}

JournalWriter::JournalWriter(const std::string& path, const std::vector<JournalEntry>& keep) : path_(path) {
  std::string text;
  for (const auto& e : keep) text += journal_line(e) + "\n";
  write_file_atomic(path, text);
  file_ = std::fopen(path.c_str(), "ab");
  if (!file_) throw InputError(fmt::format("{}: cannot open the journal for appending", path));
}

JournalWriter::~JournalWriter() {
  if (file_) {
    ::fdatasync(::fileno(file_));  // the last lines (a destructor cannot report; append() did for the others)
    std::fclose(file_);
  }
}

void JournalWriter::append(const JournalEntry& e) {
  const std::string line = journal_line(e) + "\n";
  if (std::fwrite(line.data(), 1, line.size(), file_) != line.size() || std::fflush(file_) != 0)
    throw OutputError(fmt::format("{}: cannot write the journal: {}", path_, std::strerror(errno)));
  // Durable in batches: fdatasync at most once per second (an evaluation of the paper's jobs takes
  // ~0.1-1 s; a sync per line would cost more than a fast job's evaluations). A crash of the machine
  // loses at most the last second of evaluations, which --resume recomputes; a killed process loses none.
  const auto now = std::chrono::steady_clock::now();
  if (now - last_sync_ >= std::chrono::seconds(1)) {
    if (::fdatasync(::fileno(file_)) != 0)
      throw OutputError(fmt::format("{}: cannot write the journal to disk: {}", path_, std::strerror(errno)));
    last_sync_ = now;
  }
}

}  // namespace flexarm
