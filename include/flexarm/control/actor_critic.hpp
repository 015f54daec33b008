#pragma once
/// @file The paper's actor–critic RL controller (Section IV), as an outer loop on the joint error.
///
/// Inner loop (every hold period): the computed-torque linearisation of the nominal model,
/// tau = M (thetadd_d - u) + N (the paper's eq. (2) with its sign), which turns the joint error
/// x = [e1, e2, edot1, edot2] into the double integrator of eq. (8), edd = u. The actor and critic run
/// at the RL period T (u held over T), where the error dynamics are
///   x+ = A x + B u,  A = [I T I; 0 I],  B = [T^2/2 I; T I],
/// and the cost is the integral of x^T Q x + u^T R u: Qd = Q T, Rd = R T.
/// Outer loop: u = -K x + n (n: seeded Gaussian probing noise, std `probing_std` [rad/s^2]).
/// Critic: V(x) = x^T P x = W^T psi(x) (Kronecker basis), TD equation (18)
///   W^T (psi(x_k) - gamma psi(x'_{k+1})) = r_k,  r_k = (x_k^T Q x_k + (K x_k)^T R (K x_k)) dt,
/// where x'_{k+1} = x_{k+1} - B n_k removes the probing from the transition (the actor knows B, as the
/// paper's actor knows g) so that the data evaluate the policy K itself. Policy evaluation over a window
/// of samples by batch least squares or by the paper's gradient rule (20) with gain Gamma; improvement
/// (Hewer) K = gamma (R dt + gamma B^T P B)^-1 B^T P A. Discount: a continuous rate alpha [1/s],
/// gamma = exp(-alpha dt), so that it means the same at any sample period (the paper's gamma = 0.98 per
/// 1 ms sample is alpha = 20.2 /s). A regression of rank < n(n+1)/2 is refused and logged.
#include <random>

#include "flexarm/simulation/controller.hpp"
#include "flexarm/core/table.hpp"
#include "flexarm/learning/policy_iteration.hpp"
#include "flexarm/model/arm_dynamics.hpp"

namespace flexarm {

struct ActorCriticOptions {
  double period{0.01};        ///< RL sampling period T [s], a multiple of the hold period (u held over T)
  Vec Q{Vec::Ones(4)};        ///< diagonal of Q (state weight, per [rad^2, (rad/s)^2])
  Vec R{Vec::Ones(2)};        ///< diagonal of R (per (rad/s^2)^2)
  double discount_rate{0.0};  ///< alpha [1/s]; gamma = exp(-alpha dt)
  std::string evaluation{"least_squares"};  ///< least_squares | gradient
  int window{200};            ///< samples per policy evaluation
  double gradient_gain{100.0};  ///< Gamma of eq. (20)
  Mat K0;                     ///< initial stabilising gain, 2 x 4
  double probing_std{0.05};   ///< [rad/s^2]
  int max_iterations{0};      ///< policy updates before learning stops (0: no limit)
  double converge_tol{1e-3};  ///< learning (and probing) stops when ||K_l - K_{l-1}|| <= tol ||K_l||
  double rank_tol{1e-10};
  std::uint64_t seed{1};
  Inversion inversion{Inversion::kJointRows};  ///< the inner loop's model
  bool learn{true};    ///< false: keep K0 (with probing) and only act, e.g. to record data
  bool record{false};  ///< keep every RL sample (t, x, u applied) in samples()
};

class ActorCriticRL final : public Controller {
 public:
  /// dt is the hold period the controller will be sampled at; options.period must be a multiple of it.
  ActorCriticRL(const ArmModel& model, ActorCriticOptions options, double dt);
  void reset() override;
  Vec2 torque(double t, const Eigen::Ref<const Vec>& x, const JointReference& ref, double dt) override;
  std::vector<std::string> internal_names() const override;
  void internals(std::vector<double>& out) const override;
  std::string name() const override { return "rl"; }

  /// Every policy update (accepted or refused): t, iteration, samples, rank, condition, accepted, P (10
  /// weights, basis order), K (8 entries, row-major).
  const Table& updates() const { return updates_; }
  /// With options.record: one row per RL sample, columns t, x1..x4, u1, u2 (u held until the next row).
  const Table& samples() const { return samples_; }
  const Mat& gain() const { return K_; }
  bool learning() const { return learning_; }
  const Mat& A() const { return A_; }
  const Mat& B() const { return B_; }
  double gamma() const { return gamma_; }

 private:
  void finish_window(double t);

  const ArmModel& model_;
  ArmWorkspace ws_;
  ActorCriticOptions opt_;
  double dt_, gamma_;
  long ratio_{1}, sample_{0};  ///< hold periods per RL period, hold samples so far
  Vec u_hold_{Vec::Zero(2)};
  bool learning_{true};
  Mat A_, B_, Qd_, Rd_, K_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> noise_{0.0, 1.0};
  // the last sample
  bool have_prev_{false};
  Vec x_prev_, u_prev_;
  // the window
  std::vector<Vec> xs_, xns_;
  std::vector<double> rs_;
  GradientCritic grad_;
  int iteration_{0};
  Table updates_;
  Table samples_;
  std::string stopped_;  ///< why learning stopped, if it did
};

/// The double integrator e'' = u of the inner loop sampled with u held over dt:
/// A = [I dt I; 0 I], B = [dt^2/2 I; dt I].
void sampled_error_model(double dt, Mat& A, Mat& B);

/// Checks an ActorCriticOptions before any simulation; the message names the option.
/// @return empty if valid.
std::string invalid_reason(const ActorCriticOptions& o, double dt);

}  // namespace flexarm
