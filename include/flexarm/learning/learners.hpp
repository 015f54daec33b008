#pragma once
/// @file Policy-iteration learners for the LQR, each told only what its method may know. They query a
/// LinearPlant for data and return the trace of their policy iterates (P_l, K_l). u = -K x throughout.
///
/// Discrete time (x+ = A x + B u, cost sum gamma^k (x^T Qd x + u^T Rd u)):
///  * actor-critic — the paper's critic W^T psi(x) (Kronecker basis) with the TD error (18) and the
///    gradient rule (20), gain Gamma; knows B. On-policy with probing e: the transition is corrected,
///    x'_{k+1} = x_{k+1} - B e_k, so the data evaluate K itself. Improvement (Hewer, the gradient of the
///    critic taken at the next state) K = gamma (Rd + gamma B^T P B)^-1 B^T P A, with B^T P A from the
///    data: B^T P (x_{k+1} - B u_k) = B^T P A x_k.
///  * ls-pi / rls-pi — the same critic evaluated by batch / recursive least squares (Hewer in data form).
///  * q-learning — Bradtke, Ydstie & Barto (1994): Q(x, u) = z^T H z, z = [x; u], evaluated by least
///    squares on Q(x_k, u_k) = r_k + gamma Q(x_{k+1}, -K x_{k+1}); K = H_uu^-1 H_ux. Knows neither A nor
///    B; the data may be one exploratory batch reused for every iteration (default) or fresh per iteration.
/// Continuous time (x' = A x + B u, cost int e^{-alpha t}(x^T Q x + u^T R u); the plant weights the data,
/// see linear_plant.hpp):
///  * irl — integral RL (Vrabie et al. 2009): x(t)^T P x(t) - x(t+T)^T P x(t+T) = int x^T (Q + K^T R K) x
///    on intervals under u = -K x, excitation by resets of the state; K = R^-1 B^T P. Knows B, not A.
///  * off-policy — Jiang & Jiang (2012): one batch of intervals under an exploratory behaviour
///    u = -K0 x + e, reused for every iteration; each iteration solves
///      x1^T P_l x1 - x0^T P_l x0 - 2 int (u + K_l x)^T R K_{l+1} x = -int x^T (Q + K_l^T R K_l) x
///    for P_l and K_{l+1} together. Knows neither A nor B.
/// Every regression is solved with column scaling and an SVD; rank < unknowns (relative threshold
/// rank_tol) is refused with a message and the learner stops.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "flexarm/core/types.hpp"
#include "flexarm/learning/linear_plant.hpp"
#include "flexarm/learning/regression.hpp"

namespace flexarm {

enum class LearnAlgorithm { kActorCritic, kLsPi, kRlsPi, kQLearning, kIrl, kOffPolicy };
const char* to_string(LearnAlgorithm a);
std::optional<LearnAlgorithm> parse_learn_algorithm(const std::string& s);
/// irl and off-policy learn a continuous-time problem; the others a discrete-time one.
bool learns_continuous_time(LearnAlgorithm a);
std::vector<LearnAlgorithm> all_learn_algorithms();

struct LearnSettings {
  int max_iterations{10};      ///< policy iterations
  double tol{1e-11};           ///< stop when ||K_l - K_{l-1}||_F <= tol ||K_l||_F
  int samples{0};              ///< per evaluation (on-policy) or in the batch (q-learning, off-policy); 0: 2 x unknowns
  double interval{0.01};       ///< T of one continuous-time sample [s]
  bool resets{true};           ///< every sample / interval starts from a fresh random state (irl: always)
  double reset_scale{1.0};     ///< std of the entries of those random states
  bool reuse_data{true};       ///< q-learning: one batch for every iteration
  double gradient_gain{100.0};       ///< Gamma (actor-critic)
  long gradient_max_samples{200000};  ///< per policy evaluation (actor-critic)
  double gradient_tol{1e-6};         ///< evaluation ends when W changes by <= tol ||W|| over a block
  double rank_tol{1e-10};
};

struct LearnIterate {
  int iteration{0};     ///< l = 1, 2, ...: P_l is the value of K_{l-1}, K_l the improved gain
  Mat P, K;
  long samples{0};      ///< cumulative samples (transitions or intervals) used so far
  int rank{0};          ///< of this iteration's regression
  int unknowns{0};
  double condition{0};  ///< of the column-scaled regression
  double seconds{0};    ///< cumulative wall time
};

/// How a learner ended: its gain stopped changing, it used its iterations, or it stopped early
/// (a rank-deficient regression, a non-stabilising gain, ...: the message says which).
enum class LearnStatus { kConverged, kMaxIterations, kFailed };
const char* to_string(LearnStatus s);  ///< converged | max_iterations | failed

struct LearnTrace {
  LearnAlgorithm algorithm{};
  LearnStatus status{LearnStatus::kFailed};
  std::string message;  ///< why it stopped (kFailed)
  /// It ran to its end (converged or used its iterations); whether the result is right is the learn
  /// job's check against the ARE.
  bool ok() const { return status != LearnStatus::kFailed; }
  /// "converged", "max_iterations" or the reason it stopped.
  std::string status_text() const { return status == LearnStatus::kFailed ? message : to_string(status); }
  std::vector<LearnIterate> iterates;
  long samples{0};
  double seconds{0};
};

/// Discrete-time learners (plant.continuous() == false). B is given only to those allowed to know it.
LearnTrace learn_actor_critic(LinearPlant& plant, const Mat& B, const Mat& Qd, const Mat& Rd, double gamma,
                              const Mat& K0, const Vec& x0, const LearnSettings& s);
LearnTrace learn_least_squares_pi(LinearPlant& plant, const Mat& B, const Mat& Qd, const Mat& Rd, double gamma,
                                  const Mat& K0, const Vec& x0, const LearnSettings& s, bool recursive);
LearnTrace learn_q(LinearPlant& plant, const Mat& Qd, const Mat& Rd, double gamma, const Mat& K0, const Vec& x0,
                   const LearnSettings& s);
/// Instruments of Q-learning: noise-free data (e.g. a model simulation under the same exogenous
/// signals) whose TD rows are correlated with the data's and not with their noise.
struct QInstruments {
  Mat X, U, Xn;
};
/// Q-learning on one recorded batch: x_{k+1} = Xn.col(k) followed x_k = X.col(k) under u_k = U.col(k).
/// With instruments, each evaluation solves Psi^T Phi w = Psi^T y (Psi: the instruments' TD rows)
/// instead of least squares.
LearnTrace learn_q_batch(const Mat& X, const Mat& U, const Mat& Xn, const Mat& Qd, const Mat& Rd, double gamma,
                         const Mat& K0, const LearnSettings& s, const QInstruments* instruments = nullptr);
/// Continuous-time learners (plant.continuous() == true).
LearnTrace learn_irl(LinearPlant& plant, const Mat& B, const Mat& Q, const Mat& R, const Mat& K0,
                     const LearnSettings& s);
LearnTrace learn_off_policy(LinearPlant& plant, const Mat& Q, const Mat& R, const Mat& K0, const Vec& x0,
                            const LearnSettings& s);

}  // namespace flexarm
