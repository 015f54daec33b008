// The direct methods: the ordered real Schur form of the Hamiltonian / symplectic matrix and the QZ of the
// extended pencil (LAPACK), then Newton refinement in correction form and one certification.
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

namespace {

/// X = V2 V1^-1 from the basis [V1; V2] of the stable subspace; cond(V1) by LAPACK-style 1-norm
/// estimation (Eigen's rcond).
void basis_solution(const Mat& V, int n, DirectSolution& d) {
  d.basis.V = V.topRows(n);
  d.basis.Vt.compute(d.basis.V.transpose());  // X = V2 V1^-1  <=>  V1^T X^T = V2^T
  const double rc = d.basis.Vt.rcond();
  d.r.condition = rc > 0 ? 1.0 / rc : std::numeric_limits<double>::infinity();
  d.X = d.basis.Vt.solve(V.middleRows(n, n).transpose()).transpose();
}

/// Did the ordered decomposition succeed and select exactly n eigenvalues (an n-dimensional stable
/// invariant / deflating subspace)? If not, says why in r.
bool subspace_found(const RiccatiProblem& p, int info, const char* routine, int selected, int n, RiccatiResult& r) {
  if (info != 0) {
    r.status = RiccatiStatus::kNumericalFailure;
    const std::string why = solvers::take_lapack_error();
    r.message = fmt::format("LAPACK {} INFO = {}{}{}", routine, info, why.empty() ? "" : ": ", why);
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

}  // namespace

DirectSolution schur_method(const RiccatiProblem& p) {
  DirectSolution d;
  RiccatiResult& r = d.r;
  r.method = RiccatiMethod::kSchur;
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
  if (is_continuous(p)) d.basis.T = H.topLeftCorner(n, n);
  return d;
}

DirectSolution qz_method(const RiccatiProblem& p) {
  DirectSolution d;
  RiccatiResult& r = d.r;
  r.method = RiccatiMethod::kQz;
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

/// Newton refinement in correction form, then one certification: Res(X), then the closed-loop
/// Lyapunov / Stein equation for the correction dX (X + dX is Kleinman's / Hewer's next iterate,
/// computed so that the rounding errors scale with the small correction, not with X). A continuous
/// correction is solved in a Schur basis of a closed loop: first the Hamiltonian's (no new
/// decomposition; a quasi-Newton step, since it is the closed loop of the unrefined X); when a step in it
/// does not reduce the residual, the exact Newton step in a new Schur form of the current closed loop,
/// which then serves the following steps. Corrections are accepted while the residual decreases, and
/// the loop ends when one is below X's own rounding (eps ||X||) or gains less than half of the residual
/// (the attainable floor); with the residual at its floor (4 eps), a correction above 4 eps ||X|| (the
/// forward-error estimate of an ill-conditioned closed loop) is still taken when it keeps the residual
/// there and halves that estimate. The refined X is kept only if it certifies as stabilising. The residual is
/// the certified double-double one throughout, so that the loop sees below double's rounding (with a
/// double residual the corrections of a large problem stalled at eps ||A|| and each tried an exact step
/// in vain).
RiccatiResult refine_and_certify(const RiccatiProblem& p, DirectSolution d, int steps, double tol) {
  if (d.X.size() == 0) return std::move(d.r);
  const double eps = std::numeric_limits<double>::epsilon();
  // Each residual is evaluated once: RX is the accepted X's, Rn the candidate's. `next` is the correction
  // of the accepted X in the current basis (continuous problems): the step to try, and X's forward-error
  // estimate.
  ClosedLoopBasis& basis = d.basis;
  const Mat X0 = 0.5 * (d.X + d.X.transpose());
  Mat X = X0;
  Mat RX = residual_matrix(p, X);
  double res = RX.norm() / std::max(X.norm(), 1e-300);
  std::optional<Mat> next = basis.correction(RX);
  int accepted = 0;
  for (int k = 0; k < steps && X.allFinite(); ++k) {
    // At the residual's floor (4 eps) the correction still says how far X is from the solution: an
    // ill-conditioned closed loop (an eigenvalue near the axis) magnifies a residual at rounding level
    // into a forward error far above it. So refinement goes on while the forward-error estimate, the
    // correction, is measurable; there a step must keep the residual at the floor and halve the estimate.
    const bool at_floor = res <= 4 * eps;
    if (next && next->norm() <= eps * X.norm()) break;  // nothing measurable left to gain
    if (at_floor && !(next && next->norm() > 4 * eps * X.norm())) break;
    Mat Xn, Rn;
    double rn = INFINITY;
    std::optional<Mat> next_n;  // Xn's correction in the basis, when the estimate decides
    auto corrected = [&](const std::optional<Mat>& dX) {
      if (!dX) return false;
      Xn = X + *dX;
      Rn = residual_matrix(p, Xn);
      rn = Rn.norm() / std::max(Xn.norm(), 1e-300);
      if (!Xn.allFinite()) return false;
      if (!at_floor) return rn < res;
      if (!(rn <= 4 * eps) || !next) return false;
      next_n = basis.correction(Rn);
      return next_n && next_n->norm() < 0.5 * next->norm();
    };
    bool ok = corrected(next);
    if (!ok) {
      const Mat Ac = p.A - p.B * gain(p, X);
      if (is_continuous(p)) {
        basis = closed_loop_basis(Ac);
        next = basis.correction(RX);  // X's exact Newton correction (its forward-error estimate if the step fails)
        ok = corrected(next);
      } else {
        ok = corrected(solve_closed_loop_equation(p, Ac, RX));
      }
    }
    if (!ok) break;
    X = std::move(Xn);
    RX = std::move(Rn);
    const double gained = rn / res;
    res = rn;
    ++accepted;
    next = next_n ? std::move(next_n) : basis.correction(RX);
    if (!at_floor && gained > 0.5) break;  // linear progress at best: the floor
  }
  RiccatiResult r = d.r;
  certify_solution(p, X, r, tol, &RX);
  if (accepted > 0 && !r.stabilizing) {
    r = d.r;
    certify_solution(p, X0, r, tol);
    next = basis.correction(residual_matrix(p, r.X));
  } else if (accepted > 0) {
    r.iterations += accepted;
    r.newton_refined = true;
  }
  if (r.stabilizing && std::isnan(r.forward_error)) {
    if (next) {
      r.forward_error = next->norm() / std::max(r.X.norm(), 1e-300);
    } else {
      estimate_forward_error(p, r);
    }
  }
  return r;
}

}  // namespace riccati_detail

using namespace riccati_detail;

}  // namespace flexarm
