#pragma once
/// @file What `flexarm identify --modal` writes: `summary.json` (the object `--json` prints),
/// `validation.csv` (sample or time, measured and simulated output per column), `model.yaml` (the
/// identified state-space model and its modes), `job.yaml` (the resolved options), `versions.json`, and
/// `validation.png` (measured vs simulated on the validation part, and the residuals) with its script.
#include <string>

#include <nlohmann/json.hpp>

#include "flexarm/identification/greybox_job.hpp"
#include "flexarm/identification/modal_job.hpp"
#include "flexarm/io/atomic_output.hpp"
#include "flexarm/schema/problem.hpp"

namespace flexarm {

/// validation.csv (time or sample, then measured and simulated per output) and, with `plots`,
/// validation.png (measured vs simulated, and the residual, per output). Returns why the figure is
/// missing ("" if drawn or not asked for). Shared by the modal and the grey-box jobs.
std::string write_validation(const std::filesystem::path& dir, const std::vector<std::string>& outputs, const Vec& time,
                             bool seconds, const Mat& y, const Mat& yhat, const Vec& fit, const Vec& vaf,
                             const std::string& title, bool plots);

/// The summary: status, parameters (name -> {value, sigma}), fit_percent and vaf_percent per output
/// on the validation part, frequencies_hz or frequencies_per_sample, damping, the order report, the
/// split-record check, the protocol and the covariance's assumptions.
nlohmann::json modal_summary(const ModalJob& job, const ModalReport& report, const std::string& log_path);

/// Writes every file into the staged directory; returns why the figure is missing ("" if drawn or not
/// asked for).
std::string write_modal_files(const StagedDirectory& dir, const ModalJob& job, const ModalReport& report,
                              const std::string& log_path, bool plots);

/// The table printed on the terminal.
std::string modal_table(const ModalJob& job, const ModalReport& report);

// ---- grey-box (`flexarm identify LOG --problem P --estimate KEYS`); `problem` is the one the job's plant
// came from ----

/// The problem with the estimates set (validated); a payload step at t = 0 is dropped when the payload
/// is estimated (the fit's payload is the log's, from t = 0).
Problem identified_problem(const Problem& problem, const GreyBoxJob& job, const GreyBoxReport& report);

/// status, parameters (key -> {value, sigma, start}), correlation, weak directions (identifiability),
/// residual sigma, the split-record check, fit_percent and vaf_percent per output on the validation
/// part, frequencies_hz (clamped–mass per link and with the joints locked), damping, every start.
nlohmann::json greybox_summary(const Problem& problem, const GreyBoxJob& job, const GreyBoxReport& report,
                               const std::string& log_path);
/// summary.json, validation.csv/.png, identified.problem.yaml (the problem with the estimates, ready
/// for simulate/tune), job.yaml, versions.json. Returns why the figure is missing.
/// The file the problem with the estimates is written to: identified.problem.yaml for an accepted fit
/// (status ok), candidate.problem.yaml (headed NOT IDENTIFIED with the status) for any other.
std::string greybox_problem_file(const GreyBoxReport& report);

/// A note when the log cannot hold the fit's held-torque assumption: its rows farther apart than the
/// problem's control period while the torque changes between most rows (a controller's, every hold);
/// empty otherwise.
std::string held_torque_note(const Problem& problem, const Mat& u, double dt);

std::string write_greybox_files(const StagedDirectory& dir, const Problem& problem, const GreyBoxJob& job,
                                const GreyBoxReport& report,
                                const std::string& log_path, bool plots);
std::string greybox_table(const Problem& problem, const GreyBoxJob& job, const GreyBoxReport& report);

}  // namespace flexarm
