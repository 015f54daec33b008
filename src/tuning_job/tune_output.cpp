#include "flexarm/tuning_job/tune_output.hpp"

#include <cmath>
#include <cctype>
#include <optional>
#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "flexarm/core/error.hpp"
#include "flexarm/core/parallel.hpp"
#include "flexarm/io/atomic_output.hpp"
#include "flexarm/io/json.hpp"
#include "flexarm/io/gnuplot.hpp"
#include "flexarm/schema/run_plots.hpp"
#include "flexarm/schema/problem_keys.hpp"
#include "flexarm/schema/problem_setup.hpp"
#include "flexarm/io/script_string.hpp"
#include "flexarm/tuning_job/run_terms.hpp"

namespace flexarm {
namespace {

using nlohmann::json;


/// The variables' values at x; null each when x is unknown (a start whose search evaluated nothing).
json values(const TuneJob& job, const Vec& x) {
  json j = json::object();
  const bool known = static_cast<size_t>(x.size()) == job.variables.size();
  for (size_t i = 0; i < job.variables.size(); ++i)
    j[job.variables[i].key] = known ? json(x(static_cast<Eigen::Index>(i))) : json(nullptr);
  return j;
}

json outcome(const ScenarioOutcome& o) {
  json t = json::object(), c = json::object();
  for (const auto& [k, v] : o.terms) t[k] = json_number(v);
  for (const auto& [k, v] : o.constraints) c[k] = json_number(v);
  return {{"status", to_string(o.status)}, {"reason", o.reason}, {"objective", json_number(o.objective)}, {"terms", t}, {"constraints", c}};
}

}  // namespace

std::string tune_summary_json(const TuneJob& job, const TuneResult& r, const TuneRunInfo& info,
                              const std::vector<ControllerRun>& comparison) {
  json j;
  put_status(j, r.outcome());
  j["job"] = job.name;
  j["controller"] = job.controller;
  j["best"] = values(job, r.best.x);
  j["start"] = values(job, r.start_point.x);
  j["objective"] = json_number(r.best.objective);
  j["start_objective"] = json_number(r.start_point.objective);
  j["value"] = json_number(r.best.value);
  json weights = json::object();
  for (const auto& [k, w] : job.objective.weights) weights[k] = w;
  j["objective_definition"] = {{"terms", weights},
                               {"aggregate", job.objective.aggregate_name()},
                               {"normalise", job.objective.normalise ? "start" : "none"}};
  j["evaluations"] = r.evaluations;
  j["simulated"] = r.simulated;
  j["replayed"] = r.replayed;
  j["failed"] = r.failed;
  j["infeasible"] = r.infeasible;
  j["time_s"] = r.time_s;
  j["evaluations_per_s"] = r.time_s > 0 ? r.simulated / r.time_s : 0.0;
  j["simulation_s_mean"] = json_number(r.simulations > 0 ? r.simulation_time_s / r.simulations : NAN);  // null: none simulated (all replayed)
  j["shard"] = fmt::format("{}/{}", info.shard_index, info.shard_count);
  j["starts_in_shard"] = shard_starts(job.starts, info.shard_index, info.shard_count);
  if (r.starts.empty())
    j["note"] = fmt::format("shard {}/{} held no starts (the job has {} start(s)): only the start point was evaluated",
                            info.shard_index, info.shard_count, job.starts);
  j["threads"] = info.threads;
  if (!info.merged_from.empty()) j["merged_from"] = info.merged_from;
  j["algorithm"] = job.search.algorithm;
  json starts = json::array();
  for (const auto& s : r.starts)
    starts.push_back({{"start", s.start},
                      {"x0", values(job, s.x0)},
                      {"status", s.outcome.code},
                      {"message", s.outcome.message},
                      {"nlopt_result", s.nlopt_result},
                      {"evaluations", s.evaluations},
                      {"best_value", json_number(s.best.value)},
                      {"best_status", to_string(s.best.status)},
                      {"best", values(job, s.best.x)}});
  j["starts"] = starts;
  json sc = json::array();
  for (size_t s = 0; s < job.scenarios.size(); ++s)
    sc.push_back({{"name", job.scenarios[s].name},
                  {"before", outcome(r.start_point.scenarios[s])},
                  {"after", outcome(r.best.scenarios[s])}});
  j["scenarios"] = sc;
  if (!comparison.empty()) {
    json cmp = json::object();
    for (const auto& c : comparison)
      cmp[c.name] = {{"status", to_string(c.result.status)},
                     {"rms_e1", c.metrics.e1.rms},
                     {"rms_e2", c.metrics.e2.rms},
                     {"max_abs_e1", c.metrics.e1.max_abs},
                     {"max_abs_e2", c.metrics.e2.max_abs},
                     {"rms_tip_defl1", c.metrics.tip_defl1.rms},
                     {"rms_tip_defl2", c.metrics.tip_defl2.rms},
                     {"peak_tau1", c.metrics.tau1.max_abs},
                     {"peak_tau2", c.metrics.tau2.max_abs}};
    j["comparison"] = cmp;
  }
  return j.dump(2) + "\n";
}

std::string tune_history_csv(const TuneResult& r) {
  std::string out = "evaluation,start,index,value,status,best_in_start,best_overall\n";
  int n = 0;
  double overall = r.start_point.value;
  out += fmt::format("{},-1,0,{:.17g},{},{:.17g},{:.17g}\n", n++, r.start_point.value, to_string(r.start_point.status),
                     r.start_point.value, overall);
  for (const auto& s : r.starts) {
    double best = std::numeric_limits<double>::infinity();
    for (size_t k = 0; k < s.values.size(); ++k) {
      best = std::min(best, s.values[k]);
      overall = std::min(overall, s.values[k]);
      out += fmt::format("{},{},{},{:.17g},{},{:.17g},{:.17g}\n", n++, s.start, k, s.values[k], to_string(s.statuses[k]), best,
                         overall);
    }
  }
  return out;
}

std::string tune_scenarios_csv(const TuneJob& job, const TuneResult& r) {
  std::string out = "scenario,quantity,start,best\n";
  for (size_t s = 0; s < job.scenarios.size(); ++s) {
    const auto& a = r.start_point.scenarios[s];
    const auto& b = r.best.scenarios[s];
    out += fmt::format("{},objective,{:.10g},{:.10g}\n", a.name, a.objective, b.objective);
    for (const auto& [k, v] : a.terms)
      out += fmt::format("{},{},{:.10g},{:.10g}\n", a.name, k, v, b.terms.count(k) ? b.terms.at(k) : std::nan(""));
    for (const auto& [k, v] : a.constraints)
      out += fmt::format("{},constraint:{},{:.10g},{:.10g}\n", a.name, k, v,
                         b.constraints.count(k) ? b.constraints.at(k) : std::nan(""));
  }
  return out;
}

std::string tuned_problem_yaml(const TuneJob& job, const Vec& x) {
  std::string head = fmt::format("# {} with the values found by flexarm tune (job {}):\n", printable(job.base.source), printable(job.name));
  for (size_t i = 0; i < job.variables.size(); ++i)
    head += fmt::format("#   {} = {:.17g}\n", job.variables[i].key, x(static_cast<Eigen::Index>(i)));
  return head + to_yaml(with_problem_values(job.base, job.assignment(x)));
}

std::string tune_run_json(const TuneRunInfo& info) {
  json j = {{"shard_index", info.shard_index}, {"shard_count", info.shard_count}, {"threads", info.threads}};
  if (!info.merged_from.empty()) j["merged_from"] = info.merged_from;
  return j.dump(2) + "\n";
}

TuneRunInfo read_tune_run_json(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError(fmt::format("{}: cannot open (is this a flexarm tune run directory?)", path.string()));
  TuneRunInfo info;
  try {
    const json j = json::parse(in);
    info.shard_index = j.at("shard_index").get<int>();
    info.shard_count = j.at("shard_count").get<int>();
    info.threads = j.at("threads").get<unsigned>();
  } catch (const json::exception& e) {
    throw InputError(fmt::format("{}: not a tune run file ({})", path.string(), e.what()));
  }
  if (info.shard_count < 1 || info.shard_index < 0 || info.shard_index >= info.shard_count)
    throw InputError(fmt::format("{}: shard {}/{} is not valid", path.string(), info.shard_index, info.shard_count));
  return info;
}

std::vector<ControllerRun> compare_start_and_best(const TuneJob& job, const TuneResult& r, unsigned threads) {
  // Every scenario the search weighed, with the start and the best values: what was tuned is what is shown.
  const size_t S = job.scenarios.size();
  std::vector<ControllerRun> runs(2 * S);
  const TuneEvaluation* evals[2] = {&r.start_point, &r.best};
  parallel_for(2 * S, threads, [&](size_t k) {
    const size_t s = k / 2, i = k % 2;
    const Problem p = with_problem_values(job.scenarios[s].problem, job.assignment(evals[i]->x));
    const ArmModel model(p.plant);
    const SimulationSetup setup = simulation_setup(p, model);
    // The run's files are named after it: one path component of letters, digits, '.', '-' and '_'.
    std::string name = fmt::format("{}_{}", i == 0 ? "start" : "tuned", job.scenarios[s].name);
    for (char& ch : name)
      if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '.' && ch != '-' && ch != '_') ch = '_';
    runs[k].name = name;
    // The search's own run of this point when it kept it (not when replayed from a journal).
    const auto& kept = s < evals[i]->scenarios.size() ? evals[i]->scenarios[s].run : nullptr;
    if (kept) {
      runs[k].result = *kept;
    } else {
      std::optional<ArmModel> design_storage;
      auto controller = make_controller(job.controller, p, design_model(p, model, design_storage));
      runs[k].result = simulate(model, setup, *controller);
    }
    runs[k].metrics = compute_metrics(runs[k].result.log, setup.payload, p.settling_band_rad,
                                      runs[k].result.saturated_samples, p.simulation.control_period,
                                      setup.trajectory->move());
    for (const auto& st : p.payload_schedule)
      if (st.t > 0) runs[k].payload_steps.push_back(st.t);
  });
  return runs;
}

TuneWritten write_tune_results(const std::filesystem::path& dir, const TuneJob& job, const TuneResult& r,
                               const TuneRunInfo& info, bool plots, unsigned threads) {
  std::string note;
  std::vector<ControllerRun> comparison;
  if (job.compare) {
    comparison = compare_start_and_best(job, r, threads);
    StagedDirectory cmp(dir / "comparison");
    write_run_files(cmp, with_problem_values(job.base, job.assignment(r.best.x)), comparison, 0.0);
    if (plots) note = make_plots(cmp, comparison);
    cmp.commit(false);  // a folder inside the run: the run goes on
  }
  write_file_atomic(dir / "history.csv", tune_history_csv(r));
  write_file_atomic(dir / "scenarios.csv", tune_scenarios_csv(job, r));
  write_file_atomic(dir / "best.problem.yaml", tuned_problem_yaml(job, r.best.x));
  if (plots) {
    std::filesystem::create_directories(dir / "plots");
    const std::string gp = fmt::format(
        "set terminal pngcairo noenhanced size 1000,600 font 'Sans,9'\nset output 'convergence.png'\n"
        "set datafile separator ','\nset datafile columnheaders\nset grid\nset logscale y\n"
        "set xlabel 'evaluation'\nset ylabel 'value (lower is better)'\nset title {}\n"
        "plot '../history.csv' using 1:7 with steps lw 2 title 'best overall', '' using 1:4 with points pt 7 ps 0.4 "
        "title 'each evaluation'\n",
        script_string(fmt::format("flexarm tune {}: convergence ({} starts)", job.name, r.starts.size())));
    const std::string why = run_gnuplot(dir / "plots", "convergence", gp);
    if (!why.empty()) note += (note.empty() ? "" : "; ") + why;
  }
  write_file_atomic(dir / "summary.json", tune_summary_json(job, r, info, comparison));
  return {note, comparison.empty() ? std::string() : comparison_table(comparison)};
}

std::string tune_report(const TuneJob& job, const TuneResult& r) {
  std::string out = fmt::format("{:<32} {:>14} {:>14}\n", "variable", "start", "best");
  for (size_t i = 0; i < job.variables.size(); ++i)
    out += fmt::format("{:<32} {:>14.6g} {:>14.6g}\n", job.variables[i].key,
                       r.start_point.x(static_cast<Eigen::Index>(i)), r.best.x(static_cast<Eigen::Index>(i)));
  out += fmt::format("\n{:<32} {:>14} {:>14}\n", "scenario objective", "start", "best");
  for (size_t s = 0; s < job.scenarios.size(); ++s)
    out += fmt::format("{:<32} {:>14.6g} {:>14.6g}\n", job.scenarios[s].name, r.start_point.scenarios[s].objective,
                       r.best.scenarios[s].objective);
  out += fmt::format("{:<32} {:>14.6g} {:>14.6g}\n", job.objective.aggregate_name(),
                     r.start_point.objective, r.best.objective);
  out += fmt::format("\nstarts:");
  if (r.starts.empty()) out += " none in this shard (only the start point was evaluated)";
  for (const auto& s : r.starts) out += fmt::format(" {} ({} evaluations, {}, best {:.6g})", s.start, s.evaluations, s.nlopt_result, s.best.value);
  out += fmt::format("\n{} evaluations ({} simulated, {} reused from the journal or the start point; {} infeasible, {} failed) in {:.2f} s",
                     r.evaluations, r.simulated, r.replayed, r.infeasible, r.failed, r.time_s);
  if (r.simulations > 0)
    out += fmt::format("; {:.3f} s per scenario simulation, {:.2f} evaluations/s", r.simulation_time_s / r.simulations,
                       r.time_s > 0 ? r.simulated / r.time_s : 0.0);
  return out + "\n";
}

}  // namespace flexarm
