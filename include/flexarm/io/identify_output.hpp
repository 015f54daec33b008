#pragma once
/// @file What `flexarm identify --modal` writes: `summary.json` (the object `--json` prints),
/// `validation.csv` (sample or time, measured and simulated output per column), `model.yaml` (the
/// identified state-space model and its modes), `job.yaml` (the resolved options), `versions.json`, and
/// `validation.png` (measured vs simulated on the validation part, and the residuals) with its script.
#include <string>

#include <nlohmann/json.hpp>

#include "flexarm/identification/modal_job.hpp"
#include "flexarm/io/atomic_output.hpp"

namespace flexarm {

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

}  // namespace flexarm
