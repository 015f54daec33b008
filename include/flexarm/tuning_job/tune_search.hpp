#pragma once
/// @file The multi-start search of a tuning job. Start 0 begins at the initial values, start s ≥ 1 at
/// a point drawn uniformly in the (log-)box from the job's seed and s; start s runs the job's NLopt
/// algorithm with seed + s. Every evaluation goes through a cache keyed by the exact bits of x, filled
/// first from earlier journal entries: a resumed run replays the journaled values instead of
/// simulating, so the deterministic search retraces its path and ends where the uninterrupted run
/// would have ended (unless a time limit stopped it). `--shard i/N` runs the starts s ≡ i (mod N);
/// `merge` replays the union of the shards' journals with every start and nothing left to simulate.
#include <functional>
#include <string>
#include <vector>

#include "flexarm/core/status.hpp"

#include "flexarm/tuning_job/tune_journal.hpp"

namespace flexarm {

struct TuneProgress {
  const JournalEntry* entry{nullptr};  ///< the evaluation just done (entry->eval.replayed if from the journal)
  int evaluations{0};                  ///< done so far, replayed included
  int budget{0};                       ///< at most this many (the reference + max_evaluations per start)
  double best_value{0.0};
  double elapsed_s{0.0};
};

struct TuneRunOptions {
  unsigned threads{1};  ///< scenarios simulated at once
  int shard_index{0}, shard_count{1};
  std::vector<JournalEntry> replay;  ///< earlier evaluations (resume, merge)
  bool replay_only{false};           ///< merge: a point missing from `replay` is an error, not a simulation
  std::function<void(const TuneProgress&)> on_evaluation;  ///< journal and progress (called in order)
};

struct StartOutcome {
  int start{0};
  Vec x0;
  std::string nlopt_result;  ///< NLopt's result name
  int evaluations{0};
  /// ok (points evaluated, NLopt ended normally), not_searched (NLopt evaluated no point) or NLopt's
  /// failure (OptimizeResult::outcome); the message: NLopt's result.
  Status outcome;
  TuneEvaluation best;
  std::vector<double> values;        ///< value of each evaluation, in order
  std::vector<EvalStatus> statuses;  ///< and its status
};

/// ok: the best point is feasible (it is at worst the start); no_feasible_point otherwise.
/// kNotSearched: there were starts, and NLopt evaluated no point in any of them (its status, in each
/// start's outcome, says why); the best point is then only the start point.
enum class TuneStatus { kOk, kNoFeasiblePoint, kNotSearched };
const char* to_string(TuneStatus s);

struct TuneResult {
  TuneStatus status{TuneStatus::kOk};
  std::string message;  ///< why, when not ok (empty when ok)
  Status outcome() const { return status_of(status, message); }
  TuneEvaluation start_point;  ///< the reference: the initial values
  TuneEvaluation best;
  std::vector<StartOutcome> starts;
  int evaluations{0}, simulated{0}, replayed{0};
  int failed{0}, infeasible{0};        ///< evaluations with that status
  double simulation_time_s{0.0};       ///< summed wall time of the simulated scenarios
  int simulations{0};                  ///< scenario simulations run (not replayed)
  double time_s{0.0};
};

/// The starts of shard i of N.
std::vector<int> shard_starts(int starts, int shard_index, int shard_count);
/// Where start s begins.
Vec start_point(const TuneJob& job, int start);

/// Runs (or replays) the search. @throws InputError when the start point is infeasible, or, with
/// replay_only, when a point of the search is missing from the journals (naming the start).
TuneResult run_tune(const TuneJob& job, const TuneRunOptions& options);

}  // namespace flexarm
