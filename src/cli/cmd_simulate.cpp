// flexarm simulate PROBLEM [...] and flexarm run [PROBLEM]: simulations written to a run directory.
#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <optional>

#include <limits>

#include <fmt/format.h>

#include "cli/commands.hpp"
#include "cli/problem_options.hpp"
#include "flexarm/schema/controller_registry.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/core/parallel.hpp"
#include "flexarm/io/csv.hpp"
#include "flexarm/io/gnuplot.hpp"
#include "flexarm/schema/run_plots.hpp"
#include "flexarm/schema/problem.hpp"
#include "flexarm/schema/problem_setup.hpp"
#include "flexarm/schema/run_output.hpp"
#include "flexarm/model/arm_model.hpp"

namespace flexarm::cli {
namespace {

struct SimArgs {
  std::string problem, torque, out, controller;
  std::vector<double> q0;
  std::vector<std::string> sets;
  double t_end{0.0};
  long seed{-1};
  bool no_plots{false}, force{false};
};

int execute(const SimArgs& a, const std::string& problem_path, bool main_job) {
  if (!a.out.empty()) check_output_folder(a.out, (a.force ? ExistingOutput::kReplace : ExistingOutput::kRefuse));  // before any work
  Problem p = load_problem_with(problem_path, a.sets);
  if (a.seed >= 0) p.seed = static_cast<std::uint64_t>(a.seed);
  if (!std::isfinite(a.t_end) || a.t_end < 0)
    throw InputError(fmt::format("--t-end {}: must be a positive, finite time in seconds", a.t_end));
  if (a.t_end > 0) {
    p.simulation.t_end = a.t_end;
    if (const auto why = p.simulation.invalid_reason(); !why.empty())
      throw InputError(fmt::format("--t-end {}: simulation.{}", a.t_end, why));
  }
  const ArmModel model(p.plant);
  std::optional<ArmModel> design_storage;
  const ArmModel& design = design_model(p, model, design_storage);  // what the controllers know
  const int n = model.nq();
  if (!a.q0.empty()) {
    const Vec q = configuration_arg(a.q0, n);
    p.q0.assign(q.data(), q.data() + n);
    try {
      check_initial_configuration(p);
    } catch (const InputError& e) {
      throw InputError(fmt::format("--q: {}", e.what()));
    }
  }
  const SimulationSetup setup = simulation_setup(p, model);

  // Which controllers: run = the problem's list; simulate = --controller or the first of that list.
  std::vector<std::string> names;
  if (!a.torque.empty()) {
    names = {"open_loop"};
  } else if (main_job) {
    names = p.controllers.run;
  } else {
    names = {a.controller.empty() ? p.controllers.run.front() : a.controller};
  }
  std::vector<std::unique_ptr<Controller>> controllers;
  for (const auto& name : names) {
    if (name == "open_loop") {
      TorqueRows rows = read_torque_profile(a.torque);
      auto profile = std::make_unique<TorqueProfile>(std::move(rows.times), std::move(rows.torques));
      // Before its first row a profile's torque is zero: one that starts after the run drives nothing.
      if (profile->times().front() >= p.simulation.t_end)
        throw InputError(fmt::format("{}: the torque profile starts at t = {} s, at or after t_end = {} s: the run "
                                     "would have no torque (zero before the first row)",
                                     a.torque, profile->times().front(), p.simulation.t_end));
      controllers.push_back(std::move(profile));
    } else {
      controllers.push_back(make_controller(name, p, design));
    }
  }

  // Every log is kept until written: their memory together is bounded before any work.
  double bytes = 0.0;
  for (const auto& c : controllers) bytes += log_bytes(p.simulation, log_columns(model, *c).size());
  if (bytes > kMaxLogBytes)
    throw InputError(fmt::format("{}: simulation.output_period {} s over t_end {} s: the log{} of {} controller(s) would "
                                 "take {:.3g} GB of memory, at most {:.3g} GB; raise output_period or shorten t_end",
                                 p.source, p.simulation.output_period, p.simulation.t_end, controllers.size() > 1 ? "s" : "",
                                 controllers.size(), bytes / 1e9, kMaxLogBytes / 1e9));

  // Everything is validated: stage the output, run (in parallel), write, plot, commit.
  const auto out_path = a.out.empty() ? new_run_path("results", p.name) : std::filesystem::path(a.out);
  StagedDirectory dir(out_path, (a.force ? ExistingOutput::kReplace : ExistingOutput::kRefuse));
  const auto start = std::chrono::steady_clock::now();
  std::vector<ControllerRun> runs(names.size());
  auto one = [&](size_t i) {
    runs[i].name = names[i];
    runs[i].result = simulate(model, setup, *controllers[i]);
    runs[i].metrics = compute_metrics(runs[i].result.log, setup.payload, p.settling_band_rad,
                                      runs[i].result.saturated_samples, p.simulation.control_period,
                                      setup.trajectory->move());
    collect_controller_outputs(*controllers[i], runs[i]);
    for (const auto& st : p.payload_schedule)
      if (st.t > 0) runs[i].payload_steps.push_back(st.t);
  };
  // At most 2 at a time (this machine's cores): a slow run does not hold up the others.
  const unsigned workers = static_cast<unsigned>(std::min<size_t>(names.size(), std::min(2u, resolve_threads(0))));
  // The costliest first (longest-processing-time order): rl_modal started last ran alone at the end.
  std::vector<double> costs;
  for (const auto& name : names) {
    const ControllerKind* k = find_controller_kind(name);
    costs.push_back(k ? k->relative_cost : 1.0);
  }
  const auto order = costliest_first(costs);
  parallel_for(names.size(), workers, [&](size_t j) { one(order[j]); });
  const double sim_wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  write_run_files(dir, p, runs, sim_wall);
  std::string plot_note = "skipped: --no-plots";
  double plot_wall = 0.0;
  if (!a.no_plots) {
    const auto t0 = std::chrono::steady_clock::now();
    plot_note = make_plots(dir, runs);
    plot_wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  dir.commit();

  fmt::print("{} {}: {} controller(s), t = 0..{} s at {} s hold", main_job ? "run" : "simulate", printable(p.name),
             runs.size(), p.simulation.t_end, p.simulation.control_period);
  if (!p.payload_schedule.empty()) fmt::print(", payload steps at");
  for (const auto& s : p.payload_schedule) fmt::print(" {} s ({} kg)", s.t, s.payload.mass);
  fmt::print("\n\n{}\n", comparison_table(runs));
  bool ok = true;
  for (const auto& r : runs) {
    const auto& s = r.result.stats;
    fmt::print("  {:<10} {}: {} steps, {} RHS (+{} for Jacobians), {} Jacobians, {} restarts; {:.3f} s{}\n", r.name,
               integrator_name(p.simulation), s.steps, s.rhs_evals, s.rhs_evals_jacobian, s.jac_evals, s.reinits, r.result.wall_time_s,
               r.result.ok() ? "" : "  [" + std::string(to_string(r.result.status)) + ": " + r.result.message + "]");
    ok = ok && r.result.ok();
    for (const auto& w : r.warnings) fmt::print("  {:<10} warning: {}\n", r.name, w);
  }
  fmt::print("  simulations {:.3f} s wall ({} in parallel), plots {:.3f} s{}\n", sim_wall, workers, plot_wall,
             plot_note.empty() ? "" : " (" + plot_note + ")");
  fmt::print("results: {}\n", printable(dir.final_path().string(), 4000));
  return ok ? kExitOk : kExitNotOk;
}

}  // namespace

void add_simulate_command(CLI::App& app, int& exit_code, const std::string& argv0) {
  auto sa = std::make_shared<SimArgs>();
  CLI::App* sim = app.add_subcommand("simulate", "Simulate a problem with one controller (or open loop with --torque)");
  sim->add_option("problem", sa->problem, "Problem YAML file")->required();
  sim->add_option("--torque", sa->torque, "Open-loop torque profile CSV (columns t,tau1,tau2; piecewise constant)");
  sim->add_option("--controller", sa->controller,
                  "Controller defined in the problem: " + controller_kind_names(" | ") +
                      " | none (default: the first of run.controllers)");
  sim->add_option("--q,--q0", sa->q0, "Initial configuration q (nq comma-separated values; --q0 is the old spelling)")
      ->delimiter(',');
  add_set_option(sim, sa->sets);
  sim->add_option("--t-end", sa->t_end, "Override simulation.t_end [s]")->check(CLI::PositiveNumber);
  add_output_options(sim, {.out = &sa->out, .force = &sa->force, .no_plots = &sa->no_plots});
  sim->add_option("--seed", sa->seed, "Override the problem's seed")->check(decimal_integer(0, std::numeric_limits<long>::max()));
  sim->callback([sa, &exit_code] { exit_code = execute(*sa, sa->problem, false); });

  auto ra = std::make_shared<SimArgs>();
  CLI::App* run = app.add_subcommand(
      "run", "The main job: every controller of run.controllers on the problem (default problems/paper.yaml)");
  run->add_option("problem", ra->problem, "Problem YAML file (default problems/paper.yaml)");
  add_set_option(run, ra->sets);
  run->add_option("--t-end", ra->t_end, "Override simulation.t_end [s]")->check(CLI::PositiveNumber);
  add_output_options(run, {.out = &ra->out, .force = &ra->force, .no_plots = &ra->no_plots});
  run->add_option("--seed", ra->seed, "Override the problem's seed")->check(decimal_integer(0, std::numeric_limits<long>::max()));
  run->callback([ra, &exit_code, argv0] {
    exit_code = execute(*ra, ra->problem.empty() ? default_problem_path(argv0) : ra->problem, true);
  });
}

}  // namespace flexarm::cli
