// flexarm linearize PROBLEM [--q q] [--outputs ...] [--controller NAME]: the linearize job
// (linearize_job/linearize_job.hpp) on a problem file, its files and its table.
#include <iostream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/problem_options.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/io/atomic_output.hpp"
#include "flexarm/linearize_job/linearize_job.hpp"
#include "flexarm/linearize_job/linearize_output.hpp"
#include "flexarm/schema/controller_registry.hpp"

namespace flexarm::cli {
namespace {

struct LinearizeArgs {
  std::string problem, out;
  LinearizeOptions options;
  std::vector<std::string> sets;
  bool json{false}, no_plots{false}, force{false};
};

void run_linearize(const LinearizeArgs& a, int& exit_code) {
  if (!a.out.empty()) check_output_folder(a.out, (a.force ? ExistingOutput::kReplace : ExistingOutput::kRefuse));
  const Problem p = load_problem_with(a.problem, a.sets);
  LinearizeReport r;
  try {
    r = linearize_problem(p, a.options);
  } catch (const OptionError& e) {
    throw InputError(e.message_with("--"));  // the options' flags
  }
  const auto out_path = a.out.empty() ? new_run_path("results", "linearize-" + p.name) : std::filesystem::path(a.out);
  StagedDirectory dir(out_path, (a.force ? ExistingOutput::kReplace : ExistingOutput::kRefuse));
  nlohmann::json j = write_linearize_files(dir, p, r, !a.no_plots);
  dir.commit();
  exit_code = r.ok() ? kExitOk : kExitNotOk;
  print_outcome(j, a.json ? std::string() : linearize_table(p, r), out_path, a.json, a.no_plots);
}

}  // namespace

void add_linearize_command(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<LinearizeArgs>();
  CLI::App* sub = app.add_subcommand(
      "linearize", "The arm's linear model (continuous and ZOH-sampled) with poles, zeros, PBH tests, Bode and loop margins");
  sub->add_option("problem", a->problem, "Problem YAML file")->required();
  add_set_option(sub, a->sets);
  sub->add_option("--q", a->options.q, "Configuration q to linearise at (nq values; zero deflections; default 0)")->delimiter(',');
  sub->add_option("--outputs", a->options.outputs,
                  "Outputs y = C x: theta1, theta2, dtheta1, dtheta2, tip_defl1, tip_defl2, strain1, strain2 "
                  "(default theta1,theta2,tip_defl1,tip_defl2)")
      ->delimiter(',');
  sub->add_option("--bode", a->options.bode, "Frequency responses INPUT:OUTPUT,... (default: every input with every output)")
      ->delimiter(',');
  sub->add_option("--points", a->options.points, "Frequencies of the Bode tables (default 400, log-spaced)")->check(decimal_integer(0, 1000000000));
  sub->add_option("--controller", a->options.controller,
                  "Also the sampled loop with this controller of the problem: closed-loop poles and the gain, phase and "
                  "disk margins broken at each plant input (linearised at the reference's start)");
  add_output_options(sub, {.out = &a->out, .force = &a->force, .json = &a->json, .no_plots = &a->no_plots,
                          .default_out = "results/linearize-<name>-<UTC time>-<pid>"});
  sub->callback([a, &exit_code] { run_linearize(*a, exit_code); });
}

}  // namespace flexarm::cli
