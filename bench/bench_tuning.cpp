// One evaluation of the paper's tuning job (problems/tune/paper_ct_pid.yaml: the computed-torque PID on
// the 50 s scenario for three payload cases) on 1 and 2 threads: the scenarios of an evaluation are
// simulated in parallel, so this is the speed-up of `flexarm tune --threads` on this machine. The time
// per 50 s simulation is the counter sim_s. The whole search is a timed CLI run (docs/TUNING.md).
// BM_ProblemWithValues: what one scenario's problem at a point costs (the problem written as YAML,
// the values set, read back and validated), against the evaluation it precedes.
#include <benchmark/benchmark.h>

#include "flexarm/schema/problem_keys.hpp"
#include "flexarm/tuning_job/tune_evaluator.hpp"

namespace {

using namespace flexarm;

void BM_PaperJobEvaluation(benchmark::State& st) {
  const TuneJob job = load_tune_job(std::string(FLEXARM_SOURCE_DIR) + "/problems/tune/paper_ct_pid.yaml");
  TuneEvaluator ev(job, static_cast<unsigned>(st.range(0)));
  ev.calibrate();
  const Vec x = job.initial_point();
  TuneEvaluation e;
  for (auto _ : st) {
    e = ev.evaluate(x);
    if (e.status != EvalStatus::kOk) st.SkipWithError(e.reason.c_str());
  }
  double sim = 0.0;
  for (const auto& o : e.scenarios) sim += o.wall_time_s;
  st.counters["scenarios"] = static_cast<double>(e.scenarios.size());
  st.counters["sim_s"] = sim / static_cast<double>(e.scenarios.size());
}
BENCHMARK(BM_PaperJobEvaluation)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->Iterations(2)->UseRealTime();

void BM_ProblemWithValues(benchmark::State& st) {
  const TuneJob job = load_tune_job(std::string(FLEXARM_SOURCE_DIR) + "/problems/tune/paper_ct_pid.yaml");
  const auto values = job.assignment(job.initial_point());
  for (auto _ : st) benchmark::DoNotOptimize(with_problem_values(job.scenarios.front().problem, values));
  st.counters["values"] = static_cast<double>(values.size());
}
BENCHMARK(BM_ProblemWithValues)->Unit(benchmark::kMillisecond);

}  // namespace
