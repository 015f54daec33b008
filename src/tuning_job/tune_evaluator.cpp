#include "flexarm/tuning_job/tune_evaluator.hpp"

#include <chrono>
#include <cmath>
#include <optional>
#include <limits>

#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "flexarm/core/parallel.hpp"
#include "flexarm/schema/problem_keys.hpp"
#include "flexarm/schema/problem_setup.hpp"
#include "flexarm/model/arm_model.hpp"
#include "flexarm/tuning_job/run_terms.hpp"

namespace flexarm {

const char* to_string(EvalStatus s) {
  static constexpr const char* kNames[] = {"ok", "infeasible", "failed"};
  return kNames[static_cast<int>(s)];
}

std::optional<EvalStatus> parse_eval_status(const std::string& s) {
  for (auto v : {EvalStatus::kOk, EvalStatus::kInfeasible, EvalStatus::kFailed})
    if (s == to_string(v)) return v;
  return std::nullopt;
}
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kFailurePenalty = 1000.0;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

TuneEvaluator::TuneEvaluator(const TuneJob& job, unsigned threads) : job_(job), threads_(std::max(1u, threads)) {}

ScenarioOutcome TuneEvaluator::run_scenario(size_t s, const Vec& x) const {
  const auto t0 = std::chrono::steady_clock::now();
  ScenarioOutcome o;
  o.name = job_.scenarios[s].name;
  o.objective = kNaN;
  auto finish = [&](EvalStatus status, const std::string& reason) {
    o.status = status;
    o.reason = reason;
    o.wall_time_s = seconds_since(t0);
    return o;
  };
  try {
    const Problem p = with_problem_values(job_.scenarios[s].problem, job_.assignment(x));
    const ArmModel model(p.plant);
    std::optional<ArmModel> design_storage;
    auto controller = make_controller(job_.controller, p, design_model(p, model, design_storage));
    const SimulationSetup setup = simulation_setup(p, model);
    if (job_.constraints.stability) {
      const double rho = closed_loop_spectral_radius(model, setup, *controller);
      const double growth = std::log(rho) / setup.options.control_period;
      o.constraints["stability"] = growth - job_.constraints.max_growth_rate;
      if (!(o.constraints["stability"] <= kConstraintTolerance))
        return finish(EvalStatus::kInfeasible, fmt::format("stability: the linearised sampled loop has spectral radius {:.9g}, "
                                                "growth rate ln(rho)/T = {:.6g} /s > {} /s (not simulated)",
                                                rho, growth, job_.constraints.max_growth_rate));
    }
    auto simulated = std::make_shared<SimulationResult>(simulate(model, setup, *controller));
    const SimulationResult& run = *simulated;
    if (!run.ok())
      return finish(EvalStatus::kFailed, fmt::format("{} at t = {:.6g} s: {}", to_string(run.status), run.t_reached, run.message));
    o.run = simulated;
    o.terms = objective_terms(run, model, setup, p.settling_band_rad);
    for (const auto& [k, v] : o.terms)
      if (!std::isfinite(v)) return finish(EvalStatus::kFailed, fmt::format("objective term {} is {}", k, v));
    const auto c = run_constraints(run, model);
    if (job_.constraints.peak_torque) o.constraints["peak_torque"] = c.at("peak_torque");
    if (job_.constraints.joint_range) o.constraints["joint_range"] = c.at("joint_range");
    std::string violated;
    for (const auto& [k, v] : o.constraints)
      if (!(v <= kConstraintTolerance)) violated += fmt::format("{}{} = {:.6g}", violated.empty() ? "" : ", ", k, v);
    if (!violated.empty()) return finish(EvalStatus::kInfeasible, "violated: " + violated);
    return finish(EvalStatus::kOk, "");
  } catch (const std::exception& e) {
    return finish(EvalStatus::kFailed, e.what());
  }
}

void TuneEvaluator::score(TuneEvaluation& e) const {
  FLEXARM_CHECK(calibrated_, "TuneEvaluator::score before the reference is set");
  FLEXARM_CHECK(e.scenarios.size() == job_.scenarios.size(), "evaluation with the wrong number of scenarios");
  double violation = 0.0;
  bool all_simulated = true, failed = false, infeasible = false;
  e.reason.clear();
  for (size_t s = 0; s < e.scenarios.size(); ++s) {
    auto& o = e.scenarios[s];
    if (o.status == EvalStatus::kFailed) failed = true;
    if (o.status == EvalStatus::kInfeasible) infeasible = true;
    if (o.status != EvalStatus::kOk && e.reason.empty()) e.reason = o.name + ": " + o.reason;
    for (const auto& [k, v] : o.constraints) violation += std::max(0.0, v);
    if (o.terms.empty()) {
      o.objective = kNaN;
      all_simulated = false;
      continue;
    }
    double num = 0.0, den = 0.0;
    for (const auto& [name, w] : job_.objective.weights) {
      const double term = o.terms.at(name);
      if (job_.objective.normalise) {
        const double ref = ref_terms_[s].at(name);
        if (ref == 0.0) continue;  // zero at the start (e.g. settling without a payload step): left out
        num += w * term / ref;
      } else {
        num += w * term;
      }
      den += w;
    }
    o.objective = job_.objective.normalise ? (den > 0 ? num / den : 0.0) : num;
  }
  std::vector<double> objectives;
  for (const auto& o : e.scenarios) objectives.push_back(o.objective);
  e.objective = all_simulated ? job_.objective.combine(objectives) : kNaN;
  const double scale = ref_objective_ != 0.0 ? std::abs(ref_objective_) : 1.0;
  if (failed) {
    e.status = EvalStatus::kFailed;
    e.value = ref_objective_ + kFailurePenalty * scale;
  } else if (infeasible) {
    e.status = EvalStatus::kInfeasible;
    const double j = std::isfinite(e.objective) ? std::max(e.objective, ref_objective_) : ref_objective_;
    e.value = j + scale * (1.0 + violation);
  } else {
    e.status = EvalStatus::kOk;
    e.value = e.objective;
  }
}

TuneEvaluation TuneEvaluator::simulate_all(const Vec& x) const {
  TuneEvaluation e;
  e.x = x;
  e.scenarios.resize(job_.scenarios.size());
  // With every core granted, up to 4 scenarios per core run all at once: the cores time-slice equal runs,
  // n T / c instead of ceil(n / c) T when n is not a multiple of c (3 scenarios on 2 cores: 1.5 T, not 2 T;
  // flexarm tune problems/tune/paper_ct_pid.yaml: its search 6.41 s -> 5.22 s). With fewer threads asked
  // for, never more than asked.
  const size_t n = job_.scenarios.size();
  const unsigned cores = resolve_threads(0);
  const unsigned workers = threads_ >= cores && n <= 4 * static_cast<size_t>(cores) ? static_cast<unsigned>(n) : threads_;
  parallel_for(n, workers, [&](size_t s) { e.scenarios[s] = run_scenario(s, x); });
  return e;
}

TuneEvaluation TuneEvaluator::evaluate(const Vec& x) const {
  const auto t0 = std::chrono::steady_clock::now();
  TuneEvaluation e = simulate_all(x);
  score(e);
  e.wall_time_s = seconds_since(t0);
  return e;
}

void TuneEvaluator::set_reference(const TuneEvaluation& start) {
  FLEXARM_CHECK(start.scenarios.size() == job_.scenarios.size(), "reference with the wrong number of scenarios");
  ref_terms_.clear();
  for (const auto& o : start.scenarios) {
    if (o.status != EvalStatus::kOk)
      throw InputError(fmt::format("{}: the start point is not feasible in scenario '{}': {} (tuning needs a "
                                   "feasible start: change the initial values or the bounds)",
                                   job_.source, o.name, o.reason));
    ref_terms_.push_back(o.terms);
  }
  calibrated_ = true;
  ref_objective_ = 0.0;  // score() needs a scale; the start's own J defines it
  TuneEvaluation copy = start;
  score(copy);
  ref_objective_ = copy.objective;
}

TuneEvaluation TuneEvaluator::calibrate() {
  // Simulate the start without a reference, then make it the reference and score it.
  const auto t0 = std::chrono::steady_clock::now();
  TuneEvaluation e = simulate_all(job_.initial_point());
  set_reference(e);
  score(e);
  e.wall_time_s = seconds_since(t0);
  return e;
}

}  // namespace flexarm
