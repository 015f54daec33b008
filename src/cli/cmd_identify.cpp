// flexarm identify LOG --modal N [--columns u,y] [--inputs ...] [--outputs ...] [--dt T] [--split F]
//                  [--detrend] [--block-rows S] [--json] [--out DIR] [--no-plots]
// flexarm identify LOG --problem P --estimate KEYS [--inputs ...] [--outputs ...] [--split F]
//                  [--segment-samples L] [--starts N] [--seed S] [--threads N] [--json] [--out DIR] [--no-plots]
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <sstream>
#include <thread>

#include <limits>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/problem_options.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/identification/modal_job.hpp"
#include "flexarm/io/csv.hpp"
#include "flexarm/identification_job/identify_output.hpp"
#include "flexarm/schema/problem.hpp"

namespace flexarm::cli {
namespace {

struct IdentifyArgs {
  std::string log, problem, out, progress{"auto"};
  std::vector<std::string> columns, inputs, outputs, segments, estimate, sets;
  int modal{0}, block_rows{0}, segment_samples{50}, starts{4};
  long seed{1};
  unsigned threads{0};
  double dt{0.0}, split{0.5};
  bool json{false}, no_plots{false}, detrend{false}, force{false};
};

bool contains(const std::vector<std::string>& v, const std::string& s) { return std::find(v.begin(), v.end(), s) != v.end(); }

/// The log as a ModalJob: whitespace columns named by --columns, or a CSV with a header (and then a time
/// column `t` if present gives the sample time).
ModalJob load_job(const IdentifyArgs& a) {
  ModalJob job;
  std::vector<std::string> names;
  Mat data;
  double dt = a.dt;
  if (!a.columns.empty()) {
    names = a.columns;
    data = read_whitespace_columns(a.log, names);
  } else {
    names = read_csv_header(a.log);
    data = read_csv_columns(a.log, names);
  }
  if (data.rows() < 2) throw InputError(fmt::format("{}: {} data rows", a.log, data.rows()));
  if (contains(names, "t")) {
    const auto c = std::find(names.begin(), names.end(), "t") - names.begin();
    const double ft = uniform_sample_time(a.log, data.col(c));
    if (a.dt > 0 && std::abs(ft - a.dt) > 1e-6 * ft)
      throw InputError(fmt::format("--dt {} contradicts the time column of {} (step {})", a.dt, a.log, ft));
    dt = ft;
  }
  job.inputs = a.inputs;
  job.outputs = a.outputs;
  if (job.inputs.empty() && job.outputs.empty() && !a.columns.empty()) {
    job.inputs = {names.front()};  // --columns u,y,...: the first is the input, the rest the outputs
    job.outputs.assign(names.begin() + 1, names.end());
  }
  if (job.inputs.empty()) throw InputError(fmt::format("{}: name the input column(s) with --inputs (columns: {})", a.log, fmt::join(names, ",")));
  if (job.outputs.empty()) throw InputError(fmt::format("{}: name the output column(s) with --outputs (columns: {})", a.log, fmt::join(names, ",")));
  auto pick = [&](const std::vector<std::string>& which, const char* opt) {
    for (size_t j = 0; j < which.size(); ++j)
      if (std::find(which.begin(), which.begin() + static_cast<long>(j), which[j]) != which.begin() + static_cast<long>(j))
        throw InputError(fmt::format("{} '{}': the column is given twice", opt, which[j]));
    Mat M(data.rows(), static_cast<Eigen::Index>(which.size()));
    for (size_t j = 0; j < which.size(); ++j) {
      const auto it = std::find(names.begin(), names.end(), which[j]);
      if (it == names.end())
        throw InputError(fmt::format("{} '{}': no such column in {} (columns: {})", opt, which[j], a.log, fmt::join(names, ",")));
      M.col(static_cast<Eigen::Index>(j)) = data.col(it - names.begin());
    }
    return M;
  };
  job.u = pick(job.inputs, "--inputs");
  job.y = pick(job.outputs, "--outputs");
  job.modes = a.modal;
  job.split = a.split;
  job.sample_time = dt;
  job.block_rows = a.block_rows;
  job.detrend = a.detrend;
  for (const auto& seg : a.segments) {
    long b = 0, e = 0;
    char dash = 0, extra = 0;
    std::istringstream ss(seg);
    if (!(ss >> b >> dash >> e) || dash != '-' || (ss >> extra))
      throw InputError(fmt::format("--segments: '{}' is not FIRST-LAST (1-based sample rows, inclusive)", seg));
    job.segments.emplace_back(b - 1, e);
  }
  return job;
}

/// Writes the run directory (staged, committed when complete), then prints the summary (--json) or the
/// table; the exit code follows the report's status.
template <class Write, class Summary, class Table>
int publish(const IdentifyArgs& a, bool ok, Write&& write, Summary&& summary, Table&& table) {
  const auto out_path = a.out.empty() ? new_run_path("results", "identify-" + std::filesystem::path(a.log).stem().string())
                                      : std::filesystem::path(a.out);
  StagedDirectory dir(out_path, (a.force ? ExistingOutput::kReplace : ExistingOutput::kRefuse));
  const std::string plot_note = write(dir);
  dir.commit();
  if (a.json) {
    nlohmann::json j = summary();
    j["results"] = out_path.string();
    std::cout << j.dump(2) << "\n";
  } else {
    fmt::print("log: {}\n{}", a.log, table());
    if (!plot_note.empty()) fmt::print("figure: {}\n", plot_note);
    fmt::print("results: {}\n", out_path.string());
  }
  return ok ? kExitOk : kExitNotOk;
}

/// identify LOG --problem P --estimate KEYS: the grey-box fit of the problem's physical parameters.
void run_greybox(IdentifyArgs a, int& exit_code) {
  if (a.modal > 0) throw InputError("identify: give either --modal N (black-box) or --problem/--estimate (grey-box)");
  if (a.estimate.empty())
    throw InputError("identify --problem: name the parameters with --estimate KEY,KEY,... (e.g. plant.links[0].EI)");
  if (!a.segments.empty() || a.detrend || a.block_rows > 0)
    throw InputError("identify --problem: --segments, --detrend and --block-rows belong to the modal fit (--modal N)");
  const Problem problem = load_problem_with(a.problem, a.sets);
  // Defaults: inputs tau1, tau2; outputs theta1, theta2, tip_defl1, tip_defl2, whichever the log has.
  if (a.inputs.empty()) a.inputs = {"tau1", "tau2"};
  if (a.outputs.empty()) {
    const auto names = a.columns.empty() ? read_csv_header(a.log) : a.columns;
    for (const char* o : {"theta1", "theta2", "tip_defl1", "tip_defl2"})
      if (contains(names, o)) a.outputs.push_back(o);
    if (a.outputs.empty())
      throw InputError(fmt::format("{}: none of theta1, theta2, tip_defl1, tip_defl2 is a column: name the outputs with --outputs", a.log));
  }
  const ModalJob record = load_job(a);
  GreyBoxJob job;
  job.plant = problem.plant;
  job.keys = a.estimate;
  job.u = record.u;
  job.y = record.y;
  job.outputs = record.outputs;
  job.dt = record.sample_time;
  job.split = a.split;
  job.segment_samples = a.segment_samples;
  job.starts = a.starts;
  job.seed = static_cast<std::uint64_t>(a.seed);
  job.threads = a.threads > 0 ? a.threads : std::max(1u, std::thread::hardware_concurrency());
  if (job.segment_samples < 2) throw InputError(fmt::format("--segment-samples must be >= 2, got {}", job.segment_samples));
  // A fit takes seconds to minutes: a line on a terminal (auto), or one JSON object per iteration on
  // stdout before the result (json), as tune has.
  const bool line = a.progress == "auto" && isatty(STDERR_FILENO), js = a.progress == "json";
  if (line || js)
    job.on_progress = [line, js](const GreyBoxProgress& p) {
      if (js) {
        std::cout << nlohmann::json{{"fit", p.fit}, {"stage", p.stage}, {"iteration", p.iteration}, {"cost", p.cost},
                                    {"elapsed_s", p.elapsed_s}}.dump()
                  << "\n" << std::flush;
      } else if (line) {
        std::cerr << fmt::format("\r  grey-box {}: stage {}, iteration {}, cost {:.6g}, {:.1f} s   ", p.fit, p.stage + 1,
                                 p.iteration, p.cost, p.elapsed_s)
                  << std::flush;
      }
    };
  GreyBoxReport rep = run_greybox_identification(job);
  if (auto note = held_torque_note(problem, job.u, job.dt); !note.empty()) rep.notes.insert(rep.notes.begin(), note);
  if (line) std::cerr << "\n";
  exit_code = publish(a, rep.ok(), [&](const StagedDirectory& d) { return write_greybox_files(d, problem, job, rep, a.log, !a.no_plots); },
                      [&] { return greybox_summary(problem, job, rep, a.log); }, [&] { return greybox_table(problem, job, rep); });
}

void run_identify(const IdentifyArgs& a, int& exit_code) {
  if (a.progress != "auto" && a.progress != "json" && a.progress != "none")  // before any work, for either fit
    throw InputError(fmt::format("--progress '{}': expected auto, json or none", a.progress));
  if (!a.out.empty()) check_output_folder(a.out, (a.force ? ExistingOutput::kReplace : ExistingOutput::kRefuse));  // before any work
  if (!a.problem.empty() || !a.estimate.empty() || !a.sets.empty()) {
    if (a.problem.empty() && !a.sets.empty()) throw InputError("identify --set needs --problem PROBLEM (the values it sets)");
    if (a.problem.empty()) throw InputError("identify --estimate needs --problem PROBLEM (the arm the parameters belong to)");
    run_greybox(a, exit_code);
    return;
  }
  if (a.modal <= 0) throw InputError("identify: give --modal N (black-box modal model with N modes) or --problem/--estimate");
  if (!(a.dt >= 0)) throw InputError(fmt::format("--dt must be > 0, got {}", a.dt));
  const ModalJob job = load_job(a);
  const ModalReport rep = run_modal_identification(job);
  exit_code = publish(a, rep.ok(), [&](const StagedDirectory& d) { return write_modal_files(d, job, rep, a.log, !a.no_plots); },
                      [&] { return modal_summary(job, rep, a.log); }, [&] { return modal_table(job, rep); });
}

}  // namespace

void add_identify_command(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<IdentifyArgs>();
  CLI::App* sub = app.add_subcommand(
      "identify", "Identify a model from a recorded run with Ceres: a black-box modal model (--modal N) or the TLFM's "
                  "physical parameters (--problem P --estimate KEYS)");
  sub->add_option("log", a->log, "Log: CSV with a header row, or whitespace columns with --columns")->required();
  sub->add_option("--modal", a->modal, "Black-box modal model with N modes (state order 2N)")->check(decimal_integer(1, 100));
  sub->add_option("--columns", a->columns, "Names of the columns of a whitespace file without header")
      ->delimiter(',')
      ->check(name_list_item());
  sub->add_option("--inputs", a->inputs, "Input columns (default with --columns: the first)")
      ->delimiter(',')
      ->check(name_list_item());
  sub->add_option("--outputs", a->outputs, "Output columns (default with --columns: the rest)")
      ->delimiter(',')
      ->check(name_list_item());
  sub->add_option("--dt", a->dt, "Sample time [s] when the log has no time column (default: normalised time)");
  sub->add_option("--split", a->split, "Fraction of the record that estimates; the rest validates (default 0.5)");
  sub->add_option("--block-rows", a->block_rows, "PO-MOESP block rows (default max(20, 2N + 2))")->check(decimal_integer(1, 100000));
  sub->add_option("--segments", a->segments,
                  "Keep only these sample ranges FIRST-LAST (1-based, inclusive), e.g. 1-400,521-1024; each piece "
                  "has its own initial state, nothing is joined across a cut")
      ->delimiter(',');
  sub->add_flag("--detrend", a->detrend, "Remove the estimation part's means from inputs and outputs (recorded)");
  sub->add_option("--problem", a->problem, "Grey-box: the TLFM problem file whose parameters are estimated");
  add_set_option(sub, a->sets, "the --problem (values held, and the start of the estimated ones)");
  sub->add_option("--estimate", a->estimate,
                  "Grey-box: parameter key paths, e.g. plant.links[0].EI,plant.links[1].EI,plant.payload.mass")
      ->delimiter(',')
      ->check(name_list_item());
  sub->add_option("--segment-samples", a->segment_samples, "Grey-box: samples per multiple-shooting segment (default 50)")->check(decimal_integer(2, 1000000));
  sub->add_option("--starts", a->starts, "Grey-box: starts of the fit, in parallel (default 4: the problem's values, then a seeded Latin hypercube over [value/3, 3 value]); their agreement is checked")->check(decimal_integer(1, 1000));
  sub->add_option("--seed", a->seed, "Grey-box: seed of the random starts")->check(decimal_integer(0, std::numeric_limits<long>::max()));
  sub->add_option("--threads", a->threads, "Grey-box: threads for the Jacobian (default: the machine's cores)")->check(decimal_integer(0, 1024));
  add_output_options(sub, {.out = &a->out, .force = &a->force, .json = &a->json, .no_plots = &a->no_plots,
                          .default_out = "results/identify-<log>-<UTC time>-<pid>", .figures = "the validation figure"});
  sub->add_option("--progress", a->progress,
                  "Grey-box: auto (a line on a terminal), json (one object per iteration on stdout: fit, iteration, "
                  "cost, elapsed_s) or none");
  sub->callback([a, &exit_code] { run_identify(*a, exit_code); });
}

}  // namespace flexarm::cli
