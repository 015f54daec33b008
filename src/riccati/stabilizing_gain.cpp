// Gains without the ARE: a stabilising K0 (0, Bass, discount continuation) and the Newton (Kleinman /
// Hewer) iterates from one.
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

double spectral_radius(const Mat& M) {
  double r = 0.0;
  for (const auto& l : eigenvalues(M)) r = std::max(r, std::abs(l));
  return r;
}

namespace {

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

/// Continuous time, A not stable: a stabilising gain by Bass's method.
std::optional<Mat> bass_gain(const RiccatiProblem& p, std::string& why) {
  const int n = static_cast<int>(p.A.rows());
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

}  // namespace

}  // namespace riccati_detail

using namespace riccati_detail;

std::optional<Mat> stabilizing_gain(const RiccatiProblem& p, std::string& why) {
  if (clearly_stable(p, p.A)) return Mat(Mat::Zero(p.B.cols(), p.A.rows()));
  return is_continuous(p) ? bass_gain(p, why) : discount_continuation_gain(p, why);
}

std::vector<NewtonIterate> newton_iterates(const RiccatiProblem& in, const Mat& K0, int iterations) {
  const RiccatiProblem p = normalized(in);
  std::vector<NewtonIterate> out;
  Mat K = K0;
  for (int k = 0; k < iterations; ++k) {
    const Mat Ac = p.A - p.B * K;
    const Mat SK = p.S * K;
    const Mat C = p.Q - SK - SK.transpose() + K.transpose() * p.R * K;
    const auto X = solve_closed_loop_equation(p, Ac, C);
    if (!X) break;
    const Mat Kn = gain(p, *X);
    out.push_back({*X, Kn});
    const bool same = (Kn - K).norm() <= 4 * std::numeric_limits<double>::epsilon() * Kn.norm();
    K = Kn;
    if (same) break;
  }
  return out;
}

}  // namespace flexarm
