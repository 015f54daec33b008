#include "flexarm/simulation_job/simulate_job.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>

#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "flexarm/control/sensors.hpp"
#include "flexarm/core/parallel.hpp"
#include "flexarm/simulation/sampled_loop.hpp"
#include "flexarm/model/arm_model.hpp"
#include "flexarm/schema/controller_registry.hpp"
#include "flexarm/schema/problem_setup.hpp"

namespace flexarm {
namespace {

/// The problem with the options' t_end, seed and q0.
Problem with_overrides(Problem p, const SimulateOptions& o, int nq) {
  if (o.seed) p.seed = *o.seed;
  if (!std::isfinite(o.t_end) || o.t_end < 0)
    throw OptionError("t_end", fmt::format(" {}: must be a positive, finite time in seconds", o.t_end));
  if (o.t_end > 0) {
    p.simulation.t_end = o.t_end;
    if (const auto why = p.simulation.invalid_reason(); !why.empty())
      throw OptionError("t_end", fmt::format(" {}: simulation.{}", o.t_end, why));
  }
  if (!o.q0.empty()) {
    (void)configuration_option("q", o.q0, nq, false, &p);
    p.q0 = o.q0;
  }
  return p;
}

std::vector<std::unique_ptr<Controller>> make_controllers(const Problem& p, const ArmModel& design,
                                                          const SimulateOptions& o, std::vector<std::string>& names) {
  std::vector<std::unique_ptr<Controller>> controllers;
  if (o.torque) {
    names = {"open_loop"};
    auto profile = std::make_unique<TorqueProfile>(o.torque->times, o.torque->torques);
    // Before its first row a profile's torque is zero: one that starts after the run drives nothing.
    if (profile->times().empty() || profile->times().front() >= p.simulation.t_end)
      throw OptionError("torque", fmt::format(" {}: the torque profile starts at t = {} s, at or after t_end = {} s: the "
                                              "run would have no torque (zero before the first row)",
                                              o.torque_source, profile->times().empty() ? NAN : profile->times().front(),
                                              p.simulation.t_end));
    controllers.push_back(std::move(profile));
    return controllers;
  }
  names = !o.controllers.empty() ? o.controllers
          : o.all                ? p.controllers.run
                                 : std::vector<std::string>{p.controllers.run.front()};
  for (const auto& name : names) controllers.push_back(make_controller(name, p, design));
  return controllers;
}

}  // namespace

bool SimulateReport::ok() const {
  return std::all_of(runs.begin(), runs.end(), [](const ControllerRun& r) { return r.result.ok(); });
}

SimulateReport run_simulations(const Problem& problem, const SimulateOptions& o) {
  const ArmModel model(problem.plant);
  SimulateReport rep;
  rep.problem = with_overrides(problem, o, model.nq());
  const Problem& p = rep.problem;
  std::optional<ArmModel> design_storage;
  const ArmModel& design = design_model(p, model, design_storage);  // what the controllers know
  SimulationSetup setup = simulation_setup(p, model);
  setup.stop = o.stop;
  std::vector<std::string> names;
  const auto controllers = make_controllers(p, design, o, names);

  // Every log is kept until written: their memory together is bounded before any work.
  double bytes = 0.0;
  for (const auto& c : controllers) bytes += log_bytes(p.simulation, log_columns(model, *c).size());
  if (bytes > kMaxLogBytes)
    throw InputError(fmt::format("{}: simulation.output_period {} s over t_end {} s: the log{} of {} controller(s) would "
                                 "take {:.3g} GB of memory, at most {:.3g} GB; raise output_period or shorten t_end",
                                 p.source, p.simulation.output_period, p.simulation.t_end, controllers.size() > 1 ? "s" : "",
                                 controllers.size(), bytes / 1e9, kMaxLogBytes / 1e9));

  const auto start = std::chrono::steady_clock::now();
  rep.runs.resize(names.size());
  auto one = [&](size_t i) {
    ControllerRun& run = rep.runs[i];
    run.name = names[i];
    // The loop linearised at the reference's start, before the run (sampled_loop resets the controller):
    // a controller whose linear loop is unstable is said so beside its `ok`.
    if (!o.torque && names[i] != "none") {
      const Mat closed = sampled_loop(model, setup, *controllers[i]).closed();
      const double rho = closed.allFinite() ? closed.eigenvalues().cwiseAbs().maxCoeff() : INFINITY;
      if (!(rho < 1.0)) {
        run.warnings.push_back(fmt::format(
            "its sampled loop linearised at the reference's start has spectral radius {:.9g} (> 1){}: a mode of the "
            "linear loop grows (flexarm linearize --controller {} shows which); the nonlinear run may hide it over t_end",
            rho, rho > 1.0 && std::isfinite(rho) ? fmt::format(", by a factor e every {:.3g} s", p.simulation.control_period / std::log(rho)) : std::string(),
            names[i]));
        run.notes.push_back("linear loop unstable");
      }
    }
    run.result = simulate(model, setup, *controllers[i]);
    run.metrics = compute_metrics(run.result.log, setup.payload, p.settling_band_rad, run.result.saturated_samples,
                                  p.simulation.control_period, setup.trajectory->move());
    collect_controller_outputs(*controllers[i], run);
    // The rig's readings: those the controller's filter took, or (a controller that reads the true
    // state) a draw of the problem's sensors at each logged row.
    const auto& cols = run.result.log.columns;
    const bool has_readings =
        std::any_of(cols.begin(), cols.end(), [](const std::string& c) { return c.rfind("meas_", 0) == 0; });
    if (p.sensors.log && !has_readings)
      append_measurements(run.result.log, make_sensor_model(model, p.sensors), model.nq(),
                          p.seed ^ 0x6d656173ULL);
    for (const auto& st : p.payload_schedule)
      if (st.t > 0) run.payload_steps.push_back(st.t);
    if (p.excitation.active() && p.simulation.output_period > p.simulation.control_period * (1 + 1e-9)) {
      run.warnings.push_back(fmt::format(
          "the log is written every {} s while the torque changes every {} s hold: identification from it assumes "
          "the torque held between rows, which does not hold (set simulation.output_period: {})",
          p.simulation.output_period, p.simulation.control_period, p.simulation.control_period));
      run.notes.push_back("log coarser than the hold");
    }
  };
  // At most 2 at a time (this machine's cores): a slow run does not hold up the others. The costliest
  // first (longest-processing-time order): rl_modal started last ran alone at the end.
  rep.workers = static_cast<unsigned>(std::min<size_t>(names.size(), std::min(2u, resolve_threads(0))));
  std::vector<double> costs;
  for (const auto& name : names) {
    const ControllerKind* k = find_controller_kind(name);
    costs.push_back(k ? k->relative_cost : 1.0);
  }
  const auto order = costliest_first(costs);
  parallel_for(names.size(), rep.workers, [&](size_t j) { one(order[j]); });
  rep.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return rep;
}

}  // namespace flexarm
