#include "flexarm/control/joint_pd.hpp"

namespace flexarm {

Vec2 PDController::torque(double /*t*/, const Eigen::Ref<const Vec>& x, const JointReference& ref, double /*dt*/) {
  const auto nq = x.size() / 2;
  const Vec2 e(ref.pos(0) - x(0), ref.pos(1) - x(1));
  const Vec2 ed(ref.vel(0) - x(nq), ref.vel(1) - x(nq + 1));
  return kp_.cwiseProduct(e) + kd_.cwiseProduct(ed);
}

}  // namespace flexarm
