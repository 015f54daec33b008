#pragma once
#include <functional>
/// @file The grey-box identification job (`flexarm identify LOG --problem P --estimate KEYS`): the
/// record split into estimation and validation parts, a multi-start multiple-shooting fit on the
/// estimation part (identification/greybox_fit.hpp), a split-record consistency check (each half of
/// the estimation part fitted alone from the best estimate), validation by a free run over the
/// held-out part from an initial state fitted by least squares, the identified model's clamped–mass
/// and locked-joint frequencies, and the identified plant.
#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "flexarm/identification/identify_status.hpp"
#include "flexarm/identification/greybox_fit.hpp"

namespace flexarm {

struct GreyBoxProgress {
  std::string fit;  ///< "start 2/4", "mode basis refit 1", "half 1/2"
  int stage{0};     ///< the continuity-weight stage of that fit (GreyBoxFitOptions::continuity_weights)
  int iteration{0};  ///< within the stage
  double cost{0.0};
  double elapsed_s{0.0};
};

struct GreyBoxJob {
  ArmParams plant;  ///< the arm with the values the fit starts from (and the mode basis)
  std::vector<std::string> keys;
  Mat u, y;  ///< N x 2 torques, N x ny outputs, uniformly sampled
  std::vector<std::string> outputs;
  double dt{0.0};
  double split{0.5};
  int segment_samples{50};
  /// Starts of the fit: the problem's values, then a seeded Latin hypercube in log space over
  /// [value / 3, 3 value] within the bounds (run in parallel; their agreement is a check).
  int starts{4};
  std::uint64_t seed{1};
  unsigned threads{1};
  std::string linear_solver{"sparse_schur"};  ///< GreyBoxFitOptions::linear_solver (dense_qr: the reference)
  std::string derivatives{"analytic"};        ///< GreyBoxFitOptions::derivatives (jets: the reference)
  IdentifyAcceptance acceptance;  ///< the levels of the checks that make the status not ok
  /// Progress of the fits: which one ("start 2/4", "mode basis refit 1", "half 1/2"), its iteration and
  /// cost, the time since the job started (`identify --progress`).
  std::function<void(const GreyBoxProgress&)> on_progress;
  const std::atomic<bool>* stop{nullptr};  ///< every fit stops at its next iteration once set (Ctrl-C)
};

struct GreyBoxStart {
  Vec start, values;
  double cost{0.0};
  bool converged{false};
  int iterations{0};
};

struct GreyBoxReport {
  IdentifyStatus status{IdentifyStatus::kNotConverged};
  std::string message;  ///< why, when not ok
  std::vector<IdentifyReason> reasons;  ///< every check that failed (status and message: the first)
  bool ok() const { return status == IdentifyStatus::kOk; }
  std::vector<std::string> notes;
  std::string protocol;
  int n_estimation{0}, n_validation{0};
  GreyBoxFit fit;                    ///< the best start's fit
  std::vector<GreyBoxStart> starts;
  std::vector<int> best_starts;      ///< converged starts within acceptance.start_cost_rel of the best cost
  Vec start_spread;                  ///< max − min of each parameter over them (0 with one; NaN when none converged)
  std::vector<GreyBoxFit> halves;    ///< split-record check
  Vec fit_validation, vaf_validation;  ///< per output [%]
  Mat y_validation, yhat_validation;
  Vec x0_validation;
  std::vector<std::vector<double>> clamped_hz;  ///< identified clamped–mass frequencies per link [Hz]
  Vec locked_hz;                                ///< natural frequencies with both joints locked [Hz]
  ArmParams identified;  ///< the plant at the estimate
  double time_s{0.0};
};

/// @throws InputError for a job that cannot run (keys, outputs, split, too few samples).
GreyBoxReport run_greybox_identification(const GreyBoxJob& job);

/// Every reason the report is not ok, in IdentifyStatus order: not converged, validation failed, no
/// covariance, a parameter at one of its bounds (`params`: the user's bounds), split halves that
/// disagree (|a − b| / √(σa² + σb²) > split_sigmas, each half's own σ), a start of about the best cost
/// (within start_cost_rel) ending more than start_sigmas σ from the best, a held-out FIT below
/// min_fit_percent. Empty: ok.
std::vector<IdentifyReason> greybox_reasons(const GreyBoxReport& report, const std::vector<std::string>& keys,
                                            const std::vector<GreyParameter>& params, const IdentifyAcceptance& acceptance);

}  // namespace flexarm
