// Speed of the grey-box fit (`flexarm identify --problem --estimate`): one multiple-shooting fit of
// EI1, EI2, modal damping and the payload of the paper's arm on a 4 s simulated open-loop record at
// 5 ms with 2 % noise (the test's case), on 1 and 2 threads, and one right-hand side of the templated
// model in double and in a Ceres Jet of dimension 4 (the cost behind each Jacobian).
#include <benchmark/benchmark.h>

#include <random>

#include <ceres/jet.h>

#include "flexarm/identification/greybox_fit.hpp"
#include "flexarm/io/problem_keys.hpp"
#include "flexarm/simulation/simulator.hpp"

namespace {

using namespace flexarm;

const std::vector<std::string> kKeys = {"plant.links[0].EI", "plant.links[1].EI", "plant.damping.modal_zeta",
                                        "plant.payload.mass"};

Problem paper() { return load_problem(std::string(FLEXARM_SOURCE_DIR) + "/problems/paper.yaml"); }

GreyBoxData record() {
  const Problem nominal = paper();
  Problem truth = with_problem_values(nominal, {{"plant.links[0].EI", 1.1 * nominal.plant.links[0].EI},
                                                {"plant.damping.modal_zeta", 0.02}});
  truth.payload_schedule = {{0.0, {0.357, 0.0}}};
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::vector<double> times;
  std::vector<Vec2> torques;
  for (int k = 0; k < 200; ++k) {
    times.push_back(0.02 * k);
    torques.emplace_back(0.5 * U(rng), 0.05 * U(rng));
  }
  TorqueProfile profile(times, torques);
  const ArmModel model(truth.plant);
  SimulationSetup setup;
  setup.options = truth.simulation;
  setup.options.t_end = 4.0;
  setup.options.output_period = 0.005;
  setup.options.rtol = 1e-10;
  setup.options.atol = 1e-12;
  setup.options.saturate = false;
  setup.payload = truth.schedule();
  const SimulationResult run = simulate(model, setup, profile);
  GreyBoxData d;
  d.dt = 0.005;
  d.outputs = {"theta1", "theta2", "tip_defl1", "tip_defl2"};
  const auto N = static_cast<Eigen::Index>(run.log.rows.size()) - 1;
  d.u.resize(N, 2);
  d.y.resize(N, 4);
  std::normal_distribution<double> G(0.0, 1.0);
  for (Eigen::Index k = 0; k < N; ++k) {
    const auto& row = run.log.rows[static_cast<size_t>(k)];
    d.u(k, 0) = row[static_cast<size_t>(run.log.column("tau1"))];
    d.u(k, 1) = row[static_cast<size_t>(run.log.column("tau2"))];
    for (int o = 0; o < 4; ++o) d.y(k, o) = row[static_cast<size_t>(run.log.column(d.outputs[static_cast<size_t>(o)]))];
  }
  for (Eigen::Index o = 0; o < 4; ++o) {
    const double sd = std::sqrt((d.y.col(o).array() - d.y.col(o).mean()).square().mean());
    for (Eigen::Index k = 0; k < N; ++k) d.y(k, o) += 0.02 * sd * G(rng);
  }
  return d;
}

void BM_GreyBoxFit(benchmark::State& st) {
  const GreyBoxModel gm(paper(), kKeys);
  const GreyBoxData d = record();
  GreyBoxFitOptions opt;
  opt.threads = static_cast<unsigned>(st.range(0));
  GreyBoxFit f;
  for (auto _ : st) f = fit_greybox(gm, d, gm.nominal_values(), opt);
  st.counters["iterations"] = f.iterations;
  st.counters["EI1_rel_err"] = f.values(0) / (1.1 * gm.nominal_values()(0)) - 1;
}
BENCHMARK(BM_GreyBoxFit)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

template <class T>
void BM_Derivative(benchmark::State& st) {
  const GreyBoxModel gm(paper(), kKeys);
  const Vec v = gm.nominal_values();
  std::vector<T> p(v.data(), v.data() + v.size());
  VecT<T> x = VecT<T>::Constant(gm.nx(), T(0.01)), xdot;
  for (auto _ : st) {
    gm.derivative(p.data(), x, Vec2(0.1, 0.01), xdot);
    benchmark::DoNotOptimize(xdot.data());
  }
}
BENCHMARK_TEMPLATE(BM_Derivative, double);
BENCHMARK_TEMPLATE(BM_Derivative, ceres::Jet<double, 4>);

}  // namespace
