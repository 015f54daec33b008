// flexarm simulate PROBLEM [...] and flexarm run [PROBLEM]: a simulation written to a run directory.
#include <iostream>
#include <memory>

#include <fmt/format.h>

#include "cli/commands.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/io/csv.hpp"
#include "flexarm/io/problem.hpp"
#include "flexarm/io/run_output.hpp"
#include "flexarm/model/arm_model.hpp"

namespace flexarm::cli {
namespace {

struct SimArgs {
  std::string problem, torque, out, controller;
  std::vector<double> q0;
  double t_end{0.0};
  long seed{-1};
};

std::unique_ptr<Controller> make_controller(const Problem& p) {
  if (p.controller.type == "none") return std::make_unique<TorqueProfile>(std::vector<double>{}, std::vector<Vec2>{});
  return std::make_unique<PDController>(Vec2(p.controller.kp[0], p.controller.kp[1]),
                                        Vec2(p.controller.kd[0], p.controller.kd[1]));
}

int execute(const SimArgs& a, const std::string& problem_path, bool main_job) {
  Problem p = load_problem(problem_path);
  if (a.seed >= 0) p.seed = static_cast<std::uint64_t>(a.seed);
  if (a.t_end > 0) p.simulation.t_end = a.t_end;
  if (!a.controller.empty()) {
    if (a.controller != "pd" && a.controller != "none")
      throw InputError(fmt::format("--controller must be 'pd' or 'none', got '{}'", a.controller));
    p.controller.type = a.controller;
  }
  const ArmModel model(p.plant);
  const int n = model.nq();
  if (!a.q0.empty()) {
    if (static_cast<int>(a.q0.size()) != n)
      throw InputError(fmt::format("--q0 has {} values, the model has nq = {}", a.q0.size(), n));
    p.q0 = a.q0;
  }
  SimulationSetup setup;
  setup.options = p.simulation;
  if (auto why = setup.options.invalid_reason(); !why.empty()) throw InputError("simulation." + why);
  setup.payload = p.schedule();
  setup.trajectory = p.trajectory;
  setup.x0 = Vec::Zero(2 * n);
  if (!p.q0.empty()) setup.x0.head(n) = Eigen::Map<const Vec>(p.q0.data(), n);
  if (!p.qdot0.empty()) setup.x0.tail(n) = Eigen::Map<const Vec>(p.qdot0.data(), n);

  std::unique_ptr<Controller> controller;
  if (!a.torque.empty()) {
    controller = std::make_unique<TorqueProfile>(read_torque_profile(a.torque));
    p.controller.type = "none";
  } else {
    controller = make_controller(p);
  }
  const std::string cname = a.torque.empty() ? controller->name() : "open_loop:" + a.torque;

  // Everything is validated: stage the output, run, write, commit.
  const auto out_path = a.out.empty() ? new_run_path("results", p.name) : std::filesystem::path(a.out);
  StagedDirectory dir(out_path);
  const SimulationResult res = simulate(model, setup, *controller);
  write_run_files(dir, p, res, cname);
  dir.commit();

  const auto& s = res.stats;
  fmt::print("{} {}: status {}{}\n", main_job ? "run" : "simulate", p.name, to_string(res.status),
             res.message.empty() ? "" : " (" + res.message + ")");
  fmt::print("  controller {}, t = 0..{} s, {} samples at {} s\n", cname, res.t_reached, s.samples,
             p.simulation.control_period);
  fmt::print("  CVODE: {} steps, {} RHS evaluations (+{} for Jacobians), {} Jacobians, {} reinits; wall {:.3f} s\n",
             s.steps, s.rhs_evals, s.rhs_evals_jacobian, s.jac_evals, s.reinits, res.wall_time_s);
  const auto& log = res.log;
  auto col_max = [&](const char* c) {
    double m = 0.0;
    const int k = log.column(c);
    for (const auto& r : log.rows) m = std::max(m, std::abs(r[static_cast<size_t>(k)]));
    return m;
  };
  fmt::print("  max |e1| = {:.4g} rad, max |e2| = {:.4g} rad, max |tip_defl1| = {:.4g} m, max |tip_defl2| = {:.4g} m\n",
             col_max("e1"), col_max("e2"), col_max("tip_defl1"), col_max("tip_defl2"));
  fmt::print("  peak |tau1| = {:.4g} N m, peak |tau2| = {:.4g} N m, saturated samples {}\n", col_max("tau1"),
             col_max("tau2"), res.saturated_samples);
  fmt::print("results: {}\n", out_path.string());
  return res.ok() ? kExitOk : kExitNotOk;
}

}  // namespace

void add_simulate_command(CLI::App& app, int& exit_code, const std::string& argv0) {
  auto sa = std::make_shared<SimArgs>();
  CLI::App* sim = app.add_subcommand("simulate", "Simulate a problem (open loop with --torque, else its controller)");
  sim->add_option("problem", sa->problem, "Problem YAML file")->required();
  sim->add_option("--torque", sa->torque, "Open-loop torque profile CSV (columns t,tau1,tau2; piecewise constant)");
  sim->add_option("--q0", sa->q0, "Initial configuration q (nq comma-separated values)")->delimiter(',');
  sim->add_option("--t-end", sa->t_end, "Override simulation.t_end [s]")->check(CLI::PositiveNumber);
  sim->add_option("--controller", sa->controller, "Override controller.type (pd | none)");
  sim->add_option("--out", sa->out, "Run directory (default results/<name>-<UTC time>)");
  sim->add_option("--seed", sa->seed, "Override the problem's seed")->check(CLI::NonNegativeNumber);
  sim->callback([sa, &exit_code] { exit_code = execute(*sa, sa->problem, false); });

  auto ra = std::make_shared<SimArgs>();
  CLI::App* run = app.add_subcommand("run", "The main job: the paper's scenario (problems/paper.yaml by default)");
  run->add_option("problem", ra->problem, "Problem YAML file (default problems/paper.yaml)");
  run->add_option("--out", ra->out, "Run directory (default results/<name>-<UTC time>)");
  run->add_option("--seed", ra->seed, "Override the problem's seed")->check(CLI::NonNegativeNumber);
  run->callback([ra, &exit_code, argv0] {
    exit_code = execute(*ra, ra->problem.empty() ? default_problem_path(argv0) : ra->problem, true);
  });
}

}  // namespace flexarm::cli
