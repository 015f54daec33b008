// Speed of the modal-state controllers on the paper's arm (12 states, 1 ms hold): the LQR design
// (linearisation, Van Loan sampling, DARE), the DARE alone, one transition fit, the numerical work of
// one rl_modal proposal (three fits, the DARE, six gain costs whose Stein solves are the stability
// checks: what ModalRL::propose does with the true state), and the 50 s paper scenario simulated with ct_pid, lqr and rl_modal
// side by side (the "rl_modal <= 2x ct_pid").
#include <benchmark/benchmark.h>

#include <random>

#include "flexarm/control/arm_lqr.hpp"
#include "flexarm/control/modal_lqr.hpp"
#include "flexarm/schema/problem.hpp"
#include "flexarm/schema/problem_setup.hpp"
#include "flexarm/learning/transition_fit.hpp"
#include "flexarm/simulation/simulator.hpp"

namespace {

using namespace flexarm;

struct Arm {
  Problem p = load_problem(std::string(FLEXARM_SOURCE_DIR) + "/problems/paper.yaml");
  ArmModel model{p.plant};
  LqrWeights w = lqr_weights(p, model);
  Vec q = linearization_point(p, model);
  ArmLqr d = design_arm_lqr(model, model.nominal_inertia(), q, w, p.simulation.control_period, false);
};

Arm& arm() {
  static Arm a;
  return a;
}

/// A 3 s window of transitions of the sampled arm under the joint PD with probing, in 6 blocks.
TransitionWindow window(const Arm& a) {
  TransitionWindow win(12, 2, 6);
  const Mat K = rl_modal_initial_gain(a.p, a.model);
  std::mt19937_64 rng(1);
  std::normal_distribution<double> g(0.0, 0.1);
  Vec x = Vec::Zero(12), z(15);
  for (int k = 0; k < 3000; ++k) {
    const Vec2 u = -K * x + Vec2(g(rng), 0.1 * g(rng));
    const Vec xn = a.d.sampled.Ad * x + a.d.sampled.Bd * u;
    z << x, u, 1.0;
    win.add(z, z, xn);
    if ((k + 1) % 500 == 0) win.close_block();
    x = xn;
  }
  return win;
}

void BM_ArmLqrDesign(benchmark::State& state) {
  Arm& a = arm();
  for (auto _ : state) {
    ArmLqr d = design_arm_lqr(a.model, a.model.nominal_inertia(), a.q, a.w, a.p.simulation.control_period);
    benchmark::DoNotOptimize(d);
  }
}
BENCHMARK(BM_ArmLqrDesign)->Unit(benchmark::kMicrosecond);

void BM_Dare12(benchmark::State& state) {
  Arm& a = arm();
  for (auto _ : state) {
    RiccatiResult r = solve_sampled_lqr(a.d.sampled);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_Dare12)->Unit(benchmark::kMicrosecond);

/// Newton (Hewer) from a nearby stabilising gain (the learned gain in force), as rl_modal solves it.
void BM_Dare12NewtonWarm(benchmark::State& state) {
  Arm& a = arm();
  RiccatiProblem p;
  p.domain = TimeDomain::kDiscrete;
  p.A = a.d.sampled.Ad;
  p.B = a.d.sampled.Bd;
  p.Q = a.d.sampled.Qd;
  p.R = a.d.sampled.Rd;
  p.S = a.d.sampled.Sd;
  RiccatiOptions o;
  o.method = RiccatiMethod::kNewton;
  o.K0 = 1.05 * a.d.K;
  RiccatiResult r;
  for (auto _ : state) {
    r = solve_riccati(p, o);
    benchmark::DoNotOptimize(r);
  }
  state.counters["iterations"] = r.iterations;
  state.counters["K_err"] = (r.K - a.d.K).norm() / a.d.K.norm();
  state.SetLabel(to_string(r.status));
}
BENCHMARK(BM_Dare12NewtonWarm)->Unit(benchmark::kMicrosecond);

void BM_TransitionFit(benchmark::State& state) {
  Arm& a = arm();
  const TransitionSums s = window(a).sum(0, 6);
  for (auto _ : state) {
    TransitionFit f = fit_transitions(s, 12, 2);
    benchmark::DoNotOptimize(f);
  }
}
BENCHMARK(BM_TransitionFit)->Unit(benchmark::kMicrosecond);

void BM_RlModalProposalWork(benchmark::State& state) {
  Arm& a = arm();
  const TransitionWindow win = window(a);
  const Mat K0 = rl_modal_initial_gain(a.p, a.model);
  const Mat Sigma = a.w.x_scale.cwiseAbs2().asDiagonal();
  for (auto _ : state) {
    const TransitionFit f = fit_transitions(win.sum(0, 6), 12, 2), fa = fit_transitions(win.sum(0, 3), 12, 2),
                        fb = fit_transitions(win.sum(3, 6), 12, 2);
    SampledLqr m = a.d.sampled;
    m.Ad = f.Ad;
    m.Bd = f.Bd;
    const RiccatiResult r = solve_sampled_lqr(m);
    // As ModalRL::propose with the true state: the radius on the whole window's model (the log), the
    // costs of the gain in force and of the proposal on the three models (their Stein solves are the
    // stability checks).
    const double rho = spectral_radius(f.Ad - f.Bd * r.K);
    double J = 0;
    for (const auto* g : {&f, &fa, &fb}) {
      SampledLqr mg = a.d.sampled;
      mg.Ad = g->Ad;
      mg.Bd = g->Bd;
      J += gain_cost(mg, K0, Sigma).value_or(0) - gain_cost(mg, r.K, Sigma).value_or(0);
    }
    benchmark::DoNotOptimize(rho);
    benchmark::DoNotOptimize(J);
  }
}
BENCHMARK(BM_RlModalProposalWork)->Unit(benchmark::kMicrosecond);

void BM_PaperScenario(benchmark::State& state, const char* controller) {
  Arm& a = arm();
  SimulationResult r;
  for (auto _ : state) {
    auto c = make_controller(controller, a.p, a.model);
    r = simulate(a.model, simulation_setup(a.p, a.model), *c);
    benchmark::DoNotOptimize(r);
  }
  state.counters["cvode_steps"] = static_cast<double>(r.stats.steps);
  state.counters["rhs_evals"] = static_cast<double>(r.stats.rhs_evals);
  state.SetLabel(to_string(r.status));
}
BENCHMARK_CAPTURE(BM_PaperScenario, ct_pid, "ct_pid")->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK_CAPTURE(BM_PaperScenario, lqr, "lqr")->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK_CAPTURE(BM_PaperScenario, rl_modal, "rl_modal")->Unit(benchmark::kMillisecond)->Iterations(2);

}  // namespace
