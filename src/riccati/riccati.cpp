#include "flexarm/riccati/riccati.hpp"

#include <chrono>
#include <cmath>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <fmt/format.h>

#include "solvers/lapack.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/riccati/ipopt_lqr.hpp"
#include "riccati/riccati_internal.hpp"

namespace flexarm {
namespace {

using LMat = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;

bool is_continuous(const RiccatiProblem& p) { return p.domain == TimeDomain::kContinuous; }

/// Res(X) evaluated in the scalar type S (p must be normalized): long double for the certified residual,
/// double for the corrections of large problems.
template <typename S>
Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic> residual_in(const RiccatiProblem& p, const Mat& Xd);
LMat residual_matrix(const RiccatiProblem& p, const Mat& Xd) { return residual_in<long double>(p, Xd); }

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

/// The closed loop's Lyapunov (continuous) or Stein (discrete) equation.
std::optional<Mat> closed_loop_equation(const RiccatiProblem& p, const Mat& Ac, const Mat& C) {
  return is_continuous(p) ? solve_lyapunov(Ac, C) : solve_stein_doubling(Ac, C);
}

double boundary_distance(const RiccatiProblem& p, const std::vector<std::complex<double>>& ev) {
  double d = INFINITY;
  for (const auto& l : ev) d = std::min(d, is_continuous(p) ? std::abs(l.real()) : std::abs(1.0 - std::abs(l)));
  return d;
}

/// Uncertainty of the closed loop's distance from the boundary for a computed X: how far that distance
/// moves when X takes one more Newton correction dX = L^-1(Res(X)) (L the closed-loop Lyapunov / Stein
/// operator, Res in long double) — the first-order effect of X's own forward error, measured on the
/// spectrum itself rather than bounded by norms — times 10, and at least eps ||A - B K||. Where the
/// distance does not exceed it, stability is not certain at working precision: CAREX 2.5 with eps = 0
/// (closed loop exactly +-i, computed 3.5e-9 off, Newton converging linearly) and CAREX 2.8 (a
/// stabilising solution 5e-13 off) fall here; CAREX 2.5 with eps = 1e-7 does not. Only evaluated when
/// the distance is below 1e3 sqrt(eps) max(1, ||Ac||) (one extra Lyapunov / Stein solve and spectrum;
/// that correction also gives r.forward_error).
double closed_loop_uncertainty(const RiccatiProblem& p, RiccatiResult& r) {
  const Mat Ac = p.A - p.B * r.K;
  const double floor = std::numeric_limits<double>::epsilon() * Ac.norm();
  // Prefilter: rounding moves a defective boundary eigenvalue by O(sqrt(eps) ||Ac||); 1e3 times that
  // leaves a wide margin and skips stiff problems whose slow closed-loop modes are far from it in
  // relative terms (CAREX 4.2 heat flow: ||Ac|| ~ 1e4).
  if (!(r.boundary_distance < 1e3 * std::sqrt(std::numeric_limits<double>::epsilon()) * std::max(1.0, Ac.norm())))
    return floor;
  const Mat Rm = residual_matrix(p, r.X).cast<double>();
  const auto dX = closed_loop_equation(p, Ac, Rm);
  if (!dX || !dX->allFinite()) return INFINITY;
  r.forward_error = dX->norm() / std::max(r.X.norm(), 1e-300);  // the same correction estimates it
  const Mat K1 = gain(p, r.X + *dX);
  const double moved = std::abs(boundary_distance(p, eigenvalues(p.A - p.B * K1)) - r.boundary_distance);
  return std::max(10.0 * moved, floor);
}

/// Fills X, K, eigenvalues, residual, stability and status of a candidate solution.
void certify(const RiccatiProblem& p, Mat X, RiccatiResult& r, double tol) {
  const double nx = std::max(X.norm(), 1e-300);
  r.symmetry_error = (X - X.transpose()).norm() / nx;
  r.X = 0.5 * (X + X.transpose());
  r.K = gain(p, r.X);
  r.closed_loop_eigenvalues = eigenvalues(p.A - p.B * r.K);
  r.stabilizing = stable(p, r.closed_loop_eigenvalues);
  r.boundary_distance = boundary_distance(p, r.closed_loop_eigenvalues);
  r.forward_error = NAN;
  r.residual_rel = riccati_residual(p, r.X);
  r.near_boundary = r.stabilizing && r.boundary_distance <= closed_loop_uncertainty(p, r);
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

/// A direct method's unrefined solution. For the continuous Schur method also the closed loop in Schur
/// form: the stable invariant subspace [U1; U2] of the Hamiltonian with H [U1; U2] = [U1; U2] T gives
/// X = U2 U1^-1 and A - B K(X) = U1 T U1^-1, so a Newton correction needs no new Schur decomposition.
struct DirectSolution {
  RiccatiResult r;  ///< method and condition; status and message when there is no X
  Mat X;            ///< empty when the method failed
  Mat T;            ///< stable n x n block of the ordered Schur form (empty: not available)
  Mat U1;                        ///< top block of the basis
  Eigen::PartialPivLU<Mat> U1t;  ///< LU factors of U1^T
};

/// X = V2 V1^-1 from the basis [V1; V2] of the stable subspace; cond(V1) by LAPACK-style 1-norm
/// estimation (Eigen's rcond).
void basis_solution(const Mat& V, int n, DirectSolution& d) {
  d.U1 = V.topRows(n);
  d.U1t.compute(d.U1.transpose());  // X = V2 V1^-1  <=>  V1^T X^T = V2^T
  const double rc = d.U1t.rcond();
  d.r.condition = rc > 0 ? 1.0 / rc : std::numeric_limits<double>::infinity();
  d.X = d.U1t.solve(V.middleRows(n, n).transpose()).transpose();
}

/// Did the ordered decomposition succeed and select exactly n eigenvalues (an n-dimensional stable
/// invariant / deflating subspace)? If not, says why in r.
bool subspace_found(const RiccatiProblem& p, int info, const char* routine, int selected, int n, RiccatiResult& r) {
  if (info != 0) {
    r.status = RiccatiStatus::kNumericalFailure;
    r.message = fmt::format("LAPACK {} INFO = {}", routine, info);
    return false;
  }
  if (selected != n) {
    r.status = RiccatiStatus::kBoundaryEigenvalues;
    r.message = fmt::format("{} of the {} eigenvalues are {}, not {}: eigenvalues on or too near the {}", selected,
                            2 * n, is_continuous(p) ? "in the open left half plane" : "inside the unit circle", n,
                            is_continuous(p) ? "imaginary axis" : "unit circle");
    return false;
  }
  return true;
}

DirectSolution schur_method(const RiccatiProblem& p) {
  DirectSolution d;
  RiccatiResult& r = d.r;
  r.method = "schur";
  const int n = static_cast<int>(p.A.rows());
  const Eigen::LDLT<Mat> Rf(p.R);
  if (Rf.info() != Eigen::Success || !(Rf.vectorD().minCoeff() > 0)) {
    r.status = RiccatiStatus::kInvalidInput;
    r.message = "R is singular: the Schur method needs R^-1 (use qz)";
    return d;
  }
  const Mat At = p.A - p.B * Rf.solve(p.S.transpose());
  const Mat Qt = p.Q - p.S * Rf.solve(p.S.transpose());
  const Mat G = p.B * Rf.solve(p.B.transpose());
  Mat H(2 * n, 2 * n);
  solvers::Select sel;
  if (is_continuous(p)) {
    H << At, -G, -Qt, -At.transpose();
    sel = solvers::Select::kOpenLeftHalfPlane;
  } else {
    Eigen::FullPivLU<Mat> lu(At);
    if (!lu.isInvertible()) {
      r.status = RiccatiStatus::kInvalidInput;
      r.message = "A - B R^-1 S^T is singular: the symplectic-matrix Schur method does not apply (use qz)";
      return d;
    }
    const Mat AinvT = lu.inverse().transpose();
    H << At + G * AinvT * Qt, -G * AinvT, -AinvT * Qt, AinvT;
    sel = solvers::Select::kOpenUnitDisk;
  }
  Mat U;
  Vec wr, wi;
  int selected = 0;
  const int info = solvers::real_schur(H, U, wr, wi, sel, selected);
  if (!subspace_found(p, info, "dgees", selected, n, r)) return d;
  basis_solution(U.leftCols(n), n, d);
  if (is_continuous(p)) d.T = H.topLeftCorner(n, n);
  return d;
}

DirectSolution qz_method(const RiccatiProblem& p) {
  DirectSolution d;
  RiccatiResult& r = d.r;
  r.method = "qz";
  const int n = static_cast<int>(p.A.rows()), m = static_cast<int>(p.B.cols());
  const int N = 2 * n + m;
  Mat L = Mat::Zero(N, N), M = Mat::Zero(N, N);
  L.block(0, 0, n, n) = p.A;
  L.block(0, 2 * n, n, m) = p.B;
  L.block(n, 0, n, n) = -p.Q;
  L.block(n, 2 * n, n, m) = -p.S;
  L.block(2 * n, 0, m, n) = p.S.transpose();
  L.block(2 * n, 2 * n, m, m) = p.R;
  M.block(0, 0, n, n).setIdentity();
  if (is_continuous(p)) {
    L.block(n, n, n, n) = -p.A.transpose();
    L.block(2 * n, n, m, n) = p.B.transpose();
    M.block(n, n, n, n).setIdentity();
  } else {
    L.block(n, n, n, n).setIdentity();
    M.block(n, n, n, n) = p.A.transpose();
    M.block(2 * n, n, m, n) = -p.B.transpose();
  }
  // Compress the input columns: an orthogonal Q_f with Q_f^T [B; -S; R] = [R_f; 0].
  Eigen::HouseholderQR<Mat> qr(L.rightCols(m));
  const Mat Qf = qr.householderQ() * Mat::Identity(N, N);
  const Mat Q2 = Qf.rightCols(2 * n);
  Mat Lh = Q2.transpose() * L.leftCols(2 * n), Mh = Q2.transpose() * M.leftCols(2 * n);
  Mat QQ, Z;
  Vec ar, ai, be;
  int selected = 0;
  const int info = solvers::generalized_schur(Lh, Mh, QQ, Z, ar, ai, be,
                                              is_continuous(p) ? solvers::Select::kOpenLeftHalfPlane
                                                               : solvers::Select::kOpenUnitDisk,
                                              selected);
  if (!subspace_found(p, info, "dgges", selected, n, r)) return d;
  basis_solution(Z.leftCols(n), n, d);
  return d;
}

/// Solves Ac^T dX + dX Ac + Rm = 0 with Ac = U1 T U1^-1 known in Schur form: Y = U1^T dX U1 solves
/// T^T Y + Y T + U1^T Rm U1 = 0 (LAPACK dtrsyl), dX = U1^-T Y U1^-1.
std::optional<Mat> lyapunov_in_schur_basis(const DirectSolution& d, const Mat& Rm) {
  Mat Y = -(d.U1.transpose() * Rm * d.U1);
  double scale = 1.0;
  if (solvers::triangular_sylvester(true, false, 1, d.T, d.T, Y, scale) < 0 || !(scale > 0)) return std::nullopt;
  const Mat Z = d.U1t.solve(Y / scale);
  const Mat dX = d.U1t.solve(Z.transpose()).transpose();
  return Mat(0.5 * (dX + dX.transpose()));
}

/// Newton refinement in correction form, then one certification: Res(X), then the closed-loop
/// Lyapunov / Stein equation for the correction dX (X + dX is Kleinman's / Hewer's next iterate,
/// computed so that the rounding errors scale with the small correction, not with X). The closed loop
/// of the Hamiltonian's Schur form is tried first (no new decomposition; a quasi-Newton step, since it
/// is the closed loop of the unrefined X), the exact Newton step when that does not reduce the
/// residual. Corrections are accepted while the residual decreases; the refined X is kept only if it
/// certifies as stabilising.
RiccatiResult refine_and_certify(const RiccatiProblem& p, DirectSolution d, int steps, double tol) {
  if (d.X.size() == 0) return std::move(d.r);
  // The residual that drives (and judges) the corrections is evaluated in long double up to n = 60 and
  // in double above, where the long-double products (Eigen does not block them) would cost more than the
  // whole solve; the certified long-double residual, the closed-loop spectrum and the status are
  // computed once, for the final iterate.
  const bool extended = p.A.rows() <= 60;
  auto residual = [&](const Mat& X) {
    return extended ? Mat(residual_matrix(p, X).cast<double>()) : residual_in<double>(p, X);
  };
  const Mat X0 = 0.5 * (d.X + d.X.transpose());
  Mat X = X0;
  double res = residual(X).norm() / std::max(X.norm(), 1e-300);
  int accepted = 0;
  for (int k = 0; k < steps && X.allFinite(); ++k) {
    const Mat Rm = residual(X);
    auto corrected = [&](const std::optional<Mat>& dX, Mat& Xn, double& rn) {
      if (!dX) return false;
      Xn = X + *dX;
      rn = residual(Xn).norm() / std::max(Xn.norm(), 1e-300);
      return Xn.allFinite() && rn < res;
    };
    Mat Xn;
    double rn = INFINITY;
    bool ok = is_continuous(p) && d.T.size() && corrected(lyapunov_in_schur_basis(d, Rm), Xn, rn);
    if (!ok) {
      const Mat Ac = p.A - p.B * gain(p, X);
      ok = corrected(closed_loop_equation(p, Ac, Rm), Xn, rn);
    }
    if (!ok) break;
    X = Xn;
    res = rn;
    ++accepted;
    if (rn <= 4 * std::numeric_limits<double>::epsilon()) break;
  }
  RiccatiResult r = d.r;
  certify(p, X, r, tol);
  if (accepted > 0 && !r.stabilizing) {
    r = d.r;
    certify(p, X0, r, tol);
  } else if (accepted > 0) {
    r.iterations += accepted;
    r.method += "+newton";
  }
  if (r.stabilizing && std::isnan(r.forward_error)) {
    const Mat Rm = residual(r.X);
    const auto dX = is_continuous(p) && d.T.size() ? lyapunov_in_schur_basis(d, Rm) : std::optional<Mat>();
    if (dX) {
      r.forward_error = dX->norm() / std::max(r.X.norm(), 1e-300);
    } else {
      estimate_forward_error(p, r);
    }
  }
  return r;
}

double spectral_radius(const Mat& M) {
  double r = 0.0;
  for (const auto& l : eigenvalues(M)) r = std::max(r, std::abs(l));
  return r;
}

/// Discrete time, A not Schur stable: a stabilising gain by discount continuation (policy iteration on
/// discounted problems). For gamma < 1/rho(A)^2, K = 0 stabilises sqrt(gamma) A; Hewer's iteration on
/// the gamma-discounted DARE with Q = I, R = I (a stabilising solution exists whenever (A, B) is
/// stabilisable) gives K_gamma with rho(A - B K_gamma) < 1/sqrt(gamma); then gamma grows to
/// (0.99 / rho(A - B K_gamma))^2 and again, until K_gamma stabilises A itself (gamma = 1 at the latest).
/// Independent of the Schur / QZ solvers: only Stein equations.
std::optional<Mat> discount_continuation_gain(const RiccatiProblem& p, std::string& why) {
  const int n = static_cast<int>(p.A.rows()), m = static_cast<int>(p.B.cols());
  RiccatiProblem d;
  d.domain = TimeDomain::kDiscrete;
  d.A = p.A;
  d.B = p.B;
  d.Q = Mat::Identity(n, n);
  d.R = Mat::Identity(m, m);
  Mat K = Mat::Zero(m, n);
  double gamma = std::pow(0.99 / spectral_radius(p.A), 2);
  for (int stage = 0; stage < 200; ++stage) {
    d.discount = std::min(gamma, 1.0);
    const auto it = newton_iterates(d, K, 50);
    if (it.empty()) break;
    K = it.back().K;
    const double rho = spectral_radius(p.A - p.B * K);
    if (rho < 1.0) return K;
    if (gamma >= 1.0) break;
    const double next = std::pow(0.99 / rho, 2);
    if (!(next > gamma * (1.0 + 1e-12))) break;  // no progress: the unstable modes are not reachable
    gamma = next;
  }
  why = "no stabilising K0 found by discount continuation: (A, B) may not be stabilisable (give initial_gain_K0)";
  return std::nullopt;
}

/// A stabilising gain without solving the ARE: 0 for a stable A; Bass's method in continuous time;
/// discount continuation in discrete time.
std::optional<Mat> bass_gain(const RiccatiProblem& p, std::string& why) {
  const int n = static_cast<int>(p.A.rows()), m = static_cast<int>(p.B.cols());
  if (clearly_stable(p, p.A)) return Mat(Mat::Zero(m, n));
  if (!is_continuous(p)) return discount_continuation_gain(p, why);
  // -(A + beta I) Z - Z (A + beta I)^T + 2 B B^T = 0  =>  K = B^T Z^-1 (Bass), with Z > 0 when
  // -(A + beta I) is Hurwitz, i.e. beta > -Re(lambda) for every eigenvalue; then A - B K has all its
  // eigenvalues left of -beta (CAREX 4.3: eigenvalues 0 and -1, so beta > 1).
  double beta = 1.0;
  for (const auto& l : eigenvalues(p.A)) beta = std::max(beta, 1.0 - l.real());
  const Mat Ab = -(p.A + beta * Mat::Identity(n, n)).transpose();
  const auto Z = solve_lyapunov(Ab, 2.0 * p.B * p.B.transpose());
  if (!Z) {
    why = "Bass's Lyapunov equation is singular";
    return std::nullopt;
  }
  return Mat(p.B.transpose() * Z->ldlt().solve(Mat::Identity(n, n)));
}

std::vector<std::string> diagnose(const RiccatiProblem& p, RiccatiStatus& status, std::string& message) {
  std::vector<std::string> d;
  status = RiccatiStatus::kOk;
  Eigen::SelfAdjointEigenSolver<Mat> er(0.5 * (p.R + p.R.transpose()));
  const double rmin = er.eigenvalues().minCoeff(), rmax = er.eigenvalues().cwiseAbs().maxCoeff();
  const bool pd = rmin > 1e-14 * std::max(rmax, 1e-300);
  // Continuous time needs R^-1; discrete time only R + B^T X B > 0 (the extended pencil takes a singular R).
  if (!pd && (is_continuous(p) || rmin < -1e-14 * std::max(rmax, 1e-300))) {
    status = RiccatiStatus::kRNotPositiveDefinite;
    message = fmt::format("R is not positive {}definite (smallest eigenvalue {:.3g}, largest {:.3g})",
                          is_continuous(p) ? "" : "semi-", rmin, rmax);
    d.push_back(message);
    return d;
  }
  d.push_back(pd ? fmt::format("R positive definite, condition {:.3g}", rmax / rmin)
                 : std::string("R singular (positive semi-definite): only the extended-pencil (qz) method applies"));
  return d;
}

/// The PBH test of every non-decaying mode of A (costly: one SVD per mode). A stabilising solution
/// proves stabilisability, so this only runs to explain a failure.
std::vector<std::string> stabilizability(const RiccatiProblem& p, RiccatiStatus& status, std::string& message) {
  std::vector<std::string> d;
  status = RiccatiStatus::kOk;
  const int n = static_cast<int>(p.A.rows());
  const double scale = std::max({p.A.norm(), p.B.norm(), 1e-300});
  Eigen::EigenSolver<Mat> ea(p.A, false);
  int unstable = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::complex<double> l = ea.eigenvalues()(i);
    const bool bad = is_continuous(p) ? l.real() >= -1e-10 * (1.0 + std::abs(l)) : std::abs(l) >= 1.0 - 1e-10;
    if (!bad) continue;
    ++unstable;
    Eigen::MatrixXcd PBH(n, n + p.B.cols());
    PBH << p.A.cast<std::complex<double>>() - l * Eigen::MatrixXcd::Identity(n, n), p.B.cast<std::complex<double>>();
    Eigen::JacobiSVD<Eigen::MatrixXcd> svd(PBH);
    const double smin = svd.singularValues()(n - 1);
    if (smin <= 1e-12 * scale) {
      status = RiccatiStatus::kNotStabilizable;
      message = fmt::format("(A, B) is not stabilisable: the mode at lambda = {:.6g}{:+.6g}i is not reachable from B "
                            "(PBH smallest singular value {:.3g})",
                            l.real(), l.imag(), smin);
      d.push_back(message);
      return d;
    }
  }
  d.push_back(fmt::format("(A, B) stabilisable ({} {} eigenvalue(s) of A, all reachable)", unstable,
                          is_continuous(p) ? "non-negative-real-part" : "outside-or-on-the-unit-circle"));
  return d;
}

/// Does theory guarantee that a stabilising solution exists? Yes when R > 0, Q - S R^-1 S^T >= 0, (A, B)
/// is stabilisable and (Q, A) has no unobservable mode on the imaginary axis / unit circle (checked with
/// the margin sqrt(eps) ||A||, the splitting of a defective eigenvalue by rounding; a simple unobservable
/// mode farther in, like DAREX 1.7's at 1.8e-5 from the circle, stays an exact closed-loop eigenvalue).
/// Then a computed closed loop within rounding of the boundary is a genuine stabilising
/// solution with a small margin (CAREX 2.8); otherwise (an indefinite Q, as in the H-infinity CAREX 2.5)
/// nothing certifies that the eigenvalue is not on the boundary. Returns the reason when not guaranteed.
std::optional<std::string> existence_not_guaranteed(const RiccatiProblem& p) {
  const int n = static_cast<int>(p.A.rows());
  const Eigen::LDLT<Mat> Rf(p.R);
  if (Rf.info() != Eigen::Success || !(Rf.vectorD().minCoeff() > 0)) return std::string("R is not positive definite");
  const Mat Qt = p.Q - p.S * Rf.solve(p.S.transpose());
  const Eigen::SelfAdjointEigenSolver<Mat> eq(0.5 * (Qt + Qt.transpose()));
  const double qmax = std::max(eq.eigenvalues().cwiseAbs().maxCoeff(), 1e-300);
  if (eq.eigenvalues().minCoeff() < -1e-12 * qmax)
    return fmt::format("Q - S R^-1 S^T is indefinite (smallest eigenvalue {:.3g})", eq.eigenvalues().minCoeff());
  RiccatiStatus st;
  std::string why;
  stabilizability(p, st, why);
  if (st != RiccatiStatus::kOk) return why;
  // PBH observability of the near-boundary modes of A through Q^(1/2).
  const Mat Qh = eq.eigenvectors() * eq.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal() *
                 eq.eigenvectors().transpose();
  const double scale = std::max({p.A.norm(), Qh.norm(), 1e-300});
  // An eigenvalue of A is "on the boundary" when it lies within its own first-order uncertainty
  // 10 kappa eps ||A||_F of it (kappa = ||x|| ||y|| / |y^H x|, right / left eigenvectors).
  Eigen::EigenSolver<Mat> ea(p.A, true);
  const Eigen::MatrixXcd V = ea.eigenvectors();
  const Eigen::PartialPivLU<Eigen::MatrixXcd> luv(V);
  const Eigen::MatrixXcd W = luv.inverse();  // rows: left eigenvectors with W V = I
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::complex<double> l = ea.eigenvalues()(i);
    const double kappa = V.col(i).norm() * W.row(i).norm();
    const double d = is_continuous(p) ? std::abs(l.real()) : std::abs(1.0 - std::abs(l));
    // kappa capped at eps^-1/2: rounding splits a defective eigenvalue by O(sqrt(eps)), and a repeated
    // semisimple one (CAREX 2.9's actuator poles at -20) has an arbitrary eigenvector basis.
    const double eps = std::numeric_limits<double>::epsilon();
    const double uncertainty = 10.0 * std::min(kappa, 1.0 / std::sqrt(eps)) * eps * p.A.norm();
    if (std::isfinite(uncertainty) && d > uncertainty) continue;
    Eigen::MatrixXcd PBH(2 * n, n);
    PBH << p.A.cast<std::complex<double>>() - l * Eigen::MatrixXcd::Identity(n, n), Qh.cast<std::complex<double>>();
    const double smin = Eigen::JacobiSVD<Eigen::MatrixXcd>(PBH).singularValues()(n - 1);
    if (smin <= 1e-8 * scale)
      return fmt::format("the mode of A at {:.6g}{:+.6g}i, on the {} within its uncertainty {:.2g}, is not "
                         "observable through Q",
                         l.real(), l.imag(), is_continuous(p) ? "imaginary axis" : "unit circle", uncertainty);
  }
  return std::nullopt;
}

}  // namespace

const char* to_string(RiccatiMethod m) {
  switch (m) {
    case RiccatiMethod::kAuto: return "auto";
    case RiccatiMethod::kSchur: return "schur";
    case RiccatiMethod::kQz: return "qz";
    case RiccatiMethod::kNewton: return "newton";
    case RiccatiMethod::kIpoptP: return "ipopt-p";
    case RiccatiMethod::kIpoptGain: return "ipopt-gain";
  }
  return "?";
}

std::optional<RiccatiMethod> parse_riccati_method(const std::string& s) {
  for (auto m : {RiccatiMethod::kAuto, RiccatiMethod::kSchur, RiccatiMethod::kQz, RiccatiMethod::kNewton,
                 RiccatiMethod::kIpoptP, RiccatiMethod::kIpoptGain})
    if (s == to_string(m)) return m;
  return std::nullopt;
}

const char* to_string(RiccatiStatus s) {
  switch (s) {
    case RiccatiStatus::kOk: return "ok";
    case RiccatiStatus::kInvalidInput: return "invalid_input";
    case RiccatiStatus::kRNotPositiveDefinite: return "R_not_positive_definite";
    case RiccatiStatus::kNotStabilizable: return "not_stabilizable";
    case RiccatiStatus::kBoundaryEigenvalues: return "boundary_eigenvalues";
    case RiccatiStatus::kNoStabilizingSolution: return "no_stabilizing_solution";
    case RiccatiStatus::kLargeResidual: return "large_residual";
    case RiccatiStatus::kNotConverged: return "not_converged";
    case RiccatiStatus::kNumericalFailure: return "numerical_failure";
    case RiccatiStatus::kIllConditioned: return "ill_conditioned";
  }
  return "?";
}

RiccatiProblem normalized(const RiccatiProblem& in) {
  RiccatiProblem p = in;
  const auto n = p.A.rows(), m = p.B.cols();
  if (p.S.size() == 0) p.S = Mat::Zero(n, m);
  if (is_continuous(p)) {
    p.A -= 0.5 * p.discount_rate * Mat::Identity(n, n);
  } else {
    p.A *= std::sqrt(p.discount);
    p.B *= std::sqrt(p.discount);
  }
  p.discount_rate = 0.0;
  p.discount = 1.0;
  return p;
}

namespace {
template <typename S>
Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic> residual_in(const RiccatiProblem& p, const Mat& Xd) {
  using M = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
  const M A = p.A.cast<S>(), B = p.B.cast<S>(), Q = p.Q.cast<S>(), R = p.R.cast<S>(), Sx = p.S.cast<S>(),
          X = Xd.cast<S>();
  if (is_continuous(p)) {
    const M F = X * B + Sx;
    const M AX = A.transpose() * X;
    // X A = (A^T X)^T for a symmetric X: one n^3 product instead of two.
    return Q + AX + (Xd == Xd.transpose() ? M(AX.transpose()) : M(X * A)) - F * R.ldlt().solve(F.transpose());
  }
  const M F = A.transpose() * X * B + Sx;
  const M W = R + B.transpose() * X * B;
  return A.transpose() * X * A - X - F * W.ldlt().solve(F.transpose()) + Q;
}
}  // namespace

double riccati_residual(const RiccatiProblem& in, const Mat& Xd) {
  const RiccatiProblem p = normalized(in);
  const LMat res = residual_matrix(p, Xd);
  const long double nx = Xd.cast<long double>().norm();
  return static_cast<double>(res.norm() / (nx > 0 ? nx : 1.0L));
}

std::optional<Mat> solve_lyapunov(const Mat& A, const Mat& C) {
  Mat T = A, U;
  Vec wr, wi;
  int sel = 0;
  if (solvers::real_schur(T, U, wr, wi, solvers::Select::kNone, sel) != 0) return std::nullopt;
  Mat Y = -(U.transpose() * C * U);
  double scale = 1.0;
  // T^T Y + Y T = scale * (-U^T C U)
  const int info = solvers::triangular_sylvester(true, false, 1, T, T, Y, scale);
  if (info < 0 || !(scale > 0)) return std::nullopt;
  Mat X = U * (Y / scale) * U.transpose();
  return Mat(0.5 * (X + X.transpose()));
}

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

std::vector<NewtonIterate> newton_iterates(const RiccatiProblem& in, const Mat& K0, int iterations) {
  const RiccatiProblem p = normalized(in);
  std::vector<NewtonIterate> out;
  Mat K = K0;
  for (int k = 0; k < iterations; ++k) {
    const Mat Ac = p.A - p.B * K;
    const Mat SK = p.S * K;
    const Mat C = p.Q - SK - SK.transpose() + K.transpose() * p.R * K;
    const auto X = closed_loop_equation(p, Ac, C);
    if (!X) break;
    const Mat Kn = gain(p, *X);
    out.push_back({*X, Kn});
    const bool same = (Kn - K).norm() <= 4 * std::numeric_limits<double>::epsilon() * Kn.norm();
    K = Kn;
    if (same) break;
  }
  return out;
}

RiccatiResult solve_riccati(const RiccatiProblem& in, const RiccatiOptions& opt) {
  const auto start = std::chrono::steady_clock::now();
  RiccatiResult best;
  auto finish = [&](RiccatiResult r) {
    r.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return r;
  };
  const auto n = in.A.rows(), m = in.B.cols();
  auto shape = [&](const Mat& M, Eigen::Index r, Eigen::Index c, const char* name) {
    if (M.rows() != r || M.cols() != c)
      return fmt::format("{} is {}x{}, expected {}x{}", name, M.rows(), M.cols(), r, c);
    if (!M.allFinite()) return fmt::format("{} has non-finite entries", name);
    return std::string();
  };
  for (const auto& why : {shape(in.A, n, n, "A"), shape(in.B, n, m, "B"), shape(in.Q, n, n, "Q"),
                          shape(in.R, m, m, "R"), in.S.size() ? shape(in.S, n, m, "S") : std::string()}) {
    if (!why.empty() || n == 0 || m == 0) {
      best.status = RiccatiStatus::kInvalidInput;
      best.message = why.empty() ? "empty problem" : why;
      return finish(best);
    }
  }
  if (!(in.discount > 0 && in.discount <= 1) || !(in.discount_rate >= 0)) {
    best.status = RiccatiStatus::kInvalidInput;
    best.message = "discount must be in (0, 1] and discount_rate >= 0";
    return finish(best);
  }
  const RiccatiProblem p = normalized(in);
  RiccatiStatus st;
  std::string why;
  auto diag = diagnose(p, st, why);
  if (st != RiccatiStatus::kOk) {
    best.status = st;
    best.message = why;
    best.diagnostics = diag;
    return finish(best);
  }
  auto explain_failure = [&](RiccatiResult& r) {
    RiccatiStatus s2;
    std::string w2;
    const auto d2 = stabilizability(p, s2, w2);
    r.diagnostics.insert(r.diagnostics.end(), d2.begin(), d2.end());
    if (s2 != RiccatiStatus::kOk) {
      r.status = s2;
      r.message = w2;
    } else if (const auto why_not = existence_not_guaranteed(p)) {
      // Stabilisable, yet no stabilising solution found: say which sufficient condition fails
      // (an indefinite Q, or a mode on the boundary that Q does not see).
      r.diagnostics.push_back("the sufficient conditions for a stabilising solution fail: " + *why_not);
    }
  };
  const int refine_steps = opt.refine ? std::min(opt.max_newton, 6) : 0;
  std::vector<RiccatiResult> candidates;
  // Cost scaling (SB02MD's SCAL = 'G' idea, exact for both equations): Q, R, S divided by
  // s = sqrt(||Q|| ||R||) / ||B|| balance the Hamiltonian's Q and G blocks; X = s X_s, K unchanged.
  RiccatiProblem ps = p;
  double cost_scale = 1.0;
  if (opt.scale) {
    const double nq = p.Q.norm(), nr = p.R.norm(), nb = p.B.norm();
    if (nq > 0 && nr > 0 && nb > 0) cost_scale = std::sqrt(nq * nr) / nb;
    ps.Q /= cost_scale;
    ps.R /= cost_scale;
    ps.S /= cost_scale;
  }
  auto scaled = [&](DirectSolution d) {
    if (d.X.size()) d.X *= cost_scale;
    return d;
  };
  auto run_direct = [&](DirectSolution d) {
    candidates.push_back(refine_and_certify(p, std::move(d), refine_steps, opt.residual_tol));
  };
  switch (opt.method) {
    case RiccatiMethod::kSchur: run_direct(scaled(schur_method(ps))); break;
    case RiccatiMethod::kQz: run_direct(scaled(qz_method(ps))); break;
    case RiccatiMethod::kNewton: {
      RiccatiResult r;
      r.method = "newton";
      std::optional<Mat> K0 = opt.K0.size() ? std::optional<Mat>(opt.K0) : bass_gain(p, why);
      if (!K0) {
        r.status = RiccatiStatus::kInvalidInput;
        r.message = why;
      } else if (!clearly_stable(p, p.A - p.B * *K0)) {
        r.status = RiccatiStatus::kInvalidInput;
        r.message = "K0 does not stabilise A - B K0";
      } else {
        const auto it = newton_iterates(p, *K0, opt.max_newton);
        if (it.empty()) {
          r.status = RiccatiStatus::kNumericalFailure;
          r.message = "the first Lyapunov/Stein equation could not be solved";
        } else {
          certify(p, it.back().X, r, opt.residual_tol);
          estimate_forward_error(p, r);
          r.iterations = static_cast<int>(it.size());
          // Not converged (the gain still moving after max_newton steps) is the diagnosis, whatever the
          // last iterate certifies as (CAREX 2.8: margin 5e-13, Kleinman stalls on near-singular Lyapunov
          // equations).
          if (static_cast<int>(it.size()) == opt.max_newton && it.size() >= 2 &&
              (it.back().K - it[it.size() - 2].K).norm() > 1e-10 * it.back().K.norm()) {
            r.status = RiccatiStatus::kNotConverged;
            r.message = fmt::format("Newton did not converge in {} iterations (last iterate: residual {:.3g}, {})",
                                    opt.max_newton, r.residual_rel, r.stabilizing ? "stabilising" : "not stabilising");
          }
        }
      }
      candidates.push_back(r);
      break;
    }
    case RiccatiMethod::kIpoptP: candidates.push_back(solve_lqr_ipopt(p, opt, IpoptForm::kP)); break;
    case RiccatiMethod::kIpoptGain: candidates.push_back(solve_lqr_ipopt(p, opt, IpoptForm::kGain)); break;
    case RiccatiMethod::kAuto:
      // Measured on CAREX/DAREX: the refined Schur solution meets the accuracy goal wherever it applies
      // and is the faster one; QZ runs when Schur does not apply (singular R, singular A in discrete
      // time) or its result is not certified.
      run_direct(scaled(schur_method(ps)));
      if (!candidates.back().ok()) run_direct(scaled(qz_method(ps)));
      break;
  }
  // Keep the best certified candidate: ok first, then stabilising, then the smallest residual.
  auto rank = [](const RiccatiResult& r) { return r.ok() ? 0 : r.stabilizing ? 1 : 2; };
  best = candidates.front();
  for (const auto& c : candidates)
    if (rank(c) < rank(best) || (rank(c) == rank(best) && c.residual_rel < best.residual_rel)) best = c;
  if (opt.method == RiccatiMethod::kAuto) {
    std::string tried;
    for (const auto& c : candidates)
      tried += fmt::format("{}{}: {} (residual {:.2g})", tried.empty() ? "" : "; ", c.method, to_string(c.status),
                           c.residual_rel);
    diag.push_back("auto tried " + tried);
  }
  if (best.ok() || best.stabilizing) {
    diag.push_back("(A, B) stabilisable: a stabilising solution exists");
  }
  if (best.ok() && best.near_boundary) {
    if (const auto why_not = existence_not_guaranteed(p)) {
      best.status = RiccatiStatus::kBoundaryEigenvalues;
      best.message = fmt::format(
          "stabilising solution not certified: the closed loop has an eigenvalue {:.2g} from the {}, within the "
          "first-order uncertainty of the computed X, and nothing guarantees that a stabilising solution exists ({}); the computed X may be the "
          "marginally stabilising one",
          best.boundary_distance, is_continuous(p) ? "imaginary axis" : "unit circle", *why_not);
    } else {
      diag.push_back("a stabilising solution exists (R > 0, Q - S R^-1 S^T >= 0, (A, B) stabilisable, no "
                     "unobservable mode on the boundary): the small stability margin is genuine");
    }
  }
  if (best.near_boundary)
    diag.push_back(fmt::format("warning: a closed-loop eigenvalue lies {:.2g} from the {}: stability not certain at "
                               "working precision",
                               best.boundary_distance, is_continuous(p) ? "imaginary axis" : "unit circle"));
  diag.insert(diag.end(), best.diagnostics.begin(), best.diagnostics.end());  // the method's own
  best.diagnostics = diag;
  if (!best.ok() && !best.stabilizing) explain_failure(best);
  return finish(best);
}

std::optional<Mat> stabilizing_gain(const RiccatiProblem& p, std::string& why) { return bass_gain(p, why); }

void certify_solution(const RiccatiProblem& p, const Mat& X, RiccatiResult& r, double tol) { certify(p, X, r, tol); }

void estimate_forward_error(const RiccatiProblem& p, RiccatiResult& r) {
  if (!r.stabilizing || std::isfinite(r.forward_error)) return;  // certify's near-boundary test may have it
  const auto dX = closed_loop_equation(p, p.A - p.B * r.K, residual_matrix(p, r.X).cast<double>());
  if (dX) r.forward_error = dX->norm() / std::max(r.X.norm(), 1e-300);
}

std::optional<Mat> solve_closed_loop_equation(const RiccatiProblem& p, const Mat& Ac, const Mat& C) {
  return closed_loop_equation(p, Ac, C);
}

}  // namespace flexarm
