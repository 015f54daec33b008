#include "flexarm/tuning_job/tune_search.hpp"

#include <algorithm>

#include <chrono>
#include <cmath>
#include <cstring>
#include <map>
#include <random>

#include <fmt/format.h>

#include "flexarm/core/error.hpp"

namespace flexarm {

const char* to_string(TuneStatus s) {
  switch (s) {
    case TuneStatus::kOk: return "ok";
    case TuneStatus::kNoFeasiblePoint: return "no_feasible_point";
    case TuneStatus::kNotSearched: return "not_searched";
  }
  return "unknown";
}
namespace {

using Key = std::vector<std::uint64_t>;

Key bits(const Vec& x) {
  Key k(static_cast<size_t>(x.size()));
  for (Eigen::Index i = 0; i < x.size(); ++i) std::memcpy(&k[static_cast<size_t>(i)], &x(i), sizeof(double));
  return k;
}

}  // namespace

std::vector<int> shard_starts(int starts, int index, int count) {
  FLEXARM_CHECK(count >= 1 && index >= 0 && index < count, "shard index out of range");
  std::vector<int> s;
  for (int k = index; k < starts; k += count) s.push_back(k);
  return s;
}

Vec start_point(const TuneJob& job, int start) {
  if (start == 0) return job.initial_point();
  std::seed_seq seq{static_cast<std::uint32_t>(job.seed & 0xffffffffu), static_cast<std::uint32_t>(job.seed >> 32),
                    static_cast<std::uint32_t>(start)};
  std::mt19937_64 gen(seq);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Vec x(static_cast<Eigen::Index>(job.variables.size()));
  for (size_t i = 0; i < job.variables.size(); ++i) {
    const auto& v = job.variables[i];
    const double z = u(gen);
    x(static_cast<Eigen::Index>(i)) = v.log ? v.lower * std::pow(v.upper / v.lower, z) : v.lower + z * (v.upper - v.lower);
  }
  return x;
}

TuneResult run_tune(const TuneJob& job, const TuneRunOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  TuneEvaluator evaluator(job, opt.threads);
  TuneResult res;
  std::map<Key, TuneEvaluation> cache;
  const JournalEntry* reference = nullptr;
  for (const auto& e : opt.replay) {
    if (e.start < 0) {
      reference = &e;
    } else {
      cache.emplace(bits(e.eval.x), e.eval);
    }
  }
  const auto starts = shard_starts(job.starts, opt.shard_index, opt.shard_count);
  const int budget = 1 + static_cast<int>(starts.size()) * job.search.max_evaluations;
  auto report = [&](const JournalEntry& entry) {
    if (!opt.on_evaluation) return;
    TuneProgress p;
    p.entry = &entry;
    p.evaluations = res.evaluations;
    p.budget = budget;
    p.best_value = res.best.value;
    p.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    opt.on_evaluation(p);
  };

  auto count = [&](const TuneEvaluation& e) {
    res.failed += e.status == EvalStatus::kFailed;
    res.infeasible += e.status == EvalStatus::kInfeasible;
    if (!e.replayed)
      for (const auto& o : e.scenarios)
        if (!o.terms.empty()) {
          res.simulation_time_s += o.wall_time_s;
          ++res.simulations;
        }
  };

  // The reference: the start point, from the journal or simulated (an infeasible start stops here).
  JournalEntry ref;
  if (reference) {
    ref = *reference;
    ref.eval.replayed = true;
    evaluator.set_reference(ref.eval);
    ++res.replayed;
  } else {
    if (opt.replay_only) throw InputError("merge: no journal has the start point's evaluation");
    ref.eval = evaluator.calibrate();
    ++res.simulated;
  }
  count(ref.eval);
  // The runs (logs) of an evaluation are kept only by the start point and the best one (the comparison
  // shows them): the cache and the starts' bests hold the outcomes without them.
  auto without_runs = [](TuneEvaluation e) {
    for (auto& o : e.scenarios) o.run.reset();
    return e;
  };
  cache.emplace(bits(ref.eval.x), without_runs(ref.eval));  // start 0 begins there
  res.start_point = ref.eval;
  res.best = ref.eval;
  res.evaluations = 1;
  report(ref);

  for (const int s : starts) {
    StartOutcome so;
    so.start = s;
    so.x0 = start_point(job, s);
    OptimizerSettings settings = job.search;
    settings.seed = job.seed + static_cast<std::uint64_t>(s);
    settings.failure_value = evaluator.reference_objective() + 1e6;  // only if the objective itself threw
    std::string missing;
    int index = 0;
    const Objective objective = [&](const Vec& x) {
      JournalEntry entry;
      entry.start = s;
      entry.index = index++;
      const auto hit = cache.find(bits(x));
      if (hit != cache.end()) {
        entry.eval = hit->second;
        entry.eval.replayed = true;
        ++res.replayed;
      } else if (opt.replay_only) {
        if (missing.empty()) missing = fmt::format("start {} evaluation {}", s, entry.index);
        return settings.failure_value;
      } else {
        entry.eval = evaluator.evaluate(x);
        ++res.simulated;
        cache.emplace(bits(x), without_runs(entry.eval));
      }
      ++res.evaluations;
      ++so.evaluations;
      count(entry.eval);
      so.values.push_back(entry.eval.value);
      so.statuses.push_back(entry.eval.status);
      if (so.values.size() == 1 || entry.eval.value < so.best.value) so.best = without_runs(entry.eval);
      if (entry.eval.value < res.best.value) res.best = entry.eval;
      report(entry);
      return entry.eval.value;
    };
    const OptimizeResult r = minimize(objective, so.x0, job.space(), settings);
    if (!missing.empty())
      throw InputError(fmt::format("merge: {} is in no journal (a shard is missing or did not finish)", missing));
    so.nlopt_result = r.nlopt_result;
    so.outcome = so.evaluations > 0 ? r.outcome() : Status{"not_searched", r.nlopt_result + " (no point evaluated)"};
    res.starts.push_back(std::move(so));
  }
  const bool searched = res.starts.empty() || std::any_of(res.starts.begin(), res.starts.end(),
                                                          [](const StartOutcome& o) { return o.evaluations > 0; });
  res.status = res.best.status != EvalStatus::kOk ? TuneStatus::kNoFeasiblePoint
               : searched                          ? TuneStatus::kOk
                                                   : TuneStatus::kNotSearched;
  if (res.status == TuneStatus::kNoFeasiblePoint)
    res.message = fmt::format("no evaluated point is feasible (the best, {}: {})", to_string(res.best.status),
                              res.best.reason.empty() ? "no reason given" : res.best.reason);
  else if (res.status == TuneStatus::kNotSearched)
    res.message = "NLopt evaluated no point in any start (each start's message says why): the best point is the start point";
  res.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace flexarm
