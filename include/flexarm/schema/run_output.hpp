#pragma once
/// @file What a run writes into its directory: one CSV log per controller (`<name>.csv`), the RL
/// controller's policy updates (`rl_updates.csv`), `summary.json` with the metrics table,
/// `problem.resolved.yaml`, `versions.json`, and (schema/run_plots) the figures.
#include <optional>
#include <string>
#include <vector>

#include "flexarm/control/arm_lqr.hpp"
#include "flexarm/simulation/controller.hpp"
#include "flexarm/control/state_estimator.hpp"
#include "flexarm/control/modal_rl.hpp"
#include "flexarm/core/table.hpp"
#include "flexarm/io/atomic_output.hpp"
#include "flexarm/schema/problem.hpp"
#include "flexarm/simulation/metrics.hpp"
#include "flexarm/simulation/simulator.hpp"

namespace flexarm {

/// One controller's simulation in a run.
/// How a learning modal controller's gain followed one payload of the schedule (scaled ||K - K*|| / ||K*||
/// from the log's rl_k_err; NaN: not reached, or the segment ends first).
struct GainTracking {
  double t_from{0.0}, payload_mass{0.0};
  double t_end{0.0};
  double settled_after_s{NAN};  ///< from the step until the error stays within 1 % to the segment's end
  double error_at_3s{NAN}, error_at_end{NAN};
};

struct ControllerRun {
  std::string name;
  SimulationResult result;
  RunMetrics metrics;
  Table updates;  ///< policy updates (rl, rl_modal; empty otherwise)
  std::string updates_file{"rl_updates.csv"};
  Mat gain;          ///< state-feedback gain in force at the end (lqr, rl_modal), 2 x 2nq; empty otherwise
  std::string design_json;  ///< lqr / rl_modal: the design (K, P, Ad, Bd, weights, filter gain) as JSON text
  std::vector<double> payload_steps;  ///< times of the payload steps (figure marks)
  std::vector<std::string> warnings;  ///< what the run's status does not say (printed, in summary.json)
  std::vector<std::string> notes;     ///< a few words per warning: the table's notes column (summary.json)
  std::optional<ProbingCost> probing;  ///< rl_modal: what its probing costs
  std::vector<GainTracking> adaptation;  ///< rl_modal: per payload segment
};

/// `<controller>_design.json` of a modal state-feedback controller: the linearisation point, A, B, the
/// sampled Ad, Bd, Qd, Rd, Sd, the weights and scales, K, P, the closed loop's spectral radius, and the
/// Kalman filter's sensors, gain and covariance (when it has one).
std::string modal_design_json(const ArmLqr& design, const StateEstimator& estimator);

/// Fills run.updates, updates_file, gain and design_json from the controller that made it (rl, lqr,
/// rl_modal; nothing for the others).
void collect_controller_outputs(const Controller& controller, ControllerRun& run);

/// summary.json text: status ("ok" when every controller's run is ok), per controller its status,
/// CVODE statistics, wall time and metrics (whole run and per payload segment).
std::string summary_json(const Problem& problem, const std::vector<ControllerRun>& runs, double wall_time_s);

/// Writes the logs, summary, resolved problem and versions into `dir` (not yet committed).
void write_run_files(const StagedDirectory& dir, const Problem& problem, const std::vector<ControllerRun>& runs,
                     double wall_time_s);

/// The comparison table printed by `flexarm run`.
std::string comparison_table(const std::vector<ControllerRun>& runs);

}  // namespace flexarm
