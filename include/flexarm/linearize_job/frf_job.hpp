#pragma once
/// @file The frf job (`flexarm frf LOG`): the frequency response from a recorded or simulated log
/// (analysis/frf.hpp) from chosen input columns to chosen output columns, with coherence and bounds,
/// and — given the problem — linearize's model at the same frequencies beside it; and its files:
/// frf.csv (long format, one row per pair and frequency: input, output, frequency_hz, magnitude_db,
/// phase_deg, coherence, magnitude_db_low, magnitude_db_high, phase_error_deg, and model_magnitude_db,
/// model_phase_deg with a model), summary.json, versions.json, problem.resolved.yaml, plots/frf.png.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "flexarm/analysis/frf.hpp"
#include "flexarm/io/atomic_output.hpp"
#include "flexarm/schema/problem.hpp"

namespace flexarm {

struct FrfJobOptions {
  std::vector<std::string> inputs{"tau1"};     ///< log columns
  std::vector<std::string> outputs{"theta1"};  ///< log columns
  FrfOptions frf;
  double t_start{0.0};  ///< [s] the part of the log analysed (a transient left out)
  double t_end{0.0};    ///< [s]; 0: to the end
  /// The model's configuration (the joint angles, or nq values); empty: the log's mean joint angles
  /// (theta1, theta2 when it has them, else 0).
  std::vector<double> q;
};

struct FrfReport {
  std::string log;  ///< the file read
  double dt{NAN};   ///< its sample time [s]
  long samples{0};  ///< analysed
  std::vector<std::string> inputs, outputs;
  FrfEstimate estimate;
  /// The model: empty unless a problem was given and every column maps to a model signal.
  std::vector<CMat> model;  ///< per frequency, outputs × inputs
  std::string model_kind;   ///< "ZOH at 0.001 s" or "continuous"; empty without a model
  std::vector<double> q;    ///< where the model is linearised
  std::vector<std::string> warnings;

  /// "ok"; "not_measured" when a pair has no frequency measured (coherence >= 0.9, 95 % bounds within
  /// ±20 %); "not_excited" when the
  /// inputs excite no frequency (S_uu singular everywhere).
  std::string status{"ok"};
  std::string message;  ///< why, when not ok
  bool ok() const { return status == "ok"; }
};

/// frf.csv: the long table, one row per pair and frequency.
std::string frf_csv(const FrfReport& report);

/// The model signal of a log column (meas_theta1 -> theta1, meas_strain2 -> strain2, meas_tip1 ->
/// tip_defl1; theta1, dtheta1, tip_defl1, strain1 and tau1, tau2 as they are); empty if none.
std::string model_signal(const std::string& column);

/// @throws InputError naming the file, column or row of a bad log; OptionError naming the option
///   (inputs, outputs, t_start, t_end, segment, overlap, q) and the value.
FrfReport run_frf(const std::string& log_path, const FrfJobOptions& options, const Problem* problem);

/// Writes every file into the staged directory (figures unless `plots` is false); returns the summary.
nlohmann::json write_frf_files(const StagedDirectory& dir, const FrfReport& report, const Problem* problem, bool plots);

/// The text printed on the terminal: per pair, the coherent band and the largest deviations from the model.
std::string frf_summary_text(const FrfReport& report);

}  // namespace flexarm
