#pragma once
/// @file State feedback on the arm's modal state: tau = tau_ff(reference) - K (x^ - x_ref).
///
/// Reference state and feedforward (docs/LEARNING.md, "The modal LQR"): the reference is slow against
/// the modes (0.05 rad/s against >= 2 Hz), so the links follow it bent quasi-statically,
///   x_ref = [theta_d; delta_qs; thetadot_d; 0],  K_dd delta_qs = -B_dt(theta_d) thetadd_d,
/// and the torque that moves the arm along it is the rigid computed torque
///   tau_ff = B_tt(theta_d) thetadd_d + h_t(theta_d, thetadot_d) + D_tt thetadot_d
/// at the nominal payload. x^ comes from a StateEstimator (true state or Kalman filter).
#include <memory>

#include "flexarm/control/arm_lqr.hpp"
#include "flexarm/simulation/controller.hpp"
#include "flexarm/control/state_estimator.hpp"
#include "flexarm/model/arm_dynamics.hpp"

namespace flexarm {

/// x_ref and tau_ff of a joint reference (see the file comment).
class ModalFeedforward {
 public:
  explicit ModalFeedforward(const ArmModel& model);
  /// Fills x_ref (2 nq) and returns tau_ff.
  Vec2 evaluate(const JointReference& ref, Vec& x_ref);

 private:
  const ArmModel& model_;
  ArmWorkspace ws_;
  Eigen::LDLT<Mat> kdd_;
};

/// Spectral radius of the sampled loop of the plant (A, B) under u = -K x^, x^ from the estimator's
/// filter (its own model, gain L and sensors C: the LQG loop, states [x; x^_prior]); with the ideal
/// estimator, of A - B K. The check that a design made at the nominal payload survives another one.
double closed_loop_radius(const Mat& A, const Mat& B, const Mat& K, const StateEstimator& estimator);

/// The LQG loop's spectral radius on the physics linearisation at one payload.
struct PayloadStability {
  double mass{0.0};
  double radius{NAN};
};

class ModalLqr final : public Controller {
 public:
  ModalLqr(const ArmModel& model, ArmLqr design, std::unique_ptr<StateEstimator> estimator);
  void reset() override;
  Vec2 torque(double t, const Eigen::Ref<const Vec>& x, const JointReference& ref, double dt) override;
  /// est_tip1, est_tip2: estimated tip deflections; est_err: scaled estimation error (RMS over states).
  std::vector<std::string> internal_names() const override;
  void internals(std::vector<double>& out) const override;
  std::string name() const override { return "lqr"; }
  /// The Kalman filter with the gain in force (none on the true state).
  std::optional<LinearCompensator> linear_compensator() const override { return estimator_->compensator(design_.K); }
  const ArmLqr& design() const { return design_; }
  const StateEstimator& estimator() const { return *estimator_; }
  /// Filled by the caller (schema/problem_setup): the loop at every payload of the schedule.
  std::vector<PayloadStability> payload_stability;

 private:
  const ArmModel& model_;
  ArmLqr design_;
  std::unique_ptr<StateEstimator> estimator_;
  ModalFeedforward ff_;
  Vec x_ref_, xhat_;
};

}  // namespace flexarm
