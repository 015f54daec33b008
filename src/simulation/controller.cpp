#include "flexarm/simulation/controller.hpp"

#include <algorithm>

#include "flexarm/core/error.hpp"

namespace flexarm {

TorqueProfile::TorqueProfile(std::vector<double> times, std::vector<Vec2> torques)
    : times_(std::move(times)), torques_(std::move(torques)) {
  FLEXARM_CHECK(times_.size() == torques_.size(), "torque profile size mismatch");
  FLEXARM_CHECK(std::is_sorted(times_.begin(), times_.end()), "torque profile times must be sorted");
}

Vec2 TorqueProfile::torque(double t, const Eigen::Ref<const Vec>& /*x*/, const JointReference& /*ref*/,
                           double /*dt*/) {
  // Last row whose time is <= t (with a tolerance of round-off in the sample times).
  const auto it = std::upper_bound(times_.begin(), times_.end(), t + 1e-12 * (1.0 + std::abs(t)));
  if (it == times_.begin()) return Vec2::Zero();
  return torques_[static_cast<size_t>(it - times_.begin() - 1)];
}

}  // namespace flexarm
