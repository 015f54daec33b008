#pragma once
/// @file The journal of a tuning run (`journal.jsonl` in its run directory): one JSON line per
/// evaluation — start, index, parameters, objective terms and constraints per scenario, status, value —
/// written and flushed before the search sees the value, so a kill (Ctrl-C, kill -9) loses at most the
/// evaluation in flight; fdatasync'ed at most once per second, so a machine crash loses at most the
/// last second. `--resume` and `merge` read it back and replay it (tuning/tune_search.hpp).
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "flexarm/tuning_job/tune_evaluator.hpp"

namespace flexarm {

struct JournalEntry {
  int start{-1};  ///< -1: the start point's reference evaluation
  int index{-1};  ///< evaluation number within the start
  TuneEvaluation eval;
};

/// The JSON line of an entry (no newline); doubles round-trip exactly.
std::string journal_line(const JournalEntry& entry);
/// @throws InputError naming the line when it is not a journal entry.
JournalEntry parse_journal_line(const std::string& line, const std::string& where);

/// Every complete entry of a journal. A last line without its newline (torn by a kill during the
/// write) is dropped and counted in `torn`; any other bad line is an error naming file and line.
std::vector<JournalEntry> read_journal(const std::string& path, int* torn = nullptr);

/// Appends entries, each flushed to the kernel before append() returns (a process kill cannot lose it;
/// a power failure can lose what the kernel had not written yet).
class JournalWriter {
 public:
  /// Rewrites the journal to `keep` (atomically: temporary file and rename), then opens it for appending.
  JournalWriter(const std::string& path, const std::vector<JournalEntry>& keep);
  ~JournalWriter();
  JournalWriter(const JournalWriter&) = delete;
  JournalWriter& operator=(const JournalWriter&) = delete;
  void append(const JournalEntry& entry);

 private:
  std::string path_;
  std::FILE* file_{nullptr};
  std::chrono::steady_clock::time_point last_sync_{};  ///< appends are fdatasync'ed at most once per second
};

}  // namespace flexarm
