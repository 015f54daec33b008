#pragma once
/// @file The critic of a linear policy u = -K x: its quadratic Q-function evaluated by least-squares
/// temporal differences on recorded transitions (x_k, u_k) -> x_{k+1} with stage cost r_k,
///   Q(x_k, u_k) - gamma Q(x_{k+1}, -K x_{k+1}) = r_k,   Q(z) = z^T H z [+ 2 h^T z + h0],  z = [x; u].
/// The data may come from any behaviour (a Q-function evaluates off-policy). With `affine`, the linear
/// terms and a constant (the average cost rho when gamma = 1) are unknowns too: then a plant that is
/// affine in the window, x_{k+1} = A x_k + B u_k + c — a nonlinear arm linearised along its trajectory,
/// a feedforward or a bias — leaves H exactly the Q-function of (A, B), while the purely quadratic form
/// absorbs c into H. Consecutive columns of X must be consecutive samples when horizon > 1. The actor's
/// step on K is the Gauss-Newton (natural-gradient) step of the LQR cost,
///   K <- K + step (H_uu^-1 H_ux - K),
/// policy iteration (Hewer) at step 1 (Fazel et al. 2018: the gradient is 2 (H_uu K - H_ux) Sigma_K).
#include <string>

#include "flexarm/core/types.hpp"
#include "flexarm/learning/regression.hpp"

namespace flexarm {

struct QCriticOptions {
  bool affine{true};
  /// Each regression row is the sum of `horizon` consecutive one-step TD equations (sliding): the
  /// M-step Bellman equation, exact off-policy (the behaviour's deviations from K enter as features).
  /// At a fine sampling period the one-step rows' value part is a difference of nearly equal
  /// quadratics (O(T)), which makes the regression ill-conditioned; over M steps it telescopes to
  /// phi(x_k) - phi(x_{k+M}).
  int horizon{1};
  double gamma{1.0};
  double rank_tol{1e-12};
};

struct QCritic {
  bool ok{false};
  std::string reason;  ///< why not ok
  Mat H;               ///< (n + m) x (n + m), symmetric
  Vec h;               ///< linear term (affine; zero otherwise)
  double offset{0.0};  ///< the constant column's weight: rho (gamma = 1) or (1 - gamma) h0
  Mat P;               ///< the value of K: [I; -K]^T H [I; -K]
  Mat K_greedy;        ///< H_uu^-1 H_ux
  int unknowns{0};
  int rank{0};
  double condition{NAN};  ///< of the column-scaled regression
};

/// The quadratic TD rows psi(z_k) - gamma psi(z'_k), z = [x; u], z' = [x_next; -K x_next] (the Kronecker
/// basis of quadratic_critic.hpp), one per transition: the regressors of every Q-function evaluation.
Mat q_td_rows(const Mat& X, const Mat& U, const Mat& Xn, double gamma, const Mat& K);

/// Evaluates K on the transitions (columns of X, U, Xn) with stage cost x^T Qd x + u^T Rd u.
QCritic evaluate_q_function(const Mat& X, const Mat& U, const Mat& Xn, const Mat& Qd, const Mat& Rd, const Mat& K,
                            const QCriticOptions& options);

/// The actor's Gauss-Newton step from K toward the critic's greedy gain.
Mat actor_step(const Mat& K, const QCritic& critic, double step);

}  // namespace flexarm
