// Speed of the grey-box fit (`flexarm identify --problem --estimate`):
//  * BM_IdentifyDeLuca3s: issue #15's job — the De Luca-Siciliano arm, 3 s of bang-bang torques logged at
//    1 ms with 1 % noise, EI1, EI2 and the payload from a start 30 % off, the job's defaults (4 starts,
//    stages, mode basis, halves, validation) on 2 threads; by linear solver and derivative route, with
//    the largest relative difference of the estimates from the dense_qr job's;
//  * BM_GreyBoxFit: one fit of EI1, EI2, modal damping and the payload of the paper's arm on a 4 s
//    record at 5 ms with 2 % noise, on 1 and 2 threads, by linear solver;
//  * one right-hand side of the model: double, Jets of dimension 4 and 16, and the analytic derivatives
//    (f, ∂f/∂x, ∂f/∂p) the fit uses.
#include <benchmark/benchmark.h>

#include <random>

#include <ceres/jet.h>

#include "flexarm/identification/greybox_fit.hpp"
#include "flexarm/identification/greybox_job.hpp"
#include "flexarm/io/csv.hpp"
#include "flexarm/schema/problem_keys.hpp"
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
  static const Vec reference = [&] {
    GreyBoxFitOptions o = opt;
    o.linear_solver = "dense_qr";
    return fit_greybox(gm, d, gm.nominal_values(), o).values;
  }();
  opt.linear_solver = kSolvers[st.range(1)];
  GreyBoxFit f;
  for (auto _ : st) f = fit_greybox(gm, d, gm.nominal_values(), opt);
  st.SetLabel(opt.linear_solver);
  st.counters["iterations"] = f.iterations;
  st.counters["EI1_rel_err"] = f.values(0) / (1.1 * gm.nominal_values()(0)) - 1;
  st.counters["max_rel_diff_vs_dense_qr"] = (f.values - reference).cwiseQuotient(reference).cwiseAbs().maxCoeff();
}
BENCHMARK(BM_GreyBoxFit)->ArgsProduct({{1, 2}, {0, 1, 2}})->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

Problem deluca() { return load_problem(std::string(FLEXARM_SOURCE_DIR) + "/problems/deluca_siciliano.yaml"); }

GreyBoxJob deluca_job() {
  const Problem truth = deluca();
  std::mt19937_64 rng(21);
  const GreyBoxData d = testing::simulated_record(
      truth, testing::torque_file(std::string(FLEXARM_SOURCE_DIR) + "/problems/torques/deluca_bang_bang.csv"), 3.0, 0.001,
      0.01, rng);
  GreyBoxJob job;
  job.plant = with_problem_values(truth, {{"plant.links[0].EI", 1.3}, {"plant.links[1].EI", 0.7}, {"plant.payload.mass", 0.13}}).plant;
  job.keys = {"plant.links[0].EI", "plant.links[1].EI", "plant.payload.mass"};
  job.u = d.u;
  job.y = d.y;
  job.outputs = d.outputs;
  job.dt = d.dt;
  job.threads = 2;
  return job;
}

/// Args: linear solver (index into kSolvers), derivatives (0 analytic, 1 jets).
void BM_IdentifyDeLuca3s(benchmark::State& st) {
  static const GreyBoxJob base = deluca_job();
  static const Vec reference = [] {
    GreyBoxJob j = base;
    j.linear_solver = "dense_qr";
    return run_greybox_identification(j).fit.values;
  }();
  GreyBoxJob job = base;
  job.linear_solver = kSolvers[st.range(0)];
  job.derivatives = st.range(1) == 0 ? "analytic" : "jets";
  GreyBoxReport r;
  for (auto _ : st) r = run_greybox_identification(job);
  st.SetLabel(job.linear_solver + " " + job.derivatives + " " + to_string(r.status));
  st.counters["EI2_rel_err"] = r.fit.values(1) - 1.0;
  st.counters["payload_rel_err"] = r.fit.values(2) / 0.1 - 1.0;
  st.counters["max_rel_diff_vs_dense_qr"] = (r.fit.values - reference).cwiseQuotient(reference).cwiseAbs().maxCoeff();
}
BENCHMARK(BM_IdentifyDeLuca3s)->Args({2, 0})->Args({0, 0})->Args({1, 0})->Args({2, 1})->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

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
BENCHMARK_TEMPLATE(BM_Derivative, ceres::Jet<double, 16>);

void BM_AnalyticDerivatives(benchmark::State& st) {
  const GreyBoxModel gm(paper(), kKeys);
  const Vec v = gm.nominal_values();
  const GreyBoxModel::Point pt = gm.point(v.data());
  GreyBoxModel::Workspace ws(gm);
  const Vec x = Vec::Constant(gm.nx(), 0.01);
  Vec xdot;
  Mat A, F;
  for (auto _ : st) {
    gm.jacobians(pt, x, Vec2(0.1, 0.01), ws, xdot, &A, &F);
    benchmark::DoNotOptimize(A.data());
  }
}
BENCHMARK(BM_AnalyticDerivatives);

}  // namespace
