#include "flexarm/control/computed_torque.hpp"

namespace flexarm {

ComputedTorquePID::ComputedTorquePID(const ArmModel& model, const Vec2& kp, const Vec2& ki, const Vec2& kd,
                                     Inversion inversion)
    : model_(model), ws_(model), kp_(kp), ki_(ki), kd_(kd), inversion_(inversion) {}

Vec2 ComputedTorquePID::torque(double /*t*/, const Eigen::Ref<const Vec>& x, const JointReference& ref, double dt) {
  const int n = model_.nq();
  const auto q = x.head(n), qd = x.tail(n);
  const Vec2 e = ref.pos - q.head(2), ed = ref.vel - qd.head(2);
  integral_ += dt * e;
  const Vec2 v = ref.acc + kp_.cwiseProduct(e) + ki_.cwiseProduct(integral_) + kd_.cwiseProduct(ed);
  const auto js = inverse_model(inversion_, model_, model_.nominal_inertia(), q, qd, ws_);
  return js.M * v + js.N;
}

}  // namespace flexarm
