#pragma once
/// @file Algebraic Riccati equations and the LQR.
///
///   CARE: 0 = Q + A^T X + X A - (X B + S) R^-1 (B^T X + S^T),             K = R^-1 (B^T X + S^T)
///   DARE: 0 = A^T X A - X - (A^T X B + S)(R + B^T X B)^-1 (B^T X A + S^T) + Q,  K = (R + B^T X B)^-1 (B^T X A + S^T)
/// u = -K x. Discounting: a continuous rate alpha (A -> A - alpha/2 I) or a discrete factor gamma
/// (A -> sqrt(gamma) A, B -> sqrt(gamma) B); the solution reported is that of the transformed problem.
/// Methods: the ordered Schur form of the Hamiltonian / symplectic matrix (Laub), the ordered
/// generalized Schur form of the extended (2n + m) pencil compressed to 2n (Van Dooren), and Newton's
/// method (Kleinman / Hewer) from a stabilising gain; the direct solutions are refined by Newton steps
/// while the residual (evaluated in double-double) decreases. No result that is not stabilising or whose
/// residual is large is reported as "ok".
#include <complex>
#include <optional>
#include <string>
#include <vector>

#include "flexarm/core/types.hpp"
#include "flexarm/riccati/matrix_equations.hpp"

namespace flexarm {

enum class TimeDomain { kContinuous, kDiscrete };

struct RiccatiProblem {
  TimeDomain domain{TimeDomain::kContinuous};
  Mat A, B, Q, R;
  Mat S;                      ///< cross term n x m; empty means zero
  double discount_rate{0.0};  ///< continuous alpha [1/s]
  double discount{1.0};       ///< discrete per-step factor gamma in (0, 1]
};

enum class RiccatiMethod { kAuto, kSchur, kQz, kNewton, kIpoptP, kIpoptGain };
const char* to_string(RiccatiMethod m);
/// Parses schur | qz | newton | ipopt-p | ipopt-gain | auto; nullopt otherwise.
std::optional<RiccatiMethod> parse_riccati_method(const std::string& s);

struct RiccatiOptions {
  RiccatiMethod method{RiccatiMethod::kAuto};
  bool refine{true};           ///< Newton refinement of the direct solutions
  bool scale{true};            ///< cost scaling of Q, R, S before the direct methods (see docs/RICCATI.md)
  int max_newton{60};          ///< Newton iterations (method newton) / refinement steps (at most 6 used)
  Mat K0;                      ///< stabilising initial gain for newton / ipopt (empty: computed)
  double residual_tol{1e-8};   ///< relative residual above which the result is not "ok"
  double ipopt_max_cpu_s{30.0};  ///< CPU time of one Ipopt run (ipopt-p, ipopt-gain): then not_converged
};

enum class RiccatiStatus {
  kOk,
  kInvalidInput,
  kRNotPositiveDefinite,
  kNotStabilizable,
  kBoundaryEigenvalues,  ///< Hamiltonian / pencil eigenvalues on the imaginary axis / unit circle
  kNoStabilizingSolution,
  kLargeResidual,
  kNotConverged,
  kNumericalFailure,
  kIllConditioned,  ///< residual small, but the estimated forward error too large to certify X (ipopt-p)
};
const char* to_string(RiccatiStatus s);

struct RiccatiResult {
  RiccatiStatus status{RiccatiStatus::kNumericalFailure};
  std::string message;
  RiccatiMethod method{RiccatiMethod::kAuto};  ///< the method that produced X (never kAuto once solved)
  bool newton_refined{false};                  ///< a direct solution improved by Newton corrections
  Mat X, K;
  std::vector<std::complex<double>> closed_loop_eigenvalues;  ///< of A - B K (transformed problem)
  double residual_rel{NAN};   ///< ||Res(X)||_F / ||X||_F, in double-double (core/dd_matrix); NaN: no X
  double symmetry_error{NAN};  ///< ||X - X^T||_F / ||X||_F before symmetrisation; NaN: no X
  bool stabilizing{false};
  double boundary_distance{NAN};  ///< min |Re lambda| (continuous) or |1 - |lambda|| (discrete) of the closed loop
  /// The closed loop's distance from the imaginary axis / unit circle does not exceed the first-order
  /// uncertainty of its spectrum (forward error of X through the closed-loop Lyapunov operator): its
  /// stability is not certain at working precision. Then "ok" needs the existence of a stabilising
  /// solution guaranteed by theory (R > 0, Q - S R^-1 S^T >= 0, stabilisable, no unobservable mode on the
  /// boundary): CAREX 2.8 passes, CAREX 2.5 with eps = 0 (indefinite Q, no stabilising solution) is
  /// refused with status boundary_eigenvalues.
  bool near_boundary{false};
  double condition{NAN};      ///< cond(U11) of the invariant-subspace basis (direct methods; NaN for the others)
  /// Estimated relative forward error ||L^-1(Res(X))||_F / ||X||_F: the size of one more Newton
  /// correction (L the closed-loop Lyapunov / Stein operator, Res in double-double); NaN if not computed.
  double forward_error{NAN};
  int iterations{0};          ///< Newton / Ipopt iterations
  double time_s{0.0};
  std::vector<std::string> diagnostics;  ///< the up-front checks, in words
  bool ok() const { return status == RiccatiStatus::kOk; }
};

/// Why `problem` cannot be solved as given, or empty: shapes, non-finite entries, entries beyond 1e100
/// (the pencils would overflow), Q or R not symmetric (to 1e-10 relative), a discount out of range.
/// solve_riccati returns status invalid_input with this message; readers refuse the file with it.
std::string invalid_riccati_problem(const RiccatiProblem& problem);

/// Solves the problem with the chosen method (auto: refined Schur, refined QZ as the fallback;
/// ipopt-p: riccati/ipopt_lqr.hpp after the same up-front checks).
RiccatiResult solve_riccati(const RiccatiProblem& problem, const RiccatiOptions& options = {});

/// "schur", "qz+newton", "ipopt-p", ...: the method and whether Newton refined it (for the outputs).
std::string method_label(const RiccatiResult& result);

/// Relative residual ||Res(X)||_F / ||X||_F of the (discount-transformed) equation, in double-double.
double riccati_residual(const RiccatiProblem& problem, const Mat& X);

/// One Newton (Kleinman / Hewer) step from gain K: the X of the closed loop, then the improved gain.
struct NewtonIterate {
  Mat X, K;
};
/// Newton iterates from K0 (must be stabilising); stops after `iterations` or when K stops changing.
std::vector<NewtonIterate> newton_iterates(const RiccatiProblem& problem, const Mat& K0, int iterations);

/// The problem after the discount transformation and with a zero S filled in.
RiccatiProblem normalized(const RiccatiProblem& problem);

/// For a normalized() problem: a stabilising gain that does not solve the ARE (0 for a stable A;
/// Bass's method in continuous time; discount continuation — Hewer's iteration on discounted DAREs with
/// growing discount — in discrete time); nullopt with the reason otherwise.
std::optional<Mat> stabilizing_gain(const RiccatiProblem& normalized_problem, std::string& why);

}  // namespace flexarm
