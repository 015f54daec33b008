#pragma once
/// @file What a run writes into its directory: one CSV log per controller (`<name>.csv`), the RL
/// controller's policy updates (`rl_updates.csv`), `summary.json` with the metrics table,
/// `problem.resolved.yaml`, `versions.json`, and (io/plots) the figures.
#include <string>
#include <vector>

#include "flexarm/core/table.hpp"
#include "flexarm/io/atomic_output.hpp"
#include "flexarm/io/problem.hpp"
#include "flexarm/simulation/metrics.hpp"
#include "flexarm/simulation/simulator.hpp"

namespace flexarm {

/// One controller's simulation in a run.
struct ControllerRun {
  std::string name;
  SimulationResult result;
  RunMetrics metrics;
  Table updates;  ///< policy updates (RL only; empty otherwise)
};

/// summary.json text: status ("ok" when every controller's run is ok), per controller its status,
/// CVODE statistics, wall time and metrics (whole run and per payload segment).
std::string summary_json(const Problem& problem, const std::vector<ControllerRun>& runs, double wall_time_s);

/// Writes the logs, summary, resolved problem and versions into `dir` (not yet committed).
void write_run_files(const StagedDirectory& dir, const Problem& problem, const std::vector<ControllerRun>& runs,
                     double wall_time_s);

/// The comparison table printed by `flexarm run`.
std::string comparison_table(const std::vector<ControllerRun>& runs);

/// versions.json text.
std::string versions_json();

}  // namespace flexarm
