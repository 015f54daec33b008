// Speed of the grey-box fit (`flexarm identify --problem --estimate`): one multiple-shooting fit of
// EI1, EI2, modal damping and the payload of the paper's arm on a 4 s simulated open-loop record at
// 5 ms with 2 % noise (the test's case), on 1 and 2 threads, and one right-hand side of the templated
// model in double and in a Ceres Jet of dimension 4 (the cost behind each Jacobian).
#include <benchmark/benchmark.h>

#include <ceres/jet.h>

#include "flexarm/identification/greybox_fit.hpp"
#include "flexarm/io/problem_keys.hpp"
#include "simulated_record.hpp"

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
  return testing::simulated_record(truth, 0.02, 11);
}

const char* kSolvers[] = {"dense_qr", "dense_schur", "sparse_schur"};

/// Args: threads, linear solver (index into kSolvers). Counters: Ceres iterations, EI1's error, and the
/// largest difference of the four estimates from the dense_qr fit's (the same optimum, or not).
void BM_GreyBoxFit(benchmark::State& st) {
  const GreyBoxModel gm(paper(), kKeys);
  static const GreyBoxData d = record();
  GreyBoxFitOptions opt;
  opt.threads = static_cast<unsigned>(st.range(0));
  static const Vec reference = fit_greybox(gm, d, gm.nominal_values(), opt).values;
  opt.linear_solver = kSolvers[st.range(1)];
  GreyBoxFit f;
  for (auto _ : st) f = fit_greybox(gm, d, gm.nominal_values(), opt);
  st.SetLabel(opt.linear_solver);
  st.counters["iterations"] = f.iterations;
  st.counters["EI1_rel_err"] = f.values(0) / (1.1 * gm.nominal_values()(0)) - 1;
  st.counters["max_rel_diff_vs_dense_qr"] = (f.values - reference).cwiseQuotient(reference).cwiseAbs().maxCoeff();
}
BENCHMARK(BM_GreyBoxFit)->ArgsProduct({{1, 2}, {0, 1, 2}})->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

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
