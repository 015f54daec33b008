#include "flexarm/learning/policy_iteration.hpp"

#include <cmath>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "flexarm/riccati/matrix_equations.hpp"
#include "flexarm/learning/quadratic_critic.hpp"
#include "flexarm/learning/regression.hpp"

namespace flexarm {

void sampled_double_integrator(double dt, Mat& A, Mat& B) {
  A = Mat::Identity(4, 4);
  A.topRightCorner(2, 2) = dt * Mat::Identity(2, 2);
  B = Mat::Zero(4, 2);
  B.topRows(2) = 0.5 * dt * dt * Mat::Identity(2, 2);
  B.bottomRows(2) = dt * Mat::Identity(2, 2);
}

std::optional<Mat> evaluate_policy(const Mat& A, const Mat& B, const Mat& Qd, const Mat& Rd, const Mat& K,
                                   double gamma) {
  const Mat Ac = A - B * K;
  const double rho = Ac.eigenvalues().cwiseAbs().maxCoeff();
  if (!(std::sqrt(gamma) * rho < 1.0)) return std::nullopt;
  return solve_stein(Ac, Qd + K.transpose() * Rd * K, gamma);
}

Mat improve_policy(const Mat& A, const Mat& B, const Mat& Rd, const Mat& P, double gamma) {
  const Mat S = Rd + gamma * B.transpose() * P * B;
  return S.ldlt().solve(gamma * B.transpose() * P * A);
}

std::vector<PolicyIterate> hewer_iterates(const Mat& A, const Mat& B, const Mat& Qd, const Mat& Rd, const Mat& K0,
                                          double gamma, int iterations) {
  std::vector<PolicyIterate> out;
  Mat K = K0;
  for (int l = 0; l < iterations; ++l) {
    const auto P = evaluate_policy(A, B, Qd, Rd, K, gamma);
    if (!P) break;
    K = improve_policy(A, B, Rd, *P, gamma);
    out.push_back({*P, K});
  }
  return out;
}

CriticFit fit_critic_least_squares(const std::vector<Vec>& x, const std::vector<Vec>& x_next,
                                   const std::vector<double>& r, double gamma, double rank_tol) {
  CriticFit fit;
  FLEXARM_CHECK(x.size() == x_next.size() && x.size() == r.size(), "critic data size mismatch");
  fit.samples = static_cast<int>(x.size());
  if (x.empty()) {
    fit.reason = "no samples";
    return fit;
  }
  const int n = static_cast<int>(x.front().size());
  const int m = quadratic_basis_size(n);
  if (fit.samples < m) {
    fit.reason = fmt::format("{} samples for {} critic weights", fit.samples, m);
    return fit;
  }
  Mat Phi(fit.samples, m);
  Vec y(fit.samples);
  Vec a(m), b(m);
  for (int k = 0; k < fit.samples; ++k) {
    quadratic_basis(x[static_cast<size_t>(k)], a);
    quadratic_basis(x_next[static_cast<size_t>(k)], b);
    Phi.row(k) = (a - gamma * b).transpose();
    y(k) = r[static_cast<size_t>(k)];
  }
  const Regression reg = solve_regression(Phi, y, rank_tol);
  fit.rank = reg.rank;
  fit.condition = reg.condition;
  if (!reg.ok) {
    fit.reason = reg.reason;
    return fit;
  }
  fit.W = reg.w;
  fit.P = weights_to_matrix(fit.W, n);
  fit.ok = true;
  return fit;
}

GradientCritic::GradientCritic(int n, double gain, Vec W0)
    : n_(n), gain_(gain), W_(std::move(W0)), phi_(quadratic_basis_size(n)), tmp_(quadratic_basis_size(n)) {
  FLEXARM_CHECK(W_.size() == quadratic_basis_size(n), "critic weights size mismatch");
}

void GradientCritic::update(const Vec& x, const Vec& x_next, double r, double gamma) {
  quadratic_basis(x, phi_);
  quadratic_basis(x_next, tmp_);
  phi_ -= gamma * tmp_;
  W_ -= gain_ * phi_ * (W_.dot(phi_) - r);
}

}  // namespace flexarm
