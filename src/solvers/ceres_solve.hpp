#pragma once
// Private to the Ceres adapters: one silent Solve, and the outcome both fits report in the same fields
// (converged, message, iterations, cost).
#include <ceres/ceres.h>

namespace flexarm::solvers {

template <typename Fit>
void solve_silently(ceres::Solver::Options options, ceres::Problem& problem, Fit& out) {
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  out.converged = summary.termination_type == ceres::CONVERGENCE;
  out.message = summary.message;
  out.iterations = static_cast<int>(summary.iterations.size()) - 1;
  out.cost = summary.final_cost;
}

}  // namespace flexarm::solvers
