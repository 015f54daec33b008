// Wall time of the paper's 50 s scenario under the joint PD at 1 kHz zero-order hold, with the
// integrator options side by side: analytic vs difference-quotient Jacobian, BDF vs Adams, Newton vs
// fixed-point iteration, CVODE re-initialised at every torque change vs continued across it, and
// several tolerances.
#include <benchmark/benchmark.h>

#include "flexarm/io/problem.hpp"
#include "flexarm/model/arm_model.hpp"

namespace {

using namespace flexarm;

struct Case {
  const char* method;
  bool analytic;
  double rtol, atol;
  double reinit_jump;
  const char* nonlinear{"newton"};
};

void run_case(benchmark::State& st, const Case& c) {
  const Problem p = load_problem(std::string(FLEXARM_SOURCE_DIR) + "/problems/paper.yaml");
  const ArmModel model(p.plant);
  SimulationSetup s;
  s.options = p.simulation;
  s.options.method = c.method;
  s.options.analytic_jacobian = c.analytic;
  s.options.rtol = c.rtol;
  s.options.atol = c.atol;
  s.options.reinit_torque_jump = c.reinit_jump;
  s.options.nonlinear_solver = c.nonlinear;
  s.payload = p.schedule();
  s.trajectory = p.reference();
  SimulationResult r;
  for (auto _ : st) {
    PDController pd(Vec2(p.controllers.pd.kp[0], p.controllers.pd.kp[1]),
                    Vec2(p.controllers.pd.kd[0], p.controllers.pd.kd[1]));
    r = simulate(model, s, pd);
    if (!r.ok()) st.SkipWithError(r.message.c_str());
  }
  st.counters["steps"] = static_cast<double>(r.stats.steps);
  st.counters["rhs"] = static_cast<double>(r.stats.rhs_evals);
  st.counters["rhs_jac"] = static_cast<double>(r.stats.rhs_evals_jacobian);
  st.counters["jacs"] = static_cast<double>(r.stats.jac_evals);
  st.counters["reinits"] = static_cast<double>(r.stats.reinits);
}

void BM_Paper50s(benchmark::State& st, Case c) { run_case(st, c); }
BENCHMARK_CAPTURE(BM_Paper50s, bdf_analytic_rtol1e-8, Case{"bdf", true, 1e-8, 1e-10, 0.0})->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_Paper50s, bdf_dq_rtol1e-8, Case{"bdf", false, 1e-8, 1e-10, 0.0})->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_Paper50s, bdf_analytic_noreinit_rtol1e-8, Case{"bdf", true, 1e-8, 1e-10, 1e9})->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_Paper50s, adams_analytic_rtol1e-8, Case{"adams", true, 1e-8, 1e-10, 0.0})->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_Paper50s, adams_fixed_point_rtol1e-8, Case{"adams", true, 1e-8, 1e-10, 0.0, "fixed_point"})->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_Paper50s, adams_fixed_point_rtol1e-6, Case{"adams", true, 1e-6, 1e-9, 0.0, "fixed_point"})->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_Paper50s, bdf_analytic_rtol1e-6, Case{"bdf", true, 1e-6, 1e-8, 0.0})->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_Paper50s, bdf_analytic_rtol1e-4, Case{"bdf", true, 1e-4, 1e-6, 0.0})->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
