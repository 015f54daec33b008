// Lyapunov (Bartels–Stewart), Stein (doubling; Kronecker for the small learning problems) and the closed-
// loop equation of a Riccati problem.
#include "flexarm/riccati/riccati.hpp"

#include <chrono>
#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "riccati/riccati_internal.hpp"
#include "flexarm/riccati/matrix_equations.hpp"
#include "solvers/lapack.hpp"

namespace flexarm {

using namespace riccati_detail;
namespace riccati_detail {

std::optional<Mat> ClosedLoopBasis::correction(const Mat& Rm) const {
  if (empty()) return std::nullopt;
  Mat Y = -(V.transpose() * Rm * V);
  double scale = 1.0;
  // T^T Y + Y T = scale * (-V^T Rm V)
  const int info = solvers::triangular_sylvester(true, false, 1, T, T, Y, scale);
  if (info < 0 || !(scale > 0)) return std::nullopt;
  Mat dX;
  if (orthogonal) {
    dX = V * (Y / scale) * V.transpose();
  } else {
    const Mat Z = Vt.solve(Y / scale);
    dX = Vt.solve(Z.transpose()).transpose();
  }
  return Mat(0.5 * (dX + dX.transpose()));
}

ClosedLoopBasis closed_loop_basis(const Mat& Ac) {
  ClosedLoopBasis b;
  Mat T = Ac, U;
  Vec wr, wi;
  int selected = 0;
  if (solvers::real_schur(T, U, wr, wi, solvers::Select::kNone, selected) != 0) return b;
  b.T = std::move(T);
  b.V = std::move(U);
  b.orthogonal = true;
  return b;
}

}  // namespace riccati_detail

std::optional<Mat> solve_lyapunov(const Mat& A, const Mat& C) { return closed_loop_basis(A).correction(C); }

std::optional<Mat> solve_stein_doubling(const Mat& A, const Mat& C) {
  Eigen::EigenSolver<Mat> es(A, false);
  if (!(es.eigenvalues().cwiseAbs().maxCoeff() < 1.0)) return std::nullopt;
  Mat X = C, M = A;
  for (int k = 0; k < 64; ++k) {
    const Mat Xn = X + M.transpose() * X * M;
    M = M * M;
    const bool done = (Xn - X).norm() <= 1e-17 * Xn.norm() || M.norm() < 1e-300;
    X = Xn;
    if (done || M.norm() * M.norm() * X.norm() <= 1e-18 * X.norm()) break;
  }
  if (!X.allFinite()) return std::nullopt;
  return Mat(0.5 * (X + X.transpose()));
}

std::optional<Mat> solve_stein(const Mat& A, const Mat& Q, double gamma) {
  const auto n = A.rows();
  FLEXARM_CHECK(A.cols() == n && Q.rows() == n && Q.cols() == n, "solve_stein: size mismatch");
  // vec(A^T P A) = (A^T (x) A^T) vec(P)
  Mat L = Mat::Identity(n * n, n * n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) L.block(i * n, j * n, n, n) -= gamma * A(j, i) * A.transpose();
  Eigen::FullPivLU<Mat> lu(L);
  if (!lu.isInvertible()) return std::nullopt;
  const Vec p = lu.solve(Eigen::Map<const Vec>(Q.data(), n * n));
  Mat P = Eigen::Map<const Mat>(p.data(), n, n);
  return Mat(0.5 * (P + P.transpose()));
}

std::optional<Mat> solve_closed_loop_equation(const RiccatiProblem& p, const Mat& Ac, const Mat& C) {
  return riccati_detail::is_continuous(p) ? solve_lyapunov(Ac, C) : solve_stein_doubling(Ac, C);
}

}  // namespace flexarm
