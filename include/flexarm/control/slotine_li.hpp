#pragma once
/// @file Slotine–Li direct adaptive control (the paper's eqs. (4)-(7)) on the payload parameters.
///
/// With e = theta_d - theta, Lambda > 0:  qdot_r = thetadot_d + Lambda e,  qdd_r = thetadd_d + Lambda edot,
/// s = edot + Lambda e  (= qdot_r - thetadot), and
///   tau = B0(q) qdd_r + C0(q, qd) qdot_r + Y(q, qd, qdot_r, qdd_r) a_hat + K_D s,   a_hat' = Gamma Y^T s.
/// The regressor is that of the rigid-link joint dynamics (deflections set to zero), in which the tip
/// payload enters linearly: the arm's inertia data are affine in (m_p, J_p) (every payload term of
/// ArmModel::inertia_terms is), so B_tt = B0 + m_p B_m + J_p B_J and C likewise, and
///   Y = [B_m qdd_r + C_m qdot_r,  B_J qdd_r + C_J qdot_r],
/// obtained exactly as differences of the model's inertia data for unit payloads. For a rigid plant,
/// V = 1/2 s^T B s + 1/2 a~^T Gamma^-1 a~ has V' = -s^T K_D s <= 0.
/// Gains are acceleration-level: K_D = kd M(q0), with M the joint-space inertia at the start (nominal
/// payload); the paper's "Kp = Kd = 50" is lambda = 1, kd = 50 (then K_D s = kd M (edot + e)).
#include "flexarm/simulation/controller.hpp"
#include "flexarm/model/arm_dynamics.hpp"

namespace flexarm {

class SlotineLiAdaptive final : public Controller {
 public:
  /// gamma: adaptation gains for (mass, inertia) [kg^2 / (N m s ...)]: 0 freezes that estimate.
  SlotineLiAdaptive(const ArmModel& model, const Vec2& lambda, const Vec2& kd, const Vec2& gamma);
  void reset() override;
  Vec2 torque(double t, const Eigen::Ref<const Vec>& x, const JointReference& ref, double dt) override;
  std::vector<std::string> internal_names() const override { return {"mass_hat", "inertia_hat", "s1", "s2"}; }
  void internals(std::vector<double>& out) const override;
  std::string name() const override { return "adaptive"; }

  const Vec2& estimate() const { return a_hat_; }
  /// The regressor at (q, qd) for (qdot_r, qdd_r), 2 x 2 (columns: mass, inertia), and the known part.
  void regressor(const Eigen::Ref<const Vec>& q, const Eigen::Ref<const Vec>& qd, const Vec2& qdr, const Vec2& qddr,
                 Mat2& Y, Vec2& known) const;

 private:
  const ArmModel& model_;
  InertiaTerms base_, unit_mass_, unit_inertia_;
  Vec2 lambda_, gamma_;
  Mat2 KD_;
  Vec2 a_hat_, s_{Vec2::Zero()};
};

}  // namespace flexarm
