#pragma once
/// @file rl_modal: a controller that learns the arm's LQR online, on the modal state (docs/LEARNING.md,
/// "Learning on the modal state").
///
/// It acts like the modal LQR, tau = tau_ff - K (x^ - x_ref) + n, with Gaussian probing n (std a
/// fraction of each actuator limit, seeded) on top of a stabilising initial gain K0, and records the
/// transitions (x^_k, u_k, x^_{k+1}) of the estimated state (deviations from the expansion point) and the
/// applied torque. Every `update_period` it proposes a gain from the last `window` seconds:
///  * identify_dare: least-squares x_{k+1} = Ad x_k + Bd u_k + c (learning/transition_fit.hpp), then
///    the DARE of (Ad^, Bd^) with the sampled cost Qd = Q T, Rd = R T (riccati area);
///  * q_learning: model-free policy iteration on the same transitions (Bradtke et al.: Q(x, u) =
///    z^T H z, learning/learners.hpp) in the scaled coordinates of the LQR weights, from the current gain;
///    with model instruments, each evaluation is solved with the instrument model's TD rows as
///    instrumental variables.
/// The stage cost T (x^T Q x + u^T R u) is the one computable from the samples; the reference it is
/// judged against, K*, is the DARE of the physics linearisation at the *current true payload* with the
/// same cost (the payload schedule is given to the controller for this report only; it never acts on it).
/// A proposal is switched in only if it stabilises the identified model of the whole window and of both
/// its halves (with a Kalman filter: the LQG loop, control/modal_lqr.hpp closed_loop_radius), and its predicted improvement in cost (trace(P_K Sigma), Sigma = diag(x_scale^2)) on
/// the whole window's model exceeds the spread of that improvement between the two halves. Accepted
/// identified models also replace the Kalman filter's model (adapt_filter).
///
/// Every proposal is logged in updates(): refusal code 0 accepted, 1 fit refused (excitation), 2 DARE or
/// learner failed, 3 does not stabilise the identified models, 4 improvement not above the split spread,
/// 5 the identified model contradicts the data (the gain in force, which kept the arm stable, is unstable on it).
#include <chrono>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "flexarm/control/arm_lqr.hpp"
#include "flexarm/control/controller.hpp"
#include "flexarm/control/modal_lqr.hpp"
#include "flexarm/control/state_estimator.hpp"
#include "flexarm/core/table.hpp"
#include "flexarm/learning/transition_fit.hpp"
#include "flexarm/model/payload_schedule.hpp"

namespace flexarm {

enum class ModalLearner { kIdentifyDare, kQLearning };
const char* to_string(ModalLearner l);

struct ModalRlOptions {
  ModalLearner learner{ModalLearner::kIdentifyDare};
  double window{3.0};         ///< [s] of transitions per proposal
  double update_period{0.5};  ///< [s] between proposals
  double probing{0.02};       ///< probing std as a fraction of each torque limit
  bool adapt_filter{false};
  /// The identification's instruments: model (the state and torque of a noise-free simulation of the
  /// sampled model under the same exogenous signals — reference feedforward and probing — and the same
  /// gain: correlated with the regressors, uncorrelated with the estimation and measurement errors, so
  /// the fit is consistent where least squares on the estimates is biased), or regressors (plain least
  /// squares).
  bool model_instruments{true};
  double max_condition{1e7};  ///< identification refused above this regression condition
  int q_iterations{10};       ///< q_learning: policy iterations per proposal
  bool learn{true};           ///< false: keep K0 (with probing), e.g. to record data
  bool record{false};         ///< keep every sample's x^ - x_lin and applied torque (recorded_*())
  std::uint64_t seed{1};
};

/// The optimum the learner is judged against, for one payload.
struct ModalReference {
  double t_from{0.0};
  double payload_mass{0.0};
  SampledLqr sampled;
  Mat K, P;
  double cost{NAN};  ///< trace(P Sigma)
};

class ModalRL final : public Controller {
 public:
  /// @param design the sampled nominal model (x_lin, weights, T) the learner starts from; K0 must
  ///   stabilise it (checked by the caller). @param truth the payload schedule, for the report.
  ModalRL(const ArmModel& model, const ArmLqr& design, Mat K0, std::unique_ptr<StateEstimator> estimator,
          ModalRlOptions options, const PayloadSchedule& truth);
  void reset() override;
  Vec2 torque(double t, const Eigen::Ref<const Vec>& x, const JointReference& ref, double dt) override;
  /// rl_updates (accepted so far), rl_k_err (scaled ||K - K*|| / ||K*|| against the current payload's
  /// optimum), rl_cost_gap (J*(K) / J*(K*) - 1), est_tip1, est_tip2.
  std::vector<std::string> internal_names() const override;
  void internals(std::vector<double>& out) const override;
  std::string name() const override { return "rl_modal"; }
  const Table& updates() const { return updates_; }
  /// Per row of updates(): why it was refused, in words (empty when accepted).
  const std::vector<std::string>& update_reasons() const { return reasons_; }
  const Mat& gain() const { return K_; }
  const std::vector<ModalReference>& references() const { return refs_; }
  const ModalReference& reference_at(double t) const;
  int accepted() const { return accepted_; }
  const ModalRlOptions& options() const { return opt_; }
  /// The nominal sampled model and cost it starts from (K of it is not used: the gain starts at K0).
  const ArmLqr& design() const { return design_; }
  const StateEstimator& estimator() const { return *estimator_; }
  /// With options.record: per control sample, x^ - x_lin (columns) and the applied torque held after it.
  Mat recorded_states() const;
  /// Recording on, learning off (K0 + probing throughout): the data source of `flexarm learn`'s tlfm_modal.
  void set_recording(bool on) {
    opt_.record = on;
    opt_.learn = !on;
  }
  Mat recorded_inputs() const;

 private:
  void propose(double t);
  void log(double t, int code, long samples, double condition, const Mat& K_new, const Mat& P_new, double rho_id,
           double improvement, double spread, const ModalReference& ref, std::string reason = {});

  const ArmModel& model_;
  ArmLqr design_;
  Mat K0_, K_;
  std::unique_ptr<StateEstimator> estimator_;
  ModalRlOptions opt_;
  ModalFeedforward ff_;
  std::vector<ModalReference> refs_;
  Mat Sigma_;  ///< diag(x_scale^2): the covariance the costs are taken over
  Vec2 limits_, probing_std_;
  TransitionWindow window_;
  std::deque<Vec> xs_, us_;   ///< the window's samples for q_learning (the last window)
  std::deque<Vec> aux_xs_, aux_us_;  ///< the instrument model's, alongside
  std::vector<Vec> rec_x_, rec_u_;
  Mat aux_Ad_, aux_Bd_;       ///< the instruments' model (the filter's)
  Vec aux_x_, aux_u_;         ///< its state (deviation) and torque at the last sample
  long per_block_{1}, blocks_{2}, samples_{0};
  bool have_prev_{false};
  Vec dx_prev_, u_prev_, x_ref_, xhat_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  int accepted_{0};
  double t_now_{0.0};
  Table updates_;
  std::vector<std::string> reasons_;
  std::chrono::steady_clock::time_point propose_start_;
  mutable const ModalReference* cache_ref_{nullptr};
  mutable int cache_accepted_{-1};
  mutable double cache_err_{0.0}, cache_gap_{0.0};
};

}  // namespace flexarm
