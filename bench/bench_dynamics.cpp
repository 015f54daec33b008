// Speed of one right-hand-side evaluation of the arm (B, h, Cholesky solve) and of its exact
// Jacobian, for 1..4 modes per link. Truth is in tests/; this only measures time.
#include <benchmark/benchmark.h>

#include "flexarm/schema/problem.hpp"
#include "flexarm/model/arm_dynamics.hpp"

namespace {

using namespace flexarm;

ArmParams paper_with_modes(int modes) {
  ArmParams p = load_problem(std::string(FLEXARM_SOURCE_DIR) + "/problems/paper.yaml").plant;
  p.links[0].modes = p.links[1].modes = modes;
  return p;
}

Vec test_state(const ArmModel& m) {
  Vec x = Vec::LinSpaced(m.nx(), 0.01, 0.02);
  x(0) = 0.3;
  x(1) = -0.4;
  return x;
}

void BM_ForwardDynamics(benchmark::State& st) {
  const ArmModel model(paper_with_modes(static_cast<int>(st.range(0))));
  ArmWorkspace ws(model);
  const Vec x = test_state(model);
  const int n = model.nq();
  const Vec2 tau(0.1, 0.02);
  for (auto _ : st) {
    forward_dynamics(model, model.nominal_inertia(), x.head(n), x.tail(n), tau, ws);
    benchmark::DoNotOptimize(ws.qdd.data());
  }
  st.counters["nq"] = n;
}
BENCHMARK(BM_ForwardDynamics)->DenseRange(1, 4);

void BM_MassMatrix(benchmark::State& st) {
  const ArmModel model(paper_with_modes(static_cast<int>(st.range(0))));
  Mat B(model.nq(), model.nq());
  const Vec x = test_state(model);
  for (auto _ : st) {
    mass_matrix(model.nominal_inertia(), x.head(model.nq()), B);
    benchmark::DoNotOptimize(B.data());
  }
}
BENCHMARK(BM_MassMatrix)->DenseRange(1, 4);

void BM_BiasForces(benchmark::State& st) {
  const ArmModel model(paper_with_modes(static_cast<int>(st.range(0))));
  ArmWorkspace ws(model);
  Vec h(model.nq());
  const Vec x = test_state(model);
  const int n = model.nq();
  for (auto _ : st) {
    bias_forces(model.nominal_inertia(), x.head(n), x.tail(n), ws, h);
    benchmark::DoNotOptimize(h.data());
  }
}
BENCHMARK(BM_BiasForces)->DenseRange(1, 4);

void BM_StateJacobian(benchmark::State& st) {
  const ArmModel model(paper_with_modes(static_cast<int>(st.range(0))));
  ArmWorkspace ws(model);
  const Vec x = test_state(model);
  const int n = model.nq();
  Mat J(2 * n, 2 * n);
  for (auto _ : st) {
    forward_dynamics(model, model.nominal_inertia(), x.head(n), x.tail(n), Vec2(0.1, 0.02), ws);
    state_jacobian(model, model.nominal_inertia(), x.head(n), x.tail(n), ws, J);
    benchmark::DoNotOptimize(J.data());
  }
}
BENCHMARK(BM_StateJacobian)->DenseRange(1, 4);

void BM_InertiaTermsRebuild(benchmark::State& st) {
  // The cost of a payload step (rebuilding the mass data).
  const ArmModel model(paper_with_modes(2));
  PayloadParams p{0.357, 0.0};
  for (auto _ : st) benchmark::DoNotOptimize(model.inertia_terms(p));
}
BENCHMARK(BM_InertiaTermsRebuild);

}  // namespace

namespace {
// The inertia's factor and solve alone: flexarm's fixed-size SpdFactor against Eigen's LLT (dynamic
// and fixed size) on the paper arm's B (nq = 6) at a deflected configuration.
Mat paper_inertia() {
  const flexarm::ArmModel model(flexarm::load_problem(std::string(FLEXARM_SOURCE_DIR) + "/problems/paper.yaml").plant);
  Vec q = Vec::Zero(model.nq());
  q(1) = 0.4;
  q(2) = 0.01;
  Mat B;
  flexarm::mass_matrix(model.nominal_inertia(), q, B);
  return B;
}
void BM_SpdFactorFlexarm(benchmark::State& st) {
  const Mat B = paper_inertia();
  flexarm::SpdFactor f(static_cast<int>(B.rows()));
  Vec x = Vec::Ones(B.rows());
  for (auto _ : st) {
    benchmark::DoNotOptimize(f.compute(B));
    f.solve_in_place(x);
    benchmark::DoNotOptimize(x.data());
  }
}
BENCHMARK(BM_SpdFactorFlexarm);
void BM_SpdFactorEigenDynamic(benchmark::State& st) {
  const Mat B = paper_inertia();
  Eigen::LLT<Mat> f(B.rows());
  Vec x = Vec::Ones(B.rows());
  for (auto _ : st) {
    f.compute(B);
    f.solveInPlace(x);
    benchmark::DoNotOptimize(x.data());
  }
}
BENCHMARK(BM_SpdFactorEigenDynamic);
void BM_SpdFactorEigenFixed6(benchmark::State& st) {
  const Eigen::Matrix<double, 6, 6> B = paper_inertia();
  Eigen::LLT<Eigen::Matrix<double, 6, 6>> f;
  Eigen::Matrix<double, 6, 1> x = Eigen::Matrix<double, 6, 1>::Ones();
  for (auto _ : st) {
    f.compute(B);
    f.solveInPlace(x);
    benchmark::DoNotOptimize(x.data());
  }
}
BENCHMARK(BM_SpdFactorEigenFixed6);
}  // namespace
