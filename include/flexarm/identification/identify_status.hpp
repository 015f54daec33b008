#pragma once
/// @file The outcome of an identification run (modal or grey-box): the enum the summary's "status" is
/// written from, with the message saying why when it is not ok, and every reason found (a run can fail
/// several checks; the status is the first of them in this order).
#include <string>
#include <vector>

namespace flexarm {

enum class IdentifyStatus {
  kOk,                 ///< converged, with a covariance, validated, and every check below passed
  kNotConverged,       ///< Ceres stopped before convergence (the message is its own)
  kValidationFailed,   ///< the identified model could not be simulated on the held-out part
  kNoCovariance,       ///< a parameter the data cannot see: no uncertainty (the message names it)
  kAtBound,            ///< a parameter ended at a bound: the optimum is the bound's, σ means nothing
  kSplitInconsistent,  ///< the two halves of the record disagree beyond the stated number of σ
  kStartsDisagree,     ///< starts of (about) the best cost end at different values: not identified
  kPoorValidation,     ///< the held-out FIT is below the stated level (or worse than the subspace start)
};
const char* to_string(IdentifyStatus s);  ///< ok | not_converged | validation_failed | no_covariance | at_bound |
                                          ///< split_inconsistent | starts_disagree | poor_validation

struct IdentifyReason {
  IdentifyStatus status;
  std::string message;
};

/// The acceptance levels of the checks (summary.json states them).
struct IdentifyAcceptance {
  double bound_rel{1e-6};        ///< at a bound: within this fraction of the parameter's scale
  double split_sigmas{3.0};      ///< halves disagree: |a − b| / √(σa² + σb² + (r·max|a|,|b|)²) above this,
  double split_resolution_rel{1e-6};  ///<   r: halves this close agree whatever σ says (a noise-free
                                      ///<   record's σ measures rounding and model error, ~1e-11)
  double start_sigmas{3.0};      ///< starts disagree: a start within start_cost_rel of the best cost
  double start_cost_rel{1e-2};   ///<   whose values differ from the best by more than start_sigmas σ
  double min_fit_percent{50.0};  ///< poor validation: any output's held-out FIT below this [%]
};

}  // namespace flexarm
