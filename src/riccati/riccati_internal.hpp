#pragma once
/// @file Private to the riccati area: what its sources (riccati, direct_solvers, certification,
/// stabilizing_gain, diagnostics, matrix_equations) share, and the steps of solve_riccati that the
/// Ipopt adapter (src/solvers/ipopt_lqr.cpp) uses so that its answers are certified as the direct ones.
#include <complex>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/LU>

#include "flexarm/riccati/riccati.hpp"

namespace flexarm {

/// Ac^T X + X Ac + C = 0 (continuous problem) or Ac^T X Ac - X + C = 0 (discrete problem).
std::optional<Mat> solve_closed_loop_equation(const RiccatiProblem& problem, const Mat& Ac, const Mat& C);

/// For a normalized() problem: fills r with X (symmetrised), K, the closed-loop spectrum, the certified
/// (double-double) residual, the stabilising and near-boundary checks, and the status against `tol`.
/// `residual`: X's residual_matrix when the caller has it (X symmetric), so that it is evaluated neither
/// for the residual nor for the near-boundary test's correction.
void certify_solution(const RiccatiProblem& normalized_problem, const Mat& X, RiccatiResult& r, double tol,
                      const Mat* residual = nullptr);

/// For a normalized() problem and a certified r: the forward-error estimate (sets r.forward_error,
/// unless certification already did).
void estimate_forward_error(const RiccatiProblem& normalized_problem, RiccatiResult& r);

namespace riccati_detail {

inline bool is_continuous(const RiccatiProblem& p) { return p.domain == TimeDomain::kContinuous; }

/// Res(X) of a normalized() problem evaluated in double-double (core/dd_matrix: error-free products),
/// rounded to double: the certified residual. Its error is about 2^-66 of the terms it cancels, where a
/// double evaluation's is 2^-53 and would be as large as the residual of a correctly rounded X.
Mat residual_matrix(const RiccatiProblem& p, const Mat& X);

// certification.cpp
/// K(X) of the (normalized) problem.
Mat gain(const RiccatiProblem& p, const Mat& X);
/// Eigenvalues by LAPACK dgeev (NaN when it fails).
std::vector<std::complex<double>> eigenvalues(const Mat& M);
/// Asymptotically stable: Re(lambda) < 0 (continuous), |lambda| < 1 (discrete).
bool stable(const RiccatiProblem& p, const std::vector<std::complex<double>>& ev);
/// Stable beyond rounding (for gains that start an iteration).
bool clearly_stable(const RiccatiProblem& p, const Mat& M);
/// min |Re lambda| (continuous) or |1 - |lambda|| (discrete).
double boundary_distance(const RiccatiProblem& p, const std::vector<std::complex<double>>& ev);

// direct_solvers.cpp
/// A continuous closed loop Ac = V T V^-1 with T quasi-triangular (a real Schur form): what a Newton
/// correction needs, Ac^T dX + dX Ac + Rm = 0, in one triangular Sylvester solve (LAPACK dtrsyl).
/// Also Bartels–Stewart's Lyapunov solver (solve_lyapunov: closed_loop_basis(A).correction(C)).
struct ClosedLoopBasis {
  Mat T;                        ///< n x n, quasi-triangular (empty: no basis)
  Mat V;                        ///< the similarity
  bool orthogonal{false};       ///< V from a real Schur form of Ac: V^-1 = V^T, no factors needed
  Eigen::PartialPivLU<Mat> Vt;  ///< LU factors of V^T (when not orthogonal)
  bool empty() const { return T.size() == 0; }
  /// dX of Ac^T dX + dX Ac + Rm = 0: Y = V^T dX V solves T^T Y + Y T + V^T Rm V = 0, dX = V^-T Y V^-1
  /// (symmetrised). nullopt when there is no basis or dtrsyl fails.
  std::optional<Mat> correction(const Mat& Rm) const;
};
/// The real Schur form of Ac (LAPACK dgees, V orthogonal); empty when it fails.
ClosedLoopBasis closed_loop_basis(const Mat& Ac);

/// A direct method's unrefined solution. For the continuous Schur method also the closed loop in Schur
/// form: the stable invariant subspace [U1; U2] of the Hamiltonian with H [U1; U2] = [U1; U2] T gives
/// X = U2 U1^-1 and A - B K(X) = U1 T U1^-1, so a Newton correction needs no new Schur decomposition.
struct DirectSolution {
  RiccatiResult r;        ///< method and condition; status and message when there is no X
  Mat X;                  ///< empty when the method failed
  ClosedLoopBasis basis;  ///< T, V = U1 and the LU of U1^T (T empty: not available)
};
DirectSolution schur_method(const RiccatiProblem& p);
DirectSolution qz_method(const RiccatiProblem& p);
RiccatiResult refine_and_certify(const RiccatiProblem& p, DirectSolution d, int steps, double tol);

// stabilizing_gain.cpp
double spectral_radius(const Mat& M);

// diagnostics.cpp
/// R's definiteness (status kRNotPositiveDefinite when it fails).
std::vector<std::string> diagnose(const RiccatiProblem& p, RiccatiStatus& status, std::string& message);
/// The PBH test of every non-decaying mode of A (one SVD per mode: only to explain a failure).
std::vector<std::string> stabilizability(const RiccatiProblem& p, RiccatiStatus& status, std::string& message);
/// The reason a stabilising solution is not guaranteed to exist, or nullopt when it is.
std::optional<std::string> existence_not_guaranteed(const RiccatiProblem& p);

}  // namespace riccati_detail

}  // namespace flexarm
