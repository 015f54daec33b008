// The up-front and failure diagnostics: R definiteness, PBH stabilisability of the non-decaying modes, the
// sufficient conditions for a stabilising solution.
#include "flexarm/riccati/riccati.hpp"

#include <chrono>
#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "riccati/riccati_internal.hpp"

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

}  // namespace riccati_detail

using namespace riccati_detail;

}  // namespace flexarm
