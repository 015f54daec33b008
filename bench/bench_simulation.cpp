// Wall time of the paper's 50 s scenario under the joint PD at 1 kHz zero-order hold, with the
// integrator options side by side: analytic vs difference-quotient Jacobian, BDF vs Adams, Newton vs
// fixed-point iteration, CVODE re-initialised at every torque change vs continued across it, and
// several tolerances.
#include <benchmark/benchmark.h>

#include <cmath>
#include <map>
#include <mutex>

#include "flexarm/control/joint_pd.hpp"
#include "flexarm/schema/problem.hpp"
#include "flexarm/schema/problem_setup.hpp"
#include "flexarm/model/arm_model.hpp"
#include "flexarm/simulation/metrics.hpp"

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
  r.stats.for_each([&](const char* name, long value) { st.counters[name] = static_cast<double>(value); });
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

// Every controller of the paper's main job on its 50 s scenario, with each integrator, side by side
// ("problem_file" = paper.yaml's own settings; adams_fp = CVODE Adams with fixed-point iteration, the
// settings paper.yaml had before the Runge–Kutta pairs).
// Counters: the worst relative error of the metrics (RMS and max |e1|, |e2|, RMS tip deflections)
// against a BDF rtol 1e-10 / atol 1e-13 reference of the same controller, and the final state's error
// relative to its norm. The reference is simulated once per controller, outside the timing.
struct Reference {
  RunMetrics metrics;
  Vec x_end;
};

Vec final_state(const SimulationResult& r, int nx) {
  Vec x(nx);
  for (int i = 0; i < nx; ++i) x(i) = r.log.rows.back()[static_cast<size_t>(1 + i)];
  return x;
}

const Reference& reference(const Problem& p, const ArmModel& model, const std::string& controller) {
  static std::map<std::string, Reference> cache;
  static std::mutex m;
  std::lock_guard<std::mutex> lock(m);
  auto it = cache.find(controller);
  if (it != cache.end()) return it->second;
  SimulationSetup s = simulation_setup(p, model);
  s.options.method = "bdf";
  s.options.rtol = 1e-10;
  s.options.atol = 1e-13;
  auto c = make_controller(controller, p, model);
  const auto r = simulate(model, s, *c);
  Reference ref{compute_metrics(r.log, s.payload, p.settling_band_rad, r.saturated_samples, s.options.control_period),
                final_state(r, model.nx())};
  return cache.emplace(controller, ref).first->second;
}

double metrics_error(const RunMetrics& a, const RunMetrics& b) {
  double worst = 0.0;
  auto rel = [&](double x, double y) { worst = std::max(worst, std::abs(x - y) / std::max(std::abs(y), 1e-300)); };
  rel(a.e1.rms, b.e1.rms);
  rel(a.e2.rms, b.e2.rms);
  rel(a.e1.max_abs, b.e1.max_abs);
  rel(a.e2.max_abs, b.e2.max_abs);
  rel(a.tip_defl1.rms, b.tip_defl1.rms);
  rel(a.tip_defl2.rms, b.tip_defl2.rms);
  return worst;
}

void BM_PaperController(benchmark::State& st, const char* controller, const char* method, double rtol, double atol) {
  const Problem p = load_problem(std::string(FLEXARM_SOURCE_DIR) + "/problems/paper.yaml");
  const ArmModel model(p.plant);
  const Reference& ref = reference(p, model, controller);
  SimulationSetup s = simulation_setup(p, model);
  if (method[0] != '\0') {  // else the problem file's own settings
    const std::string m = method;
    s.options.method = m == "adams_fp" ? "adams" : m;  // today's (the former paper.yaml's) CVODE settings
    s.options.nonlinear_solver = m == "adams_fp" ? "fixed_point" : "newton";
    s.options.rtol = rtol;
    s.options.atol = atol;
  }
  SimulationResult r;
  for (auto _ : st) {
    auto c = make_controller(controller, p, model);
    r = simulate(model, s, *c);
    if (!r.ok()) st.SkipWithError(r.message.c_str());
  }
  if (!r.ok()) return;
  const auto m = compute_metrics(r.log, s.payload, p.settling_band_rad, r.saturated_samples, s.options.control_period);
  st.counters["metric_err"] = metrics_error(m, ref.metrics);
  st.counters["x_end_err"] = (final_state(r, model.nx()) - ref.x_end).norm() / ref.x_end.norm();
  st.counters["steps"] = static_cast<double>(r.stats.steps);
  st.counters["rhs"] = static_cast<double>(r.stats.rhs_evals);
  st.counters["us_per_hold"] = 1e6 * r.wall_time_s / static_cast<double>(r.stats.samples);
}

#define FLEXARM_PAPER_CASES(ctrl)                                                                                    \
  BENCHMARK_CAPTURE(BM_PaperController, ctrl##_problem_file, #ctrl, "", 0.0, 0.0)                                    \
      ->Unit(benchmark::kMillisecond)->Iterations(1);                                                                \
  BENCHMARK_CAPTURE(BM_PaperController, ctrl##_bdf_1e-8, #ctrl, "bdf", 1e-8, 1e-10)                                  \
      ->Unit(benchmark::kMillisecond)->Iterations(1);                                                                \
  BENCHMARK_CAPTURE(BM_PaperController, ctrl##_hold_dp5_1e-5, #ctrl, "hold_dp5", 1e-5, 1e-8)                         \
      ->Unit(benchmark::kMillisecond)->Iterations(1);                                                                \
  BENCHMARK_CAPTURE(BM_PaperController, ctrl##_hold_dp5_1e-6, #ctrl, "hold_dp5", 1e-6, 1e-9)                         \
      ->Unit(benchmark::kMillisecond)->Iterations(1);                                                                \
  BENCHMARK_CAPTURE(BM_PaperController, ctrl##_hold_dp5_1e-8, #ctrl, "hold_dp5", 1e-8, 1e-10)                        \
      ->Unit(benchmark::kMillisecond)->Iterations(1);                                                                \
  BENCHMARK_CAPTURE(BM_PaperController, ctrl##_dopri5_1e-6, #ctrl, "dopri5", 1e-6, 1e-9)                             \
      ->Unit(benchmark::kMillisecond)->Iterations(1);                                                                \
  BENCHMARK_CAPTURE(BM_PaperController, ctrl##_adams_fp_1e-6, #ctrl, "adams_fp", 1e-6, 1e-9)                        \
      ->Unit(benchmark::kMillisecond)->Iterations(1);                                                                \
  BENCHMARK_CAPTURE(BM_PaperController, ctrl##_dopri5_1e-8, #ctrl, "dopri5", 1e-8, 1e-10)                            \
      ->Unit(benchmark::kMillisecond)->Iterations(1);                                                                \
  BENCHMARK_CAPTURE(BM_PaperController, ctrl##_fehlberg78_1e-8, #ctrl, "fehlberg78", 1e-8, 1e-10)                    \
      ->Unit(benchmark::kMillisecond)->Iterations(1)

FLEXARM_PAPER_CASES(ct_pid);
FLEXARM_PAPER_CASES(adaptive);
FLEXARM_PAPER_CASES(rl);
FLEXARM_PAPER_CASES(lqr);
FLEXARM_PAPER_CASES(rl_modal);

}  // namespace
