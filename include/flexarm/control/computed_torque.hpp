#pragma once
/// @file Feedback-linearisation (computed-torque) PID, the paper's eq. (2):
///   tau = M(q) (thetadd_d + Kp e + Ki int e + Kd edot) + N(q, qd),   e = theta_d - theta,
/// with M, N the joint rows of the *nominal* model (nominal payload: it does not know the payload
/// steps) with the deflection accelerations eliminated (model/arm_dynamics: joint_space_dynamics).
/// On the nominal model this gives edd + Kd edot + Kp e + Ki int e = 0 exactly (up to the hold).
/// The rigid part B_tt alone would not do: its joint-2 entry is 70x the inertia joint 2 really sees,
/// and with Kd = 100 it puts 1.9 N m s/rad of derivative gain on a joint whose 1 ms sampled-data limit
/// is 0.55 (docs/MODEL.md).
#include "flexarm/simulation/controller.hpp"
#include "flexarm/model/arm_dynamics.hpp"

namespace flexarm {

class ComputedTorquePID final : public Controller {
 public:
  ComputedTorquePID(const ArmModel& model, const Vec2& kp, const Vec2& ki, const Vec2& kd,
                    Inversion inversion = Inversion::kJointRows);
  void reset() override { integral_.setZero(); }
  Vec2 torque(double t, const Eigen::Ref<const Vec>& x, const JointReference& ref, double dt) override;
  std::string name() const override { return "ct_pid"; }

 private:
  const ArmModel& model_;
  ArmWorkspace ws_;
  Vec2 kp_, ki_, kd_, integral_{Vec2::Zero()};
  Inversion inversion_;
};

}  // namespace flexarm
