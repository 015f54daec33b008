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
///    instrumental variables;
///  * actor_critic: the paper's structure on the modal state — the critic is the Q-function of the gain in
///    force, evaluated once per proposal by least-squares TD (learning/q_critic.hpp) over the window's
///    tracking errors e = x^ - x_ref and torques v = u - tau_ff, the actor one Gauss-Newton step on K
///    toward the critic's greedy gain. The TD equations' next states are the window model's prediction
///    (A^ e + B^ v, the fit identify_dare uses: a Dyna-style critic) or the measured ones (model-free;
///    docs/LEARNING.md measures why that is ill-conditioned at a 1 ms sampling period);
///  * payload: the indirect adaptive LQG — the tip mass estimated from the Kalman filter's innovations
///    over the window (control/payload_estimator.hpp, with its Cramér–Rao bound), then the DARE and the
///    Kalman filter at the estimate. A gain is switched in when its 1-sigma uncertainty (the gain at
///    m^ + sigma against the gain at m^, scaled) is below max_gain_sigma, the estimate differs from the
///    one in force by more than 2 sigma, and the LQG loop with the new filter is stable at m^ and m^ +- 3 sigma.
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
/// The payload learner uses 1 (the window's information too small for the gain), 2 (estimate or DARE
/// failed), 3 (LQG loop unstable within 3 sigma) and 4 (estimate within 2 sigma of the one in force).
#include <chrono>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "flexarm/control/arm_lqr.hpp"
#include "flexarm/simulation/controller.hpp"
#include "flexarm/control/modal_lqr.hpp"
#include "flexarm/control/payload_estimator.hpp"
#include "flexarm/control/state_estimator.hpp"
#include "flexarm/core/table.hpp"
#include "flexarm/learning/learners.hpp"
#include "flexarm/learning/transition_fit.hpp"
#include "flexarm/model/payload_schedule.hpp"

namespace flexarm {

enum class ModalLearner { kIdentifyDare, kQLearning, kActorCritic, kPayload };
const char* to_string(ModalLearner l);
/// The kind of refusal of updates()'s `refusal` code (1..5), in words without numbers.
const char* modal_refusal_name(int code);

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
  double actor_step{1.0};     ///< actor_critic: the Gauss-Newton step toward the critic's greedy gain, (0, 1]
  bool critic_affine{false};  ///< actor_critic: linear and constant terms in the Q-function
  int critic_horizon{1};       ///< actor_critic: steps per TD equation of the critic (QCriticOptions::horizon)
  /// actor_critic: the next states of the critic's TD equations — the window's least-squares model's
  /// prediction A^ e_k + B^ v_k (true), or the measured ones (false: model-free).
  bool critic_model_targets{true};
  double payload_min{0.0};    ///< payload: the mass range searched [kg]
  double payload_max{2.0};
  double max_gain_sigma{0.05};  ///< payload: the largest 1-sigma gain uncertainty (scaled) switched in
  /// Probing spectrum: white, or through a first-order low-pass at this corner [Hz] (0: white), its
  /// std kept at `probing` (input design: energy where the payload moves the response, not in the
  /// high mode the LQR cannot damp).
  double probing_cutoff_hz{0.0};
  /// > 0: the probe is a sinusoid at this frequency [Hz] (RMS `probing`, seeded phase per joint)
  /// instead of noise: all its power where the information per unit tip vibration is largest.
  double probing_frequency_hz{0.0};
  Vec2 probing_weights{1.0, 1.0};  ///< per joint, multiplying `probing` (a sinusoid: the sign sets the phase)
  bool learn{true};           ///< false: keep K0 (with probing), e.g. to record data
  bool record{false};         ///< keep every sample's x^ - x_lin and applied torque (recorded_*())
  std::uint64_t seed{1};
};

/// The optimum the learner is judged against, for one payload.
/// What the probing costs: the response of the loop's linearisation (Ad - Bd K in force, the filter
/// knowing the probe) to the probe alone, against the run's totals (true tip deflections, applied torque).
struct ProbingCost {
  Vec2 tip_rms{Vec2::Zero()}, tip_total_rms{Vec2::Zero()};        ///< [m]
  Vec2 torque_rms{Vec2::Zero()}, torque_total_rms{Vec2::Zero()};  ///< [N m]: probe + the feedback's reaction
  long samples{0};
};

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
  /// The Kalman filter with the gain in force (none on the true state).
  std::optional<LinearCompensator> linear_compensator() const override { return estimator_->compensator(K_); }
  const Table& updates() const { return updates_; }
  /// Per row of updates(): why it was refused, in words (empty when accepted).
  const std::vector<std::string>& update_reasons() const { return reasons_; }
  const Mat& gain() const { return K_; }
  const std::vector<ModalReference>& references() const { return refs_; }
  const ModalReference& reference_at(double t) const;
  int accepted() const { return accepted_; }
  const ModalRlOptions& options() const { return opt_; }
  ProbingCost probing_cost() const;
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
  void propose_payload(double t);
  /// q_learning / actor_critic: the window's transitions in the LQR's scaled coordinates.
  struct ScaledWindow {
    Mat X, U, Xn;
    QInstruments iv;
  };
  ScaledWindow scaled_window() const;
  /// Appends a sample to the model-free learners' window (xs_, us_), the oldest dropped beyond it.
  void keep_window_sample(const Vec& x, const Vec& u);
  /// q_learning / actor_critic: the proposal from the window (fit: its model, for the critic's targets).
  bool propose_model_free(const TransitionFit& fit, Mat& K_new, Mat& P_new, std::string& why) const;
  void record_transition(const Vec& dx);
  Vec2 draw_probe();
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
  std::unique_ptr<PayloadEstimator> payload_;
  double m_guess_{NAN}, m_force_{NAN};
  double last_mass_{NAN}, last_sigma_{NAN}, last_gain_sigma_{NAN}, last_chi2_{NAN}, last_sigma_data_{NAN};
  double last_belief_{NAN}, last_belief_sigma_{NAN};
  PayloadTracker tracker_{1.0, 3.0};
  Vec2 probe_state_{Vec2::Zero()}, probe_phase_{Vec2::Zero()};
  Vec probe_x_;  ///< the probe's response (deviation), on the nominal sampled model
  Vec2 sum_tip2_probe_{Vec2::Zero()}, sum_tip2_{Vec2::Zero()}, sum_tau2_probe_{Vec2::Zero()}, sum_tau2_{Vec2::Zero()};
  long cost_samples_{0};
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
