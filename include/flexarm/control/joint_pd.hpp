#pragma once
/// @file Joint PD: the simple loop of the main job's baseline.
#include "flexarm/core/types.hpp"
#include "flexarm/simulation/controller.hpp"

namespace flexarm {

/// Joint PD: tau = Kp (theta_d - theta) + Kd (thetadot_d - thetadot). The simple loop of the
/// foundation's main job; the paper's controllers come with their own headers.
class PDController final : public Controller {
 public:
  PDController(const Vec2& kp, const Vec2& kd) : kp_(kp), kd_(kd) {}
  Vec2 torque(double t, const Eigen::Ref<const Vec>& x, const JointReference& ref, double dt) override;
  std::string name() const override { return "pd"; }

 private:
  Vec2 kp_, kd_;
};

}  // namespace flexarm
