#pragma once
/// @file The black-box modal identification job: split the record, PO-MOESP on the estimation part
/// for the order report and the initial model, the modal output-error fit (Ceres), formal uncertainty
/// of the frequencies and damping ratios (delta method on Ceres' covariance), a split-record
/// consistency check (each half of the estimation part fitted alone), and validation on the held-out
/// part by free-run simulation with its initial state fitted by least squares.
#include <string>
#include <vector>

#include "flexarm/identification/identify_status.hpp"
#include "flexarm/identification/modal_fit.hpp"

namespace flexarm {

struct ModalJob {
  Mat u, y;                                   ///< N x m inputs, N x p outputs, uniformly sampled
  std::vector<std::string> inputs, outputs;   ///< column names
  int modes{2};
  double split{0.5};      ///< the first fraction of the record estimates, the rest validates
  double sample_time{0};  ///< [s]; 0: normalised time (frequencies in cycles/sample)
  int block_rows{0};      ///< PO-MOESP block rows; 0: max(20, 2 modes + 2), as many as the data allow
  bool detrend{false};    ///< remove the estimation part's means from u and y (both parts)
  /// Row ranges [begin, end) kept (sorted, disjoint); empty: the whole record. Each piece is its own
  /// experiment with its own initial state: nothing is joined or interpolated across a cut. The split
  /// applies to the kept samples in order (a piece straddling it is cut there).
  std::vector<std::pair<Eigen::Index, Eigen::Index>> segments;
};

struct ModeEstimate {
  double frequency{0}, frequency_sigma{0};  ///< cycles/sample, or Hz with a sample time
  double damping{0}, damping_sigma{0};
};

struct ModalReport {
  IdentifyStatus status{IdentifyStatus::kNotConverged};
  std::string message;  ///< why, when not ok
  std::vector<IdentifyReason> reasons;  ///< every check that failed (status and message: the first)
  bool ok() const { return status == IdentifyStatus::kOk; }
  std::vector<std::string> notes;
  std::string protocol;  ///< estimation / validation split and initial-state handling, in words
  int n_estimation{0}, n_validation{0};
  Vec singular_values;  ///< PO-MOESP order report
  int block_rows{0};
  ModalLayout layout;
  ModalFit fit;
  std::vector<ModeEstimate> modes;  ///< sorted by frequency
  std::vector<std::vector<ModeEstimate>> halves;  ///< split-record check: the two halves' (or pieces') fits
  Vec fit_estimation, fit_validation, vaf_validation, subspace_fit_validation;  ///< per output [%]
  StateSpaceModel model;            ///< identified (estimation x0)
  int estimation_pieces{1}, validation_pieces{1};
  Mat y_validation, yhat_validation;  ///< for plots and files (validation pieces one after the other)
  std::vector<Eigen::Index> validation_rows;  ///< record row (0-based) of each validation sample
  Vec u_mean, y_mean;                 ///< removed when detrend (written to summary.json and model.yaml)
  double time_s{0};
};

/// @throws InputError for a job that cannot run (sizes, split, too few samples for the order).
ModalReport run_modal_identification(const ModalJob& job);

}  // namespace flexarm
