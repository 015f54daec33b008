#pragma once
/// @file What `flexarm learn` writes: `trace.csv` (one row per algorithm and policy iteration: samples,
/// time, regression rank and condition, errors against P*, K* and against the model-based Newton
/// iterate, K_l row-major), `summary.json` (the object `--json` prints), `problem.resolved.yaml`,
/// `versions.json`, and `convergence.png` (relative error of P and K against iteration and samples,
/// log scale, one line per algorithm) with its gnuplot script.
#include <string>

#include <nlohmann/json.hpp>

#include "flexarm/io/atomic_output.hpp"
#include "flexarm/learning/learn_job.hpp"

namespace flexarm {

/// The summary: status ("ok" when every algorithm reached P* to 1e-8), per algorithm under
/// `algorithms` its P, K, P_star, K_star, rel_err_P, rel_err_K, iterations (each with P, K, errors,
/// samples), the problem it was checked against, the samples and seconds to 1e-3 and 1e-8, and a verdict.
nlohmann::json learn_summary(const LearnProblem& problem, const LearnJob& job, double wall_time_s);

std::string learn_trace_csv(const LearnJob& job);

/// Writes every file into the staged directory; returns why the figure is missing ("" if drawn or
/// not asked for).
std::string write_learn_files(const StagedDirectory& dir, const LearnProblem& problem, const LearnJob& job,
                              double wall_time_s, bool plots);

/// The table printed on the terminal.
std::string learn_table(const LearnJob& job);

}  // namespace flexarm
