#pragma once
/// @file Bound-constrained minimisation of a black-box objective with NLopt (the gain search's engine).
/// The search runs in the unit cube: each variable is mapped linearly, or logarithmically when asked,
/// from [lower, upper] to [0, 1], so that one tolerance and one initial step fit every variable and
/// DIRECT's box is meaningful. The objective may throw or return a non-finite value: that evaluation is
/// recorded as failed with its reason and given `failure_value` (never an abort; NLopt's C++ wrapper
/// would swallow the exception and stop, so the adapter uses the C API). The best successful point is
/// tracked by the adapter, so a roundoff-limited or forced stop keeps it. A point NLopt asks for at the
/// start's image in the cube is evaluated at x0 itself (x0 mapped there and back can differ in the last
/// bit, and a caller that caches evaluations by x would miss it). Every random draw of NLopt's
/// stochastic algorithms comes from `seed` (nlopt_srand: a process-wide generator, so one search at a
/// time per process).
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "flexarm/core/status.hpp"
#include "flexarm/core/types.hpp"

namespace flexarm {

struct SearchSpace {
  Vec lower, upper;
  std::vector<bool> log_scale;  ///< per variable; empty = all linear (log needs lower > 0)
};

struct OptimizerSettings {
  std::string algorithm{"LN_BOBYQA"};  ///< an NLopt name: LN_BOBYQA, LN_COBYLA, LN_SBPLX, LN_NELDERMEAD,
                                       ///< GN_DIRECT_L, GN_CRS2_LM, GN_ISRES, GN_ESCH, G_MLSL_LDS, ...
  std::string local_algorithm{"LN_BOBYQA"};  ///< the local optimiser (LN_*) of the MLSL algorithms
  int max_evaluations{200};
  double max_time_s{0.0};      ///< 0: no limit
  double xtol_rel{1e-8};       ///< in the unit cube
  double ftol_rel{0.0};
  double initial_step{0.1};    ///< local algorithms, in the unit cube
  std::uint64_t seed{1};
  double failure_value{1e12};  ///< what a failed evaluation counts as
};

struct EvaluationRecord {
  int index{0};
  Vec x;
  double value{0.0};
  bool ok{true};
  std::string reason;  ///< why the evaluation failed
};

struct OptimizeResult {
  bool found{false};         ///< at least one successful evaluation
  std::string nlopt_result;  ///< NLopt's result name (e.g. XTOL_REACHED, MAXEVAL_REACHED, ROUNDOFF_LIMITED)
  /// ok (a successful evaluation, NLopt ended normally), no_successful_evaluation or nlopt_failure
  /// (FAILURE, INVALID_ARGS, OUT_OF_MEMORY, ROUNDOFF_LIMITED, FORCED_STOP); the message: NLopt's result.
  Status outcome() const;
  Vec best_x;
  double best_value{0.0};
  int evaluations{0}, failures{0};
  std::vector<EvaluationRecord> history;
  double time_s{0.0};
};

using Objective = std::function<double(const Vec& x)>;

/// Every algorithm name NLopt knows (LN_BOBYQA, GN_DIRECT_L, ...); validate_settings says which of them
/// the search runs.
std::vector<std::string> search_algorithm_names();

/// Checks the settings alone: the algorithm known, derivative-free and not an augmented-Lagrangian
/// wrapper (the search has no constraint for it), an MLSL algorithm's local_algorithm an LN_* one;
/// budgets and tolerances valid.
/// @throws InputError naming the setting and its value.
void validate_settings(const OptimizerSettings& settings);

/// @throws InputError for an unknown algorithm, bounds that are empty or not finite, a log scale with
/// lower <= 0, or x0 outside the bounds.
OptimizeResult minimize(const Objective& objective, const Vec& x0, const SearchSpace& space,
                        const OptimizerSettings& settings);

}  // namespace flexarm
