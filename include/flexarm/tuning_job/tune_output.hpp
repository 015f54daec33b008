#pragma once
/// @file What a tuning run writes beside its journal (docs/TUNING.md): summary.json (status, best
/// values, objective, evaluations, per-scenario terms and constraints before and after, per start),
/// history.csv (convergence: value and best-so-far per evaluation and start), scenarios.csv,
/// best.problem.yaml (the base problem with the best values, ready for simulate/run), the
/// convergence figure (plots/), and comparison/ (every scenario simulated with the start and the best
/// values: a run directory of `flexarm simulate`'s format with the overlay plots).
#include <filesystem>
#include <string>
#include <vector>

#include "flexarm/schema/run_output.hpp"
#include "flexarm/tuning_job/tune_search.hpp"

namespace flexarm {

struct TuneRunInfo {
  int shard_index{0}, shard_count{1};
  unsigned threads{1};
  std::vector<std::string> merged_from;  ///< merge: the shard directories
};

std::string tune_summary_json(const TuneJob& job, const TuneResult& result, const TuneRunInfo& info,
                              const std::vector<ControllerRun>& comparison);
std::string tune_history_csv(const TuneResult& result);
std::string tune_scenarios_csv(const TuneJob& job, const TuneResult& result);
/// The base problem with the values of x, fully resolved.
std::string tuned_problem_yaml(const TuneJob& job, const Vec& x);
/// run.json: the shard and threads of a run (what --resume needs besides job.yaml and the journal).
std::string tune_run_json(const TuneRunInfo& info);
TuneRunInfo read_tune_run_json(const std::filesystem::path& path);

/// Every scenario simulated with the start values ("start_<scenario>") and the best ("tuned_<scenario>").
std::vector<ControllerRun> compare_start_and_best(const TuneJob& job, const TuneResult& result, unsigned threads);

struct TuneWritten {
  std::string figures_note;      ///< why figures are missing (empty when drawn or not asked for)
  std::string comparison_table;  ///< flexarm run's metrics table of start vs tuned (empty without compare)
};

/// Writes every result file into `dir` (each atomically, summary.json last).
TuneWritten write_tune_results(const std::filesystem::path& dir, const TuneJob& job, const TuneResult& result,
                               const TuneRunInfo& info, bool plots, unsigned threads);

/// The text `flexarm tune` prints: best values against the start, per-scenario objective before and
/// after, evaluation counts and timing.
std::string tune_report(const TuneJob& job, const TuneResult& result);

}  // namespace flexarm
