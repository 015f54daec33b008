#include "flexarm/io/run_output.hpp"

#include <cmath>

#include <nlohmann/json.hpp>

#include "flexarm/io/csv.hpp"
#include "flexarm/io/versions.hpp"

namespace flexarm {
namespace {

struct ColumnStats {
  double rms{0.0}, max_abs{0.0};
};

ColumnStats column_stats(const SimulationLog& log, const std::string& name) {
  ColumnStats s;
  const int c = log.column(name);
  if (c < 0 || log.rows.empty()) return s;
  double sum = 0.0;
  for (const auto& r : log.rows) {
    const double v = r[static_cast<size_t>(c)];
    sum += v * v;
    s.max_abs = std::max(s.max_abs, std::abs(v));
  }
  s.rms = std::sqrt(sum / static_cast<double>(log.rows.size()));
  return s;
}

}  // namespace

std::string summary_json(const Problem& problem, const SimulationResult& r, const std::string& controller) {
  nlohmann::json j;
  j["problem"] = problem.name;
  j["controller"] = controller;
  j["status"] = to_string(r.status);
  j["message"] = r.message;
  j["t_reached"] = r.t_reached;
  j["wall_time_s"] = r.wall_time_s;
  j["integrator"] = {{"method", "CVODE BDF, dense direct linear solver"},
                     {"jacobian", problem.simulation.analytic_jacobian ? "analytic" : "difference_quotient"},
                     {"rtol", problem.simulation.rtol},
                     {"atol", problem.simulation.atol},
                     {"steps", r.stats.steps},
                     {"rhs_evals", r.stats.rhs_evals},
                     {"rhs_evals_jacobian", r.stats.rhs_evals_jacobian},
                     {"jac_evals", r.stats.jac_evals},
                     {"lin_setups", r.stats.lin_setups},
                     {"nonlin_iters", r.stats.nonlin_iters},
                     {"nonlin_conv_fails", r.stats.nonlin_conv_fails},
                     {"err_test_fails", r.stats.err_test_fails},
                     {"reinits", r.stats.reinits},
                     {"control_samples", r.stats.samples}};
  nlohmann::json m;
  for (const char* c : {"e1", "e2", "tip_defl1", "tip_defl2", "tau1", "tau2"}) {
    const auto s = column_stats(r.log, c);
    m[c] = {{"rms", s.rms}, {"max_abs", s.max_abs}};
  }
  m["saturated_samples"] = r.saturated_samples;
  m["saturated_time_s"] = static_cast<double>(r.saturated_samples) * problem.simulation.control_period;
  j["metrics"] = m;
  return j.dump(2) + "\n";
}

std::string versions_json() {
  nlohmann::json j = library_versions();
  return j.dump(2) + "\n";
}

void write_run_files(const StagedDirectory& dir, const Problem& problem, const SimulationResult& result,
                     const std::string& controller) {
  write_file_atomic(dir.path() / "problem.resolved.yaml", to_yaml(problem));
  write_file_atomic(dir.path() / "versions.json", versions_json());
  write_file_atomic(dir.path() / "log.csv", to_csv(result.log));
  write_file_atomic(dir.path() / "summary.json", summary_json(problem, result, controller));
}

}  // namespace flexarm
