// flexarm learn PROBLEM [--algorithm NAME|all] [--seed N] [--json] [--out DIR] [--no-plots]
#include <chrono>
#include <iostream>

#include <limits>

#include <fmt/format.h>

#include "cli/commands.hpp"
#include "cli/problem_options.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/learning_job/learn_output.hpp"
#include "flexarm/learning_job/learn_problem.hpp"
#include "flexarm/learning_job/learn_run.hpp"

namespace flexarm::cli {
namespace {

struct LearnArgs {
  std::string problem, algorithm, out;
  long seed{-1};
  bool json{false}, no_plots{false}, force{false};
};

void run_learn(const LearnArgs& a, int& exit_code) {
  if (!a.out.empty()) check_output_folder(a.out, (a.force ? ExistingOutput::kReplace : ExistingOutput::kRefuse));  // before any work
  const auto t0 = std::chrono::steady_clock::now();
  LearnProblem lp = load_learn_problem(a.problem);
  LearnJob job;
  try {
    job = run_learn_problem(lp, a.algorithm, a.seed >= 0 ? std::optional<std::uint64_t>(a.seed) : std::nullopt);
  } catch (const OptionError& e) {
    throw InputError(e.message_with("--"));  // the options' flags
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto out_path = a.out.empty() ? new_run_path("results", lp.name) : std::filesystem::path(a.out);
  StagedDirectory dir(out_path, (a.force ? ExistingOutput::kReplace : ExistingOutput::kRefuse));
  const std::string plot_note = write_learn_files(dir, lp, job, wall, !a.no_plots);
  dir.commit();
  bool ok = !job.reports.empty();
  for (const auto& r : job.reports) ok = ok && r.ok;
  if (a.json) {
    nlohmann::json j = learn_summary(lp, job, wall);
    j["results"] = out_path.string();
    std::cout << j.dump(2) << "\n";
  } else {
    fmt::print("{} ({}; K0 {})\n", printable(lp.name), lp.plant.domain == TimeDomain::kContinuous ? "continuous" : "discrete",
               lp.K0.size() ? "given" : "computed");
    for (const auto& n : job.notes) fmt::print("  note: {}\n", n);
    fmt::print("\n{}", learn_table(job));
    if (!plot_note.empty()) fmt::print("figure: {}\n", plot_note);
    fmt::print("results: {}\n", out_path.string());
  }
  exit_code = ok ? kExitOk : kExitNotOk;
}

}  // namespace

void add_learn_command(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<LearnArgs>();
  CLI::App* sub = app.add_subcommand("learn", "Run policy-iteration learners on data and check them against the ARE");
  sub->add_option("problem", a->problem, "Learning problem (YAML, or the JSON of ../shared/data/rl)")->required();
  sub->add_option("--algorithm", a->algorithm,
                  "off-policy | irl | q-learning | ls-pi | rls-pi | actor-critic | all (default: the file's, else "
                  "off-policy in continuous time, q-learning in discrete time)");
  sub->add_option("--seed", a->seed, "Seed of the exploration and resets (default: learn.seed, 1)")->check(decimal_integer(0, std::numeric_limits<long>::max()));
  add_output_options(sub, {.out = &a->out, .force = &a->force, .json = &a->json, .no_plots = &a->no_plots,
                          .figures = "the convergence figure"});
  sub->callback([a, &exit_code] { run_learn(*a, exit_code); });
}

}  // namespace flexarm::cli
