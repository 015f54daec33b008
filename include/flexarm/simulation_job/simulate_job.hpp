#pragma once
/// @file The simulate job (`flexarm simulate` and `flexarm run`): a problem's controllers, or an open-loop
/// torque profile, simulated (two at a time, the costliest first), each with its metrics and the outputs
/// its kind collects (schema/run_output.hpp). Every input is checked before any simulation starts.
#include <atomic>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "flexarm/io/csv.hpp"
#include "flexarm/schema/problem.hpp"
#include "flexarm/schema/run_output.hpp"

namespace flexarm {

struct SimulateOptions {
  /// Controllers by name (each defined by the problem); empty: the problem's run.controllers with
  /// `all`, else its first.
  std::vector<std::string> controllers;
  bool all{false};
  /// An open-loop torque profile instead of the controllers (`torque_source` names it in messages).
  std::optional<TorqueRows> torque;
  std::string torque_source{"torque"};
  double t_end{0.0};                    ///< > 0: replaces simulation.t_end
  std::optional<std::uint64_t> seed;    ///< replaces the problem's seed
  std::vector<double> q0;               ///< nq values: the initial configuration (replaces q0)
  const std::atomic<bool>* stop{nullptr};  ///< every run ends `interrupted` once it is set
};

struct SimulateReport {
  Problem problem;                   ///< as simulated (t_end, seed, q0 applied)
  std::vector<ControllerRun> runs;   ///< in the order asked for
  double wall_time_s{NAN};           ///< of the simulations together
  unsigned workers{0};               ///< simulations at once
  bool ok() const;                   ///< every run's simulation ok
};

/// @throws OptionError naming the option (t_end, q0, controllers, torque) and the value; InputError for
/// a problem whose logs would not fit in memory.
SimulateReport run_simulations(const Problem& problem, const SimulateOptions& options);

}  // namespace flexarm
