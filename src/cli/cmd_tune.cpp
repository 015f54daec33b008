// flexarm tune JOB | tune --resume DIR | merge DIR...: the gain search (docs/TUNING.md).
#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <set>
#include <sstream>

#include <limits>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "cli/commands.hpp"
#include "cli/problem_options.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/core/parallel.hpp"
#include "flexarm/io/output_lock.hpp"
#include "flexarm/io/atomic_output.hpp"
#include "flexarm/io/interrupt_cleanup.hpp"
#include "flexarm/io/json.hpp"
#include "flexarm/schema/run_output.hpp"
#include "flexarm/tuning_job/tune_output.hpp"
#include "flexarm/tuning_job/tune_run.hpp"
#include "flexarm/io/versions.hpp"

namespace flexarm::cli {
namespace {

namespace fs = std::filesystem;

struct TuneArgs {
  std::string job, out, resume, progress{"auto"}, shard, problem;
  std::vector<std::string> sets;
  int max_evaluations{0};
  double max_time{-1.0};
  unsigned threads{0};
  long seed{-1};
  bool json{false}, no_plots{false}, force{false};
};

struct MergeArgs {
  std::vector<std::string> dirs;
  std::string out;
  unsigned threads{0};
  bool json{false}, no_plots{false}, force{false};
};

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw InputError(fmt::format("{}: cannot open", p.string()));
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// "i/N" with 0 <= i < N.
std::pair<int, int> parse_shard(const std::string& s) {
  const auto slash = s.find('/');
  int i = -1, n = -1;
  try {
    if (slash != std::string::npos) {
      size_t a = 0, b = 0;
      i = std::stoi(s.substr(0, slash), &a);
      n = std::stoi(s.substr(slash + 1), &b);
      if (a != slash || b != s.size() - slash - 1) i = -1;
    }
  } catch (...) {
    i = -1;
  }
  if (i < 0 || n < 1 || i >= n) throw InputError(fmt::format("--shard '{}': expected i/N with 0 <= i < N", s));
  return {i, n};
}

/// Progress: a line on a terminal (stderr), one JSON line per evaluation (stdout), or nothing.
std::function<void(const TuneProgress&)> progress_printer(const std::string& mode) {
  const bool line = mode == "auto" && isatty(STDERR_FILENO);
  const bool js = mode == "json";
  auto sim_time = std::make_shared<std::pair<double, int>>(0.0, 0);
  return [=](const TuneProgress& p) {
    const auto& e = p.entry->eval;
    if (!e.replayed) {
      sim_time->first += e.wall_time_s;
      sim_time->second += 1;
    }
    const double per = sim_time->second ? sim_time->first / sim_time->second : 0.0;
    const double remaining = per * std::max(0, p.budget - p.evaluations);
    if (js) {
      nlohmann::json j = {{"evaluation", p.evaluations}, {"budget", p.budget}, {"start", p.entry->start},
                          {"index", p.entry->index},    {"status", to_string(e.status)},  {"replayed", e.replayed},
                          {"elapsed_s", p.elapsed_s},   {"remaining_s_at_most", remaining}};
      j["value"] = json_number(e.value);
      j["best"] = p.best_value;
      std::cout << j.dump() << "\n" << std::flush;
    } else if (line) {
      std::cerr << fmt::format("\r  evaluation {}/{} (start {}), best {:.6g}, {:.1f} s elapsed, at most {:.0f} s left   ",
                               p.evaluations, p.budget, p.entry->start, p.best_value, p.elapsed_s, remaining)
                << std::flush;
    }
  };
}

void print_result(const TuneJob& job, const TuneResult& r, const fs::path& dir, const TuneWritten& w, bool json,
                  const std::string& progress) {
  if (progress == "auto" && isatty(STDERR_FILENO)) std::cerr << "\n";
  if (json) {
    std::cout << read_text(dir / "summary.json") << std::flush;
    return;
  }
  fmt::print("tune {}: {} on {} scenario(s), {} variable(s), {}\n\n{}", printable(job.name), job.controller, job.scenarios.size(),
             job.variables.size(), job.search.algorithm, tune_report(job, r));
  if (!w.comparison_table.empty())
    fmt::print("\nevery scenario with the start and the best values (comparison/):\n{}\n", w.comparison_table);
  if (!w.figures_note.empty()) fmt::print("figures: {}\n", w.figures_note);
  fmt::print("results: {}\n", dir.string());
}

/// Runs (or continues) the search in `dir` (tuning_job/tune_run.hpp) with the progress line and the
/// resume note of the command line.
int run_in(const TuneJob& job, const fs::path& dir, TuneRunInfo info, std::vector<JournalEntry> replay,
           const TuneArgs& a) {
  // On SIGINT, SIGTERM or SIGHUP: this note, then the common cleanup (the lock, a staged comparison, the
  // gnuplots) and the signal's own exit status (io/interrupt_cleanup).
  set_interrupt_note(fmt::format("\nflexarm: interrupted; the journal keeps every finished evaluation: flexarm tune "
                                 "--resume {}\n",
                                 dir.string()));
  const TuneRun run = [&] {
    try {
      return run_tune_in(job, dir, info, std::move(replay), !a.no_plots, progress_printer(a.progress));
    } catch (const OutputError& e) {
      if (!fs::exists(dir / "journal.jsonl")) throw;
      throw OutputError(fmt::format("{}; the journal keeps every evaluation before it: free space, then flexarm tune "
                                    "--resume {}",
                                    e.what(), dir.string()));
    }
  }();
  print_result(job, run.result, dir, run.written, a.json, a.progress);
  return run.result.status == TuneStatus::kOk ? kExitOk : kExitNotOk;
}

int execute_tune(const TuneArgs& a) {
  if (a.progress != "auto" && a.progress != "json" && a.progress != "none")
    throw InputError(fmt::format("--progress '{}': expected auto, json or none", a.progress));
  TuneRunInfo info;
  info.threads = resolve_threads(a.threads);
  if (!a.resume.empty()) {
    if (!a.job.empty() || !a.shard.empty() || a.seed >= 0 || !a.out.empty() || !a.problem.empty() || !a.sets.empty() ||
        a.max_evaluations > 0 || a.max_time >= 0 || a.force)
      throw InputError("--resume DIR continues a run as it was started: give no JOB, --shard, --seed, --out, --force, "
                       "--problem, --set, --max-evaluations or --max-time");
    const fs::path dir = output_path(a.resume, "--resume");
    if (!fs::is_regular_file(dir / "job.yaml") || !fs::is_regular_file(dir / "journal.jsonl"))
      throw InputError(fmt::format("--resume {}: not a flexarm tune run directory (no job.yaml and journal.jsonl)",
                                   dir.string()));
    const OutputLock lock(dir);  // a second --resume of this folder would redo the same evaluations
    const TuneJob job = load_tune_job_text(read_text(dir / "job.yaml"), (dir / "job.yaml").string(), dir.string());
    const TuneRunInfo stored = read_tune_run_json(dir / "run.json");
    info.shard_index = stored.shard_index;
    info.shard_count = stored.shard_count;
    int torn = 0;
    auto entries = read_journal((dir / "journal.jsonl").string(), &torn);
    if (entries.empty()) throw InputError(fmt::format("--resume {}: the journal is empty", dir.string()));
    if (a.progress != "json")
      std::cerr << fmt::format("resuming {}: {} journaled evaluation(s){}\n", dir.string(), entries.size(),
                               torn ? ", 1 torn line dropped" : "");
    return run_in(job, dir, info, std::move(entries), a);
  }
  if (a.job.empty()) throw InputError("tune: give a JOB file, or --resume DIR");
  TuneJobOverrides over;
  over.problem = a.problem;
  for (const auto& text : a.sets) over.set.push_back(parse_problem_setting(text));
  if (a.max_evaluations < 0) throw InputError(fmt::format("--max-evaluations {}: must be >= 1", a.max_evaluations));
  over.max_evaluations = a.max_evaluations;
  if (!std::isfinite(a.max_time) || (a.max_time < 0 && a.max_time != -1.0))
    throw InputError(fmt::format("--max-time {}: must be a finite number of seconds >= 0 (0: no limit)", a.max_time));
  over.max_time_s = a.max_time;
  if (!a.problem.empty() && !fs::is_regular_file(a.problem))
    throw InputError(fmt::format("--problem {}: cannot open the problem file", a.problem));
  TuneJob job = load_tune_job(a.job, over);
  if (a.seed >= 0) job.seed = job.search.seed = static_cast<std::uint64_t>(a.seed);
  if (!a.shard.empty()) {
    std::tie(info.shard_index, info.shard_count) = parse_shard(a.shard);
    // An array larger than the start count is an easy mistake, and a failing task would block a dependent
    // merge for ever (Slurm's afterok): the empty shard evaluates only the start point every shard shares
    // and finishes as a run directory merge accepts.
    if (shard_starts(job.starts, info.shard_index, info.shard_count).empty() && a.progress != "json")
      std::cerr << fmt::format("--shard {}: no starts in this shard (the job has {} start(s)); only the start point "
                               "is evaluated, and the run merges as an empty shard\n",
                               a.shard, job.starts);
  }
  fs::path dir = a.out.empty() ? fs::path() : output_path(a.out, "--out");
  if (dir.empty()) {
    const std::string name = info.shard_count > 1 ? fmt::format("{}-shard{}of{}", job.name, info.shard_index, info.shard_count)
                                                  : job.name;
    dir = new_run_path("results", name);
  } else if (fs::exists(dir) && !fs::is_directory(dir)) {
    throw InputError(fmt::format("--out {}: exists and is not a folder; give a folder that does not exist", dir.string()));
  } else if (fs::exists(dir) && !fs::is_empty(dir) && !a.force) {
    throw InputError(fmt::format("--out {}: exists and is not empty (continue a run with --resume {}, or replace it "
                                 "with --force)",
                                 dir.string(), dir.string()));
  }
  const OutputLock lock(dir);  // held until the run ends: one writer per run directory
  if (a.force && fs::exists(dir)) {  // under the lock: no other run is writing it
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir)) fs::remove_all(e.path(), ec);
    if (ec) throw OutputError(fmt::format("--out {}: could not empty it for --force: {}", dir.string(), ec.message()));
  }
  return run_in(job, dir, info, {}, a);
}

int execute_merge(const MergeArgs& a) {
  if (a.dirs.empty()) throw InputError("merge: give the shards' run directories");
  if (!a.out.empty()) check_output_folder(a.out, (a.force ? ExistingOutput::kReplace : ExistingOutput::kRefuse));  // before any work
  std::string job_text;
  int count = -1;
  std::set<int> seen;
  std::vector<JournalEntry> all;
  std::vector<std::string> from;
  std::vector<std::pair<int, std::string>> shard_of;
  for (const auto& d : a.dirs) {
    const fs::path dir = d;
    const std::string text = read_text(dir / "job.yaml");
    if (job_text.empty()) job_text = text;
    if (text != job_text)
      throw InputError(fmt::format("merge: {} is a different job from {} (job.yaml differs)", d, a.dirs.front()));
    const TuneRunInfo info = read_tune_run_json(dir / "run.json");
    if (count < 0) count = info.shard_count;
    if (info.shard_count != count)
      throw InputError(fmt::format("merge: {} is shard {}/{}, the others are of {}", d, info.shard_index, info.shard_count, count));
    if (!seen.insert(info.shard_index).second)
      throw InputError(fmt::format("merge: shard {}/{} is given twice ({})", info.shard_index, count, d));
    if (!fs::is_regular_file(dir / "summary.json"))
      throw InputError(fmt::format("merge: {} has not finished (no summary.json; continue it with flexarm tune --resume {})", d, d));
    auto e = read_journal((dir / "journal.jsonl").string());
    all.insert(all.end(), e.begin(), e.end());
    from.push_back(fs::absolute(dir).string());
    shard_of.emplace_back(info.shard_index, d);
  }
  std::string missing;
  for (int i = 0; i < count; ++i)
    if (!seen.count(i)) missing += fmt::format("{}{}/{}", missing.empty() ? "" : ", ", i, count);
  if (!missing.empty()) throw InputError(fmt::format("merge: shard(s) {} missing", missing));
  const TuneJob job = load_tune_job_text(job_text, (fs::path(a.dirs.front()) / "job.yaml").string(), a.dirs.front());

  if (!a.json) {
    std::sort(shard_of.begin(), shard_of.end());
    for (const auto& [i, d] : shard_of) {
      const auto held = shard_starts(job.starts, i, count);
      std::string list;
      for (const int s : held) list += fmt::format("{}{}", list.empty() ? "" : ", ", s);
      fmt::print("merge: shard {}/{} ({}) held {}\n", i, count, d,
                 held.empty() ? std::string("no starts (the start point only)")
                              : fmt::format("{} start(s): {}", held.size(), list));
    }
    fmt::print("\n");
  }

  TuneRunInfo info;
  info.threads = resolve_threads(a.threads);
  info.merged_from = from;
  TuneRunOptions opt;
  opt.threads = info.threads;
  opt.replay = all;
  opt.replay_only = true;
  const TuneResult r = run_tune(job, opt);  // every evaluation replayed: nothing is simulated

  const fs::path out = a.out.empty() ? new_run_path("results", job.name + "-merged") : fs::path(a.out);
  StagedDirectory dir(out, (a.force ? ExistingOutput::kReplace : ExistingOutput::kRefuse));
  write_file_atomic(dir.path() / "job.yaml", job_text);
  write_file_atomic(dir.path() / "run.json", tune_run_json(info));
  write_file_atomic(dir.path() / "versions.json", versions_json());
  write_file_atomic(dir.path() / "problem.resolved.yaml", to_yaml(job.base));
  std::string journal;
  for (const auto& e : all) journal += journal_line(e) + "\n";
  write_file_atomic(dir.path() / "journal.jsonl", journal);
  const TuneWritten w = write_tune_results(dir.path(), job, r, info, !a.no_plots, info.threads);
  dir.commit();
  print_result(job, r, out, w, a.json, "none");
  return r.status == TuneStatus::kOk ? kExitOk : kExitNotOk;
}

}  // namespace

void add_tune_command(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<TuneArgs>();
  CLI::App* t = app.add_subcommand("tune", "Gain search with NLopt over the scenarios of a tuning job (problems/tune/)");
  t->add_option("job", a->job, "Tuning job YAML");
  add_out_option(t, a->resume, "Continue the interrupted run in this directory", "--resume");
  t->add_option("--problem", a->problem, "Tune on this problem file instead of the job's problem (its scenarios and variables apply to it)");
  add_set_option(t, a->sets, "the job's base problem (before its scenarios and variables)");
  t->add_option("--max-evaluations", a->max_evaluations, "Evaluations per start (replaces search.max_evaluations)")
      ->check(decimal_integer(1, 1000000000));
  t->add_option("--max-time", a->max_time, "Wall-time budget per start [s] (replaces search.max_time_s; 0: none)")
      ->check(CLI::NonNegativeNumber);
  add_output_options(t, {.out = &a->out, .force = &a->force, .json = &a->json, .no_plots = &a->no_plots});
  t->add_option("--threads", a->threads, "Scenarios simulated at once (default: the machine's cores)")->check(decimal_integer(0, 1024));
  t->add_option("--seed", a->seed, "Override the job's seed")->check(decimal_integer(0, std::numeric_limits<long>::max()));
  t->add_option("--shard", a->shard, "Run only the starts s = i, i+N, ... (i/N, 0 <= i < N); combine with flexarm merge");
  t->add_option("--progress", a->progress, "auto (a line on a terminal) | json (a line per evaluation on stdout) | none");
  t->callback([a, &exit_code] { exit_code = execute_tune(*a); });

  auto m = std::make_shared<MergeArgs>();
  CLI::App* mg = app.add_subcommand("merge", "Combine the run directories of the shards of one tuning job");
  mg->add_option("dirs", m->dirs, "The shards' run directories")->required();
  add_output_options(mg, {.out = &m->out, .force = &m->force, .json = &m->json, .no_plots = &m->no_plots,
                         .default_out = "results/<name>-merged-<UTC time>-<pid>"});
  mg->add_option("--threads", m->threads, "Threads for the comparison runs (default: the machine's cores)")->check(decimal_integer(0, 1024));
  mg->callback([m, &exit_code] { exit_code = execute_merge(*m); });
}

}  // namespace flexarm::cli
