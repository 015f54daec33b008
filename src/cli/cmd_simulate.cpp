// flexarm simulate PROBLEM [...] and flexarm run [PROBLEM]: simulations written to a run directory.
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <cmath>
#include <iostream>
#include <memory>
#include <optional>

#include <limits>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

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
#include "flexarm/simulation_job/simulate_job.hpp"
#include "flexarm/model/arm_model.hpp"

namespace flexarm::cli {
namespace {

struct SimArgs {
  std::string problem, torque, out, controller;
  std::vector<double> q0;
  std::vector<std::string> sets;
  double t_end{0.0};
  long seed{-1};
  bool no_plots{false}, force{false}, json{false};
};

int execute(const SimArgs& a, const std::string& problem_path, bool main_job) {
  if (!a.out.empty()) check_output_folder(a.out, (a.force ? ExistingOutput::kReplace : ExistingOutput::kRefuse));  // before any work
  const Problem problem = load_problem_with(problem_path, a.sets);
  SimulateOptions o;
  if (!a.torque.empty()) {
    o.torque = read_torque_profile(a.torque);
    o.torque_source = a.torque;
  }
  if (!a.controller.empty()) o.controllers = {a.controller};
  o.all = main_job;
  o.t_end = a.t_end;
  if (a.seed >= 0) o.seed = static_cast<std::uint64_t>(a.seed);
  o.q0 = a.q0;
  SimulateReport rep;
  try {
    rep = run_simulations(problem, o);
  } catch (const OptionError& e) {
    throw InputError(e.message_with("--"));  // the options' flags
  }
  const Problem& p = rep.problem;
  const std::vector<ControllerRun>& runs = rep.runs;
  const auto out_path = a.out.empty() ? new_run_path("results", p.name) : std::filesystem::path(a.out);
  StagedDirectory dir(out_path, (a.force ? ExistingOutput::kReplace : ExistingOutput::kRefuse));
  write_run_files(dir, p, runs, rep.wall_time_s);
  std::string plot_note = "skipped: --no-plots";
  double plot_wall = 0.0;
  if (!a.no_plots) {
    const auto t0 = std::chrono::steady_clock::now();
    plot_note = make_plots(dir, runs);
    plot_wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  dir.commit();
  bool ok = true;
  for (const auto& r : runs) ok = ok && r.result.ok();
  if (a.json) {  // the run's summary.json, with where it is
    nlohmann::json j = nlohmann::json::parse(summary_json(p, runs, rep.wall_time_s));
    j["results"] = dir.final_path().string();
    if (a.no_plots || !plot_note.empty()) {
      j["figures"] = a.no_plots ? "skipped (--no-plots)" : plot_note;
    } else {
      std::vector<std::string> figures;
      for (const auto& e : std::filesystem::directory_iterator(dir.final_path() / "plots"))
        if (e.path().extension() == ".png") figures.push_back("plots/" + e.path().filename().string());
      std::sort(figures.begin(), figures.end());
      j["figures"] = figures;
    }
    std::cout << j.dump(2) << "\n";
    return ok ? kExitOk : kExitNotOk;
  }

  fmt::print("{} {}: {} controller(s), t = 0..{} s at {} s hold", main_job ? "run" : "simulate", printable(p.name),
             runs.size(), p.simulation.t_end, p.simulation.control_period);
  if (!p.payload_schedule.empty()) fmt::print(", payload steps at");
  for (const auto& s : p.payload_schedule) fmt::print(" {} s ({} kg)", s.t, s.payload.mass);
  if (p.excitation.active()) fmt::print("\nexcitation: {}", describe(p.excitation, p.simulation.control_period));
  if (p.sensors.log)
    fmt::print("\nlogged readings: {}", fmt::join(measurement_columns(make_sensor_model(ArmModel(p.plant), p.sensors)), ", "));
  fmt::print("\n\n{}\n", comparison_table(runs));
  for (const auto& r : runs) {
    const auto& s = r.result.stats;
    fmt::print("  {:<10} {}: {} steps, {} RHS (+{} for Jacobians), {} Jacobians, {} restarts; {:.3f} s{}\n", r.name,
               integrator_name(p.simulation), s.steps, s.rhs_evals, s.rhs_evals_jacobian, s.jac_evals, s.reinits, r.result.wall_time_s,
               r.result.ok() ? "" : "  [" + std::string(to_string(r.result.status)) + ": " + r.result.message + "]");
    for (const auto& w : r.warnings) fmt::print("  {:<10} warning: {}\n", r.name, w);
  }
  fmt::print("  simulations {:.3f} s wall ({} in parallel), plots {:.3f} s{}\n", rep.wall_time_s, rep.workers, plot_wall,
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
  add_output_options(sim, {.out = &sa->out, .force = &sa->force, .json = &sa->json, .no_plots = &sa->no_plots});
  sim->add_option("--seed", sa->seed, "Override the problem's seed")->check(decimal_integer(0, std::numeric_limits<long>::max()));
  sim->callback([sa, &exit_code] { exit_code = execute(*sa, sa->problem, false); });

  auto ra = std::make_shared<SimArgs>();
  CLI::App* run = app.add_subcommand(
      "run", "The main job: every controller of run.controllers on the problem (default problems/paper.yaml)");
  run->add_option("problem", ra->problem, "Problem YAML file (default problems/paper.yaml)");
  add_set_option(run, ra->sets);
  run->add_option("--t-end", ra->t_end, "Override simulation.t_end [s]")->check(CLI::PositiveNumber);
  add_output_options(run, {.out = &ra->out, .force = &ra->force, .json = &ra->json, .no_plots = &ra->no_plots});
  run->add_option("--seed", ra->seed, "Override the problem's seed")->check(decimal_integer(0, std::numeric_limits<long>::max()));
  run->callback([ra, &exit_code, argv0] {
    exit_code = execute(*ra, ra->problem.empty() ? default_problem_path(argv0) : ra->problem, true);
  });
}

}  // namespace flexarm::cli
