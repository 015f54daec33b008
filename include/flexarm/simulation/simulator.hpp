#pragma once
/// @file Closed- or open-loop simulation of the arm: an explicit Runge–Kutta pair per hold on ARKODE's
/// Dormand–Prince table (hold_dp5, the default), ARKODE's own ERKStep (dopri5, fehlberg78) or CVODE's
/// BDF / Adams.
///
/// The controller is sampled every `control_period` and its torque held (zero-order hold). The
/// integrator is stopped exactly at every sample. A Runge–Kutta pair is reset at every change of the
/// held torque (no history is lost; its first stage sees the new torque) and usually takes one step
/// per hold; hold_dp5 does not even evaluate that first stage anew: the last stage of the previous
/// step, updated by B⁻¹ Δτ (the torque enters affinely), is it. CVODE is *not* re-initialised at a sample unless the held torque jumps by more than
/// `reinit_torque_jump` of the actuator's limit; both choices are accurate (error control sees the
/// jump), re-initialising is only cheaper for large jumps. Payload steps are events for both:
/// integration stops at the step time, the inertia data are rebuilt (the mode shapes stay those of the
/// nominal payload) and the integrator restarts from the same (q, qd).
#include <string>
#include <utility>
#include <vector>

#include <atomic>
#include <memory>

#include "flexarm/simulation/controller.hpp"
#include "flexarm/simulation/excitation.hpp"
#include "flexarm/core/ode_counters.hpp"
#include "flexarm/core/table.hpp"
#include "flexarm/model/arm_model.hpp"
#include "flexarm/model/payload_schedule.hpp"

namespace flexarm {

/// Integration and sampling settings (from the problem file's `simulation` section).
struct SimulationOptions {
  static constexpr double kMaxSamples = 1e9;     ///< t_end / control_period at most (hours of CPU)
  static constexpr double kMaxOutputRows = 1e7;  ///< t_end / output_period at most (see also log_bytes)
  double t_end{50.0};           ///< [s]
  double control_period{1e-3};  ///< zero-order-hold sample period [s]
  double rtol{1e-8};            ///< relative tolerance of the integrator
  double atol{1e-10};           ///< absolute tolerance (all states)
  double output_period{0.01};   ///< log period [s]
  /// hold_dp5 (default: Dormand–Prince 5(4) per hold, flexarm's loop on ARKODE's table, the first
  /// stage by the torque update), ARKODE's explicit Runge–Kutta pairs dopri5 | fehlberg78 (Fehlberg
  /// 7(8)), or CVODE's linear multistep methods bdf | adams (stiff arms; the reference).
  std::string method{"hold_dp5"};
  std::string nonlinear_solver{"newton"};  ///< newton (dense direct solver) | fixed_point (no Jacobian)
  bool analytic_jacobian{true};  ///< exact Jacobian, or CVODE's difference quotients (Newton only)
  bool warm_restart{true};       ///< after a re-initialisation, first try half the last step size
  bool saturate{true};           ///< clip torques at the actuator limits
  double reinit_torque_jump{0.0};  ///< re-initialise CVODE when |dtau| > this fraction of the limit
  long max_steps{100000};        ///< integrator steps allowed between two samples

  /// @return empty if valid, else which field is wrong and why.
  std::string invalid_reason() const;
};

/// The columns of the log simulate() writes for this arm and controller: t, q, q̇, the torques and
/// tip signals, the reference and errors, then the controller's internal_names().
std::vector<std::string> log_columns(const ArmModel& model, const Controller& controller);

/// The memory a log of `columns` columns over these options takes [bytes]: one row per output time,
/// each a vector of doubles (8 bytes a value, ~40 bytes of allocation a row).
double log_bytes(const SimulationOptions& options, std::size_t columns);

/// What the logs of one job may take in memory together (they are all kept until written).
constexpr double kMaxLogBytes = 2.0 * (1ull << 30);

/// The accepted values of SimulationOptions::method.
const std::vector<std::string>& simulation_methods();
/// What integrates with these options, e.g. "ARKODE ERK Dormand-Prince 5(4)" or "CVODE BDF, Newton with
/// the dense direct solver".
std::string integrator_name(const SimulationOptions& options);

enum class SimulationStatus { kOk, kIntegratorFailure, kSingularInertia, kControllerFailure, kInterrupted };
const char* to_string(SimulationStatus s);

/// A table of logged signals, one row per output time.
using SimulationLog = Table;

/// The integrator's counters and the control samples taken.
struct IntegratorStats : OdeCounters {
  long samples{0};
  /// f(name, value) for every counter, in this order (the names of summary.json's "integrator").
  template <class F>
  void for_each(F&& f) const {
    const std::pair<const char*, long> all[] = {{"steps", steps},
                                                {"rhs_evals", rhs_evals},
                                                {"rhs_evals_jacobian", rhs_evals_jacobian},
                                                {"jac_evals", jac_evals},
                                                {"lin_setups", lin_setups},
                                                {"nonlin_iters", nonlin_iters},
                                                {"nonlin_conv_fails", nonlin_conv_fails},
                                                {"err_test_fails", err_test_fails},
                                                {"reinits", reinits},
                                                {"input_updates", input_updates},
                                                {"control_samples", samples}};
    for (const auto& [name, value] : all) f(name, value);
  }
};

struct SimulationResult {
  SimulationStatus status{SimulationStatus::kOk};
  std::string message;   ///< why, when not ok (an integrator failure: the SUNDIALS flag name and message)
  double t_reached{0.0};  ///< [s]
  IntegratorStats stats;
  double wall_time_s{0.0};
  long saturated_samples{0};  ///< samples in which at least one torque was clipped
  SimulationLog log;
  bool ok() const { return status == SimulationStatus::kOk; }
};

/// Everything a run needs besides the controller.
struct SimulationSetup {
  SimulationOptions options;
  PayloadSchedule payload;
  std::shared_ptr<const ReferenceTrajectory> trajectory{std::make_shared<SineTrajectory>()};
  Vec x0;  ///< initial [q; qd]; empty means zero
  /// Added to the controller's torque at every sample (tau_cmd in the log includes it); null: none.
  std::shared_ptr<const Excitation> torque_excitation;
  /// Read before every control sample: once true, the run ends with status kInterrupted (a caller's
  /// Ctrl-C; null: never).
  const std::atomic<bool>* stop{nullptr};
};

/// Runs one simulation. Never throws for numerical failures: they are a status in the result.
/// @throws InputError when the options are invalid.
SimulationResult simulate(const ArmModel& model, const SimulationSetup& setup, Controller& controller);

}  // namespace flexarm
