// The job layer's calls that the Python module binds, timed from C++ (scripts/python_overhead.py times
// the same calls from Python): the paper's 50 s LQR simulation and the CARE of the 12-state arm.
#include <benchmark/benchmark.h>

#include "flexarm/linearize_job/linearize_job.hpp"
#include "flexarm/riccati/riccati.hpp"
#include "flexarm/schema/problem.hpp"
#include "flexarm/simulation_job/simulate_job.hpp"

namespace {

const std::string kPaper = std::string(FLEXARM_SOURCE_DIR) + "/problems/paper.yaml";

void BM_SimulateJobLqr50s(benchmark::State& state) {
  const flexarm::Problem p = flexarm::load_problem(kPaper);
  flexarm::SimulateOptions o;
  o.controllers = {"lqr"};
  for (auto _ : state) benchmark::DoNotOptimize(flexarm::run_simulations(p, o));
}
BENCHMARK(BM_SimulateJobLqr50s)->Unit(benchmark::kMillisecond);

void BM_RiccatiCareOfTheArm(benchmark::State& state) {
  const flexarm::Problem p = flexarm::load_problem(kPaper);
  const flexarm::LinearizeReport lin = flexarm::linearize_problem(p, {});
  flexarm::RiccatiProblem rp;
  rp.A = lin.continuous.A;
  rp.B = lin.continuous.B;
  rp.Q = flexarm::Mat::Identity(12, 12);
  rp.Q(0, 0) = rp.Q(1, 1) = 100.0;
  rp.R = flexarm::Mat::Identity(2, 2);
  for (auto _ : state) benchmark::DoNotOptimize(flexarm::solve_riccati(rp));
}
BENCHMARK(BM_RiccatiCareOfTheArm)->Unit(benchmark::kMicrosecond);

}  // namespace
