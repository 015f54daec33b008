#pragma once
/// @file What `flexarm linearize` writes: summary.json (the object `--json` prints), linear_model.json
/// and linear_model.m (A, B, C, D, Ad, Bd, T, Kc, the names; Octave/MATLAB), bode.csv (magnitude [dB]
/// and unwrapped phase [deg] per pair, continuous and ZOH), loops.csv with a controller, the resolved
/// problem, versions.json, and plots/bode.png, plots/loops.png.
#include <string>

#include <nlohmann/json.hpp>

#include "flexarm/io/atomic_output.hpp"
#include "flexarm/linearize_job/linearize_job.hpp"

namespace flexarm {

/// The summary without `figures` (write_linearize_files adds it).
nlohmann::json linearize_summary(const Problem& problem, const LinearizeReport& report);

/// Writes every file into the staged directory and returns the summary written (with `figures`).
nlohmann::json write_linearize_files(const StagedDirectory& dir, const Problem& problem, const LinearizeReport& report,
                                     bool plots);

/// The text printed on the terminal.
std::string linearize_table(const Problem& problem, const LinearizeReport& report);

}  // namespace flexarm
