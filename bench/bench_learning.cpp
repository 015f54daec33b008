// Speed of the learners of `flexarm learn` on the paper's 4-state joint error dynamics (Q = R = I):
// each benchmark is one whole job (data generation, every policy iteration, the Riccati reference and
// the Newton iterates). Counters: policy iterations, samples used and the final |P - P*|/|P*|, so the
// speed is read next to what it bought. Continuous learners on the CARE; discrete ones on the plant
// sampled at 1 ms (the paper's rate) with the sampled DARE.
#include <benchmark/benchmark.h>

#include "flexarm/learning/learn_job.hpp"

namespace {

using namespace flexarm;

LearnProblem problem(LearnAlgorithm a) {
  LearnProblem lp;
  lp.name = "bench";
  lp.plant.A = Mat::Zero(4, 4);
  lp.plant.A.topRightCorner(2, 2) = Mat::Identity(2, 2);
  lp.plant.B = Mat::Zero(4, 2);
  lp.plant.B.bottomRows(2) = Mat::Identity(2, 2);
  lp.plant.Q = Mat::Identity(4, 4);
  lp.plant.R = Mat::Identity(2, 2);
  lp.algorithms = {a};
  return lp;  // every other setting at its default, K0 computed (Bass)
}

void run(benchmark::State& state, LearnAlgorithm a, bool exact_exploration) {
  LearnProblem lp = problem(a);
  if (exact_exploration) lp.exploration.kind = Exploration::Kind::kGaussian;
  if (a == LearnAlgorithm::kActorCritic) lp.settings.gradient_gain = 100.0;  // the paper's Gamma
  LearnJob job;
  for (auto _ : state) {
    job = run_learning(lp);
    benchmark::DoNotOptimize(job);
  }
  const LearnReport& r = job.reports.front();
  state.counters["iterations"] = static_cast<double>(r.trace.iterates.size());
  state.counters["samples"] = static_cast<double>(r.trace.samples);
  state.counters["samples_to_1e-8"] = r.samples_to_1e8 ? static_cast<double>(*r.samples_to_1e8) : NAN;
  state.counters["rel_err_P"] = r.rel_err_P;
  state.SetLabel(r.trace.status_text());
}

BENCHMARK_CAPTURE(run, off_policy_multisine_cvode, LearnAlgorithm::kOffPolicy, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run, off_policy_piecewise_exact, LearnAlgorithm::kOffPolicy, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run, irl, LearnAlgorithm::kIrl, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run, q_learning_1ms, LearnAlgorithm::kQLearning, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run, ls_pi_1ms, LearnAlgorithm::kLsPi, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run, rls_pi_1ms, LearnAlgorithm::kRlsPi, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run, actor_critic_gradient_1ms, LearnAlgorithm::kActorCritic, false)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

}  // namespace
