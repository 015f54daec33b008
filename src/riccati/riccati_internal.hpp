#pragma once
/// @file Private to the riccati area: the steps of solve_riccati that the Ipopt adapter
/// (src/solvers/ipopt_lqr.cpp) shares, so that its answers are certified exactly as the direct ones.
#include <optional>

#include "flexarm/riccati/riccati.hpp"

namespace flexarm {

/// Ac^T X + X Ac + C = 0 (continuous problem) or Ac^T X Ac - X + C = 0 (discrete problem).
std::optional<Mat> solve_closed_loop_equation(const RiccatiProblem& problem, const Mat& Ac, const Mat& C);

/// For a normalized() problem: fills r with X (symmetrised), K, the closed-loop spectrum, the
/// long-double residual, the stabilising and near-boundary checks, and the status against `tol`.
void certify_solution(const RiccatiProblem& normalized_problem, const Mat& X, RiccatiResult& r, double tol);

/// For a normalized() problem and a certified r: the forward-error estimate (sets r.forward_error,
/// unless certification already did).
void estimate_forward_error(const RiccatiProblem& normalized_problem, RiccatiResult& r);

}  // namespace flexarm
