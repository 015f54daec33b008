// The candidate X judged: gain, closed-loop spectrum, double-double residual, stabilising and near-boundary
// checks, status; the forward-error estimate.
#include "flexarm/riccati/riccati.hpp"

#include <chrono>
#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "riccati/riccati_internal.hpp"
#include "solvers/lapack.hpp"

namespace flexarm {
namespace riccati_detail {

Mat gain(const RiccatiProblem& p, const Mat& X) {
  if (is_continuous(p)) return p.R.ldlt().solve(p.B.transpose() * X + p.S.transpose());
  return (p.R + p.B.transpose() * X * p.B).ldlt().solve(p.B.transpose() * X * p.A + p.S.transpose());
}

std::vector<std::complex<double>> eigenvalues(const Mat& M) {
  Vec wr, wi;
  std::vector<std::complex<double>> out;
  const bool ok = solvers::eigenvalues(M, wr, wi) == 0;
  for (Eigen::Index i = 0; i < M.rows(); ++i)
    out.emplace_back(ok ? std::complex<double>(wr(i), wi(i)) : std::complex<double>(NAN, NAN));
  return out;
}

/// Asymptotically stable: Re(lambda) < 0 (continuous), |lambda| < 1 (discrete). An eigenvalue pair that
/// the exact problem puts on the axis / circle is computed only to O(sqrt(eps)) (CAREX 2.5 with eps = 0
/// lands at -3.5e-9 +- 1i): such cases are caught by closed_loop_uncertainty below.
bool stable(const RiccatiProblem& p, const std::vector<std::complex<double>>& ev) {
  for (const auto& l : ev)
    if (is_continuous(p) ? !(l.real() < 0.0) : !(std::abs(l) < 1.0)) return false;
  return true;
}

/// Stable beyond rounding: Re(lambda) < -1e-10 max(1, ||M||) (continuous), |lambda| < 1 - 1e-10
/// (discrete). For gains that start an iteration: a computed -1e-17 for an eigenvalue that is exactly 0
/// (CAREX 4.3's free translation) must not make K0 = 0 "stabilising".
bool clearly_stable(const RiccatiProblem& p, const Mat& M) {
  const double tol = 1e-10 * (is_continuous(p) ? std::max(1.0, M.norm()) : 1.0);
  for (const auto& l : eigenvalues(M))
    if (is_continuous(p) ? !(l.real() < -tol) : !(std::abs(l) < 1.0 - tol)) return false;
  return true;
}

double boundary_distance(const RiccatiProblem& p, const std::vector<std::complex<double>>& ev) {
  double d = INFINITY;
  for (const auto& l : ev) d = std::min(d, is_continuous(p) ? std::abs(l.real()) : std::abs(1.0 - std::abs(l)));
  return d;
}

/// Uncertainty of the closed loop's distance from the boundary for a computed X: how far that distance
/// moves when X takes one more Newton correction dX = L^-1(Res(X)) (L the closed-loop Lyapunov / Stein
/// operator, Res in double-double) — the first-order effect of X's own forward error, measured on the
/// spectrum itself rather than bounded by norms — times 10, and at least eps ||A - B K||. Where the
/// distance does not exceed it, stability is not certain at working precision: CAREX 2.5 with eps = 0
/// (closed loop exactly +-i, computed 3.5e-9 off, Newton converging linearly) and CAREX 2.8 (a
/// stabilising solution 5e-13 off) fall here; CAREX 2.5 with eps = 1e-7 does not. Only evaluated when
/// the distance is below 1e3 sqrt(eps) max(1, ||Ac||) (one extra Lyapunov / Stein solve and spectrum;
/// that correction also gives r.forward_error). `residual`: X's, when known.
double closed_loop_uncertainty(const RiccatiProblem& p, RiccatiResult& r, const Mat* residual) {
  const Mat Ac = p.A - p.B * r.K;
  const double floor = std::numeric_limits<double>::epsilon() * Ac.norm();
  // Prefilter: rounding moves a defective boundary eigenvalue by O(sqrt(eps) ||Ac||); 1e3 times that
  // leaves a wide margin and skips stiff problems whose slow closed-loop modes are far from it in
  // relative terms (CAREX 4.2 heat flow: ||Ac|| ~ 1e4).
  if (!(r.boundary_distance < 1e3 * std::sqrt(std::numeric_limits<double>::epsilon()) * std::max(1.0, Ac.norm())))
    return floor;
  const auto dX = solve_closed_loop_equation(p, Ac, residual ? *residual : residual_matrix(p, r.X));
  if (!dX || !dX->allFinite()) return INFINITY;
  r.forward_error = dX->norm() / std::max(r.X.norm(), 1e-300);  // the same correction estimates it
  const Mat K1 = gain(p, r.X + *dX);
  const double moved = std::abs(boundary_distance(p, eigenvalues(p.A - p.B * K1)) - r.boundary_distance);
  return std::max(10.0 * moved, floor);
}

}  // namespace riccati_detail

using namespace riccati_detail;

double riccati_residual(const RiccatiProblem& in, const Mat& Xd) {
  const RiccatiProblem p = normalized(in);
  const double nx = Xd.norm();
  return residual_matrix(p, Xd).norm() / (nx > 0 ? nx : 1.0);
}

/// Fills X, K, eigenvalues, residual, stability and status of a candidate solution.
void certify_solution(const RiccatiProblem& p, const Mat& X, RiccatiResult& r, double tol, const Mat* residual) {
  const double nx = std::max(X.norm(), 1e-300);
  r.symmetry_error = (X - X.transpose()).norm() / nx;
  r.X = 0.5 * (X + X.transpose());
  r.K = gain(p, r.X);
  r.closed_loop_eigenvalues = eigenvalues(p.A - p.B * r.K);
  r.stabilizing = stable(p, r.closed_loop_eigenvalues);
  r.boundary_distance = boundary_distance(p, r.closed_loop_eigenvalues);
  r.forward_error = NAN;
  if (r.X != X) residual = nullptr;  // it was not the X certified
  r.residual_rel = residual ? residual->norm() / std::max(r.X.norm(), 1e-300) : riccati_residual(p, r.X);
  r.near_boundary = r.stabilizing && r.boundary_distance <= closed_loop_uncertainty(p, r, residual);
  if (!r.X.allFinite() || !std::isfinite(r.residual_rel)) {
    r.status = RiccatiStatus::kNumericalFailure;
    r.message = "the solution is not finite";
  } else if (!r.stabilizing) {
    r.status = RiccatiStatus::kNoStabilizingSolution;
    double worst = -INFINITY;
    for (const auto& l : r.closed_loop_eigenvalues) worst = std::max(worst, is_continuous(p) ? l.real() : std::abs(l));
    r.message = fmt::format("no stabilising solution: the closed loop of the computed X has an eigenvalue {} {:.3g}",
                            is_continuous(p) ? "with real part" : "of modulus", worst);
  } else if (r.residual_rel > tol) {
    r.status = RiccatiStatus::kLargeResidual;
    r.message = fmt::format("relative residual {:.3g} exceeds {:.3g}", r.residual_rel, tol);
  } else {
    r.status = RiccatiStatus::kOk;
    r.message.clear();
  }
}

void estimate_forward_error(const RiccatiProblem& p, RiccatiResult& r) {
  if (!r.stabilizing || std::isfinite(r.forward_error)) return;  // certify's near-boundary test may have it
  const auto dX = solve_closed_loop_equation(p, p.A - p.B * r.K, residual_matrix(p, r.X));
  if (dX) r.forward_error = dX->norm() / std::max(r.X.norm(), 1e-300);
}

}  // namespace flexarm
