// flexarm frf LOG --inputs ... --outputs ... [--problem P]: the frequency response from a log
// (linearize_job/frf_job.hpp), its files and its table.
#include <iostream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/problem_options.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/io/atomic_output.hpp"
#include "flexarm/linearize_job/frf_job.hpp"

namespace flexarm::cli {
namespace {

struct FrfArgs {
  std::string log, problem, out, method{"welch"}, window{"hann"};
  FrfJobOptions options;
  std::vector<std::string> sets;
  bool json{false}, no_plots{false}, force{false};
};

void run_frf_command(FrfArgs a, int& exit_code) {
  if (!a.out.empty()) check_output_folder(a.out, (a.force ? ExistingOutput::kReplace : ExistingOutput::kRefuse));
  if (!parse_frf_method(a.method, a.options.frf.method))
    throw InputError(fmt::format("--method: must be welch or etfe, got '{}'", a.method));
  if (!parse_frf_window(a.window, a.options.frf.window))
    throw InputError(fmt::format("--window: must be hann or rectangular, got '{}'", a.window));
  if (!a.sets.empty() && a.problem.empty()) throw InputError("--set: needs --problem (it changes the problem's keys)");
  std::optional<Problem> p;
  if (!a.problem.empty()) p = load_problem_with(a.problem, a.sets);
  FrfReport r;
  try {
    r = run_frf(a.log, a.options, p ? &*p : nullptr);
  } catch (const OptionError& e) {
    throw InputError(e.message_with("--"));
  }
  const std::string stem = std::filesystem::path(a.log).stem().string();
  const auto out_path = a.out.empty() ? new_run_path("results", "frf-" + stem) : std::filesystem::path(a.out);
  StagedDirectory dir(out_path, (a.force ? ExistingOutput::kReplace : ExistingOutput::kRefuse));
  nlohmann::json j = write_frf_files(dir, r, p ? &*p : nullptr, !a.no_plots);
  dir.commit();
  exit_code = r.ok() ? kExitOk : kExitNotOk;
  print_outcome(j, a.json ? std::string() : frf_summary_text(r), out_path, a.json, a.no_plots);
}

}  // namespace

void add_frf_command(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<FrfArgs>();
  CLI::App* sub = app.add_subcommand(
      "frf", "Frequency response from a log (Welch H1 or ETFE) with coherence and 95 % bounds, beside linearize's model");
  sub->add_option("log", a->log, "CSV log with a header row and a uniform time column t (e.g. simulate's <controller>.csv)")
      ->required();
  sub->add_option("--inputs", a->options.inputs, "Input columns (default tau1)")->delimiter(',');
  sub->add_option("--outputs", a->options.outputs,
                  "Output columns (default theta1; e.g. meas_theta1, meas_strain1, tip_defl1)")
      ->delimiter(',');
  sub->add_option("--problem", a->problem,
                  "Problem YAML: its arm linearised (ZOH at the control period when the log is at it) beside the estimate");
  add_set_option(sub, a->sets);
  sub->add_option("--q", a->options.q,
                  "Configuration of the model (the joint angles, or nq values; default the log's mean joint angles)")
      ->delimiter(',');
  sub->add_option("--method", a->method, "welch (averaged segments; coherence and bounds) or etfe (the whole record)");
  sub->add_option("--window", a->window, "hann (default) or rectangular (whole periods of a periodic excitation)");
  sub->add_option("--segment", a->options.frf.segment,
                  "Samples per segment (default: the largest power of two with 16 half-overlapped segments)")
      ->check(decimal_integer(0, 1000000000));
  sub->add_option("--overlap", a->options.frf.overlap, "Segment overlap in [0, 1) (default 0.5)");
  sub->add_option("--t-start", a->options.t_start, "Analyse from this time [s] (leave out a transient; default 0)");
  sub->add_option("--t-end", a->options.t_end, "Analyse up to this time [s] (default: the end)");
  add_output_options(sub, {.out = &a->out, .force = &a->force, .json = &a->json, .no_plots = &a->no_plots,
                          .default_out = "results/frf-<log>-<UTC time>-<pid>"});
  sub->callback([a, &exit_code] { run_frf_command(*a, exit_code); });
}

}  // namespace flexarm::cli
