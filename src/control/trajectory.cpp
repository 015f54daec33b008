#include "flexarm/control/trajectory.hpp"

#include <cmath>

namespace flexarm {

JointReference SineTrajectory::at(double t) const {
  JointReference r;
  for (int i = 0; i < 2; ++i) {
    const auto k = static_cast<size_t>(i);
    const double a = amplitude_deg[k] * M_PI / 180.0, w = omega[k];
    r.pos(i) = offset_deg[k] * M_PI / 180.0 + a * std::sin(w * t);
    r.vel(i) = a * w * std::cos(w * t);
    r.acc(i) = -a * w * w * std::sin(w * t);
  }
  return r;
}

}  // namespace flexarm
