// The design bench's analyses, timed: Welch's FRF of a 30 s, 1 ms two-input log (the experiment of
// problems/experiment.yaml), the LQG loop analysis of problems/paper_sensors.yaml (margins at 2 inputs
// and 4 readings, the MIMO disk margins), and one excitation sample of each kind.
#include <benchmark/benchmark.h>

#include <random>

#include "flexarm/analysis/frf.hpp"
#include "flexarm/linearize_job/linearize_job.hpp"
#include "flexarm/schema/problem.hpp"
#include "flexarm/simulation/excitation.hpp"

namespace {

const std::string kSource = FLEXARM_SOURCE_DIR;

void BM_FrfWelchTwoInputsFourOutputs30s(benchmark::State& state) {
  const long n = 30001;
  std::mt19937_64 g(1);
  std::normal_distribution<double> n01(0, 1);
  flexarm::Mat u(n, 2), y(n, 4);
  for (long k = 0; k < n; ++k) {
    u.row(k) << n01(g), n01(g);
    y.row(k) << n01(g), n01(g), n01(g), n01(g);
  }
  for (auto _ : state) benchmark::DoNotOptimize(flexarm::estimate_frf(u, y, 0.001, {}));
}
BENCHMARK(BM_FrfWelchTwoInputsFourOutputs30s)->Unit(benchmark::kMillisecond);

void BM_LinearizeLqgLoop(benchmark::State& state) {
  const flexarm::Problem p = flexarm::load_problem(kSource + "/problems/paper_sensors.yaml");
  flexarm::LinearizeOptions o;
  o.controller = "lqr";
  for (auto _ : state) benchmark::DoNotOptimize(flexarm::linearize_problem(p, o));
}
BENCHMARK(BM_LinearizeLqgLoop)->Unit(benchmark::kMillisecond);

void BM_ExcitationSample(benchmark::State& state) {
  flexarm::ExcitationSpec s;
  s.type = static_cast<flexarm::ExcitationType>(state.range(0));
  s.amplitude = {1.0, 0.1};
  s.band_hz = {0.5, 50.0};
  s.period = 10.0;
  const flexarm::Excitation e(s, 0.001, 50.0);
  double t = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(e.value(t));
    t = t < 49.0 ? t + 0.001 : 0.0;
  }
  state.SetLabel(flexarm::to_string(s.type));
}
BENCHMARK(BM_ExcitationSample)->Arg(1)->Arg(2)->Arg(3);

}  // namespace
