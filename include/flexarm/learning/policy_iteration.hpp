#pragma once
/// @file Policy iteration for the discounted discrete-time LQR x+ = A x + B u, cost
/// sum_k gamma^k (x^T Qd x + u^T Rd u), policy u = -K x:
///  * model-based (Hewer 1971): evaluate P_K from the Stein equation P = Qd + K^T Rd K + gamma Ac^T P Ac,
///    Ac = A - B K; improve K = gamma (Rd + gamma B^T P B)^-1 B^T P A;
///  * from data: the TD equation W^T (psi(x_k) - gamma psi(x'_{k+1})) = r_k of the paper, solved by
///    batch least squares or by the paper's gradient rule (eq. 20).
#include <optional>
#include <string>
#include <vector>

#include "flexarm/core/types.hpp"

namespace flexarm {

/// Value of the policy K: P_K, or nullopt when K does not stabilise sqrt(gamma) (A - B K).
std::optional<Mat> evaluate_policy(const Mat& A, const Mat& B, const Mat& Qd, const Mat& Rd, const Mat& K,
                                   double gamma);

/// Hewer's policy improvement: K = gamma (Rd + gamma B^T P B)^-1 B^T P A (the paper's actor
/// u = -(gamma/2) R^-1 g^T dpsi/dx W with the gradient taken at the next state).
Mat improve_policy(const Mat& A, const Mat& B, const Mat& Rd, const Mat& P, double gamma);

/// One iterate of policy iteration.
struct PolicyIterate {
  Mat P, K;  ///< P_l (value of K_{l-1}... see policy_iteration) and the improved gain
};

/// Model-based policy iteration from K0: l = 1..iterations, P_l = value of K_{l-1}, K_l = improve(P_l).
/// Stops early (returning what it has) when a gain is not stabilising.
/// The double integrator e'' = u of the paper's inner loop (two joints) sampled with u held over dt:
/// A = [I dt I; 0 I], B = [dt^2/2 I; dt I].
void sampled_double_integrator(double dt, Mat& A, Mat& B);

std::vector<PolicyIterate> hewer_iterates(const Mat& A, const Mat& B, const Mat& Qd, const Mat& Rd, const Mat& K0,
                                          double gamma, int iterations);

/// Result of one data-based policy evaluation.
struct CriticFit {
  bool ok{false};
  std::string reason;   ///< why not ok (rank deficient, too few samples)
  Vec W;                ///< critic weights
  Mat P;                ///< the same as a matrix
  int samples{0};
  int rank{0};
  double condition{0.0};  ///< of the (column-scaled) regression matrix
};

/// Batch least squares on the TD equations: rows phi_k = psi(x_k) - gamma psi(x_next_k), targets r_k.
/// Refuses (ok = false) when the regression has rank < n(n+1)/2 at relative threshold `rank_tol`.
CriticFit fit_critic_least_squares(const std::vector<Vec>& x, const std::vector<Vec>& x_next,
                                   const std::vector<double>& r, double gamma, double rank_tol = 1e-10);

/// The paper's gradient critic, eq. (20): W <- W - Gamma phi (W^T phi - r) per sample.
class GradientCritic {
 public:
  GradientCritic(int n, double gain, Vec W0);
  void update(const Vec& x, const Vec& x_next, double r, double gamma);
  const Vec& weights() const { return W_; }
  void reset(Vec W0) { W_ = std::move(W0); }

 private:
  int n_;
  double gain_;
  Vec W_, phi_, tmp_;
};

}  // namespace flexarm
