// The up-front and failure diagnostics: R definiteness, PBH stabilisability of the non-decaying modes, the
// sufficient conditions for a stabilising solution.
#include "flexarm/riccati/riccati.hpp"

#include <chrono>
#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "riccati/riccati_internal.hpp"
#include "solvers/lapack.hpp"

namespace flexarm {
namespace riccati_detail {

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
  // An indefinite Q - S R^-1 S^T (an H-infinity-like problem) still has a stabilising solution in
  // many cases, but it is no LQR cost: X need not be >= 0 and u = -K x minimises nothing. Say so.
  const Mat Qt = pd && p.S.size() ? Mat(p.Q - p.S * Eigen::LDLT<Mat>(p.R).solve(p.S.transpose())) : p.Q;
  const Eigen::LDLT<Mat> lq(0.5 * (Qt + Qt.transpose()));
  const double dmax = std::max(lq.vectorD().cwiseAbs().maxCoeff(), 1e-300);
  if (lq.info() == Eigen::Success && lq.vectorD().minCoeff() < -1e-12 * dmax)
    d.push_back("warning: Q - S R^-1 S^T is indefinite: a stabilising solution may exist, but it is not the "
                "optimum of an LQR cost (X need not be positive semi-definite)");
  return d;
}

/// Is every non-decaying mode of A reachable from B? In O(n^3): one ordered real Schur form
/// A = U [T11 T12; 0 T22] U^T with the clearly decaying eigenvalues in T11, then the controllability
/// staircase of the non-decaying part (T22, U2^T B) by column-pivoted Householder QR (AB01OD's
/// algorithm). Left eigenvectors of T22's eigenvalues are [0, w2], so (A, B) is stabilisable exactly when
/// (T22, U2^T B) is controllable; a block whose rank falls to 0 (pivots <= 1e-12 (||A|| + ||B||), the old
/// per-eigenvalue PBH test's threshold) leaves the modes of the trailing block unreachable — one QR
/// staircase instead of a complex SVD per mode (O(n³), not O(n⁴)).
std::vector<std::string> stabilizability(const RiccatiProblem& p, RiccatiStatus& status, std::string& message) {
  std::vector<std::string> d;
  status = RiccatiStatus::kOk;
  const int n = static_cast<int>(p.A.rows());
  const double scale = std::max({p.A.norm(), p.B.norm(), 1e-300});
  Mat T = p.A, U;
  Vec wr, wi;
  int decaying = 0;
  const int info = solvers::real_schur(
      T, U, wr, wi,
      is_continuous(p) ? solvers::Select::kClearlyDecayingContinuous : solvers::Select::kClearlyDecayingDiscrete,
      decaying);
  if (info != 0) {
    status = RiccatiStatus::kNumericalFailure;
    const std::string why = solvers::take_lapack_error();
    message = fmt::format("the stabilisability test failed: the ordered Schur form of A did not converge (LAPACK "
                          "dgees INFO = {}{}{})",
                          info, why.empty() ? "" : ": ", why);
    d.push_back(message);
    return d;
  }
  const int u = n - decaying;  // the non-decaying modes
  Mat Au = T.bottomRightCorner(u, u);
  Mat Bj = U.rightCols(u).transpose() * p.B;  // the current input block of the staircase
  const double tol = 1e-12 * scale;
  int reached = 0;
  while (reached < u) {
    const int rem = u - reached;
    const Eigen::ColPivHouseholderQR<Mat> qr(Bj);
    const Mat R = qr.matrixR().topLeftCorner(std::min<Eigen::Index>(rem, Bj.cols()), Bj.cols());
    int r = 0;
    while (r < R.rows() && r < R.cols() && std::abs(R(r, r)) > tol) ++r;
    if (r == 0) break;
    // Similarity on the unreached block: rows and columns reached.. of Au.
    Au.bottomRows(rem).applyOnTheLeft(qr.householderQ().adjoint());
    Au.rightCols(rem).applyOnTheRight(qr.householderQ());
    Bj = Au.block(reached + r, reached, rem - r, r);
    reached += r;
  }
  if (reached < u) {
    const Mat Auc = Au.bottomRightCorner(u - reached, u - reached);
    Vec ur, ui;
    const bool got = solvers::eigenvalues(Auc, ur, ui) == 0;
    const std::complex<double> l = got ? std::complex<double>(ur(0), ui(0)) : std::complex<double>(NAN, NAN);
    status = RiccatiStatus::kNotStabilizable;
    message = fmt::format("(A, B) is not stabilisable: {} of the {} {} mode(s) of A are not reachable from B, e.g. "
                          "lambda = {:.6g}{:+.6g}i (controllability staircase, rank threshold {:.3g})",
                          u - reached, u, is_continuous(p) ? "non-negative-real-part" : "outside-or-on-the-unit-circle",
                          l.real(), l.imag(), tol);
    d.push_back(message);
    return d;
  }
  d.push_back(fmt::format("(A, B) stabilisable ({} {} eigenvalue(s) of A, all reachable)", u,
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

}  // namespace riccati_detail

using namespace riccati_detail;

}  // namespace flexarm
