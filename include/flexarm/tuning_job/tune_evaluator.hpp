#pragma once
/// @file One evaluation of a tuning job: the variables applied to every scenario's problem, the
/// scenarios simulated in parallel (one simulator workspace and controller per scenario, so the result
/// does not depend on the number of threads), the objective terms and constraints of each run, and
/// the score the search minimises (docs/TUNING.md):
///   scenario objective J_s = Σ w_k T_k,s / T_k,s(start) / Σ w_k   (normalise: start; terms that are
///                            zero at the start are left out of that scenario), or Σ w_k T_k,s (none);
///   J = mean_s J_s or max_s J_s;
///   value = J                                    when every constraint holds,
///         = max(J, J_start) + S (1 + Σ violations)  when one does not (S = |J_start|, or 1 if that is 0),
///         = J_start + 1000 S                     when an evaluation fails (invalid problem, integrator).
/// An infeasible point therefore never scores better than the (feasible) start, so the best point is
/// always feasible, and the violation still tells the search the way back.
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "flexarm/tuning_job/tune_job.hpp"

namespace flexarm {

struct SimulationResult;

/// An evaluation's (or one scenario's) outcome: every constraint met, a constraint violated, or not
/// simulated to the end (integrator failure, a non-finite term, an invalid candidate).
enum class EvalStatus { kOk, kInfeasible, kFailed };
const char* to_string(EvalStatus s);  ///< ok | infeasible | failed
std::optional<EvalStatus> parse_eval_status(const std::string& s);

struct ScenarioOutcome {
  std::string name;
  EvalStatus status{EvalStatus::kOk};
  std::string reason;        ///< the violated constraints, or why it failed
  std::map<std::string, double> terms;        ///< every objective term (empty if not simulated)
  std::map<std::string, double> constraints;  ///< value ≤ 0 when satisfied
  double objective{0.0};                      ///< J_s (NaN if not simulated)
  double wall_time_s{0.0};
  /// The run itself (log and statistics) when it was simulated to the end, for the comparison of the
  /// start and the best point (tune_output), so that it does not simulate them again; the search keeps it
  /// only for those two (run_tune), the journal never.
  std::shared_ptr<const SimulationResult> run;
};

struct TuneEvaluation {
  Vec x;
  EvalStatus status{EvalStatus::kOk};
  std::string reason;
  double objective{0.0};  ///< J (NaN when a scenario was not simulated)
  double value{0.0};      ///< what the search minimises
  std::vector<ScenarioOutcome> scenarios;
  double wall_time_s{0.0};
  bool replayed{false};  ///< taken from the journal instead of simulated
};

class TuneEvaluator {
 public:
  /// `threads` = how many scenarios are simulated at once.
  TuneEvaluator(const TuneJob& job, unsigned threads);

  /// Evaluates the start point and makes it the reference of the normalisation and the penalty.
  /// @throws InputError when the start fails or violates a constraint (naming scenario and constraint).
  TuneEvaluation calibrate();
  /// Sets the reference from an evaluation of the start point recorded earlier (resume, merge).
  void set_reference(const TuneEvaluation& start);

  /// Simulates and scores x (never throws for a bad point: it becomes a failed evaluation).
  TuneEvaluation evaluate(const Vec& x) const;
  /// Recomputes objective and value of an evaluation from its scenarios' terms and constraints.
  void score(TuneEvaluation& e) const;

  double reference_objective() const { return ref_objective_; }
  const TuneJob& job() const { return job_; }

 private:
  ScenarioOutcome run_scenario(size_t s, const Vec& x) const;
  /// Every scenario at x, in parallel, not yet scored.
  TuneEvaluation simulate_all(const Vec& x) const;

  const TuneJob& job_;
  unsigned threads_;
  bool calibrated_{false};
  std::vector<std::map<std::string, double>> ref_terms_;
  double ref_objective_{0.0};
};

/// Constraint values above this count as violated (they are ratios − 1 or a spectral radius − 1).
inline constexpr double kConstraintTolerance = 1e-9;

}  // namespace flexarm
