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

#include <fmt/format.h>

namespace flexarm {

JointReference TipSineTrajectory::at(double t) const {
  JointReference r;
  Vec2 p, pd, pdd;
  for (int i = 0; i < 2; ++i) {
    const auto k = static_cast<size_t>(i);
    p(i) = center[k] + amplitude[k] * std::sin(omega * t);
    pd(i) = amplitude[k] * omega * std::cos(omega * t);
    pdd(i) = -amplitude[k] * omega * omega * std::sin(omega * t);
  }
  const double c2 = (p.squaredNorm() - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
  const double s2 = (elbow_up ? -1.0 : 1.0) * std::sqrt(std::max(0.0, 1.0 - c2 * c2));
  const double th2 = std::atan2(s2, c2);
  const double th1 = std::atan2(p(1), p(0)) - std::atan2(l2 * s2, l1 + l2 * c2);
  r.pos << th1, th2;
  const double c1 = std::cos(th1), s1 = std::sin(th1), c12 = std::cos(th1 + th2), s12 = std::sin(th1 + th2);
  Mat2 J;
  J << -l1 * s1 - l2 * s12, -l2 * s12, l1 * c1 + l2 * c12, l2 * c12;
  r.vel = J.partialPivLu().solve(pd);
  const double w1 = r.vel(0), w12 = r.vel(0) + r.vel(1);
  // Jdot thetadot
  const Vec2 Jd_td(-l1 * c1 * w1 * w1 - l2 * c12 * w12 * w12, -l1 * s1 * w1 * w1 - l2 * s12 * w12 * w12);
  r.acc = J.partialPivLu().solve(pdd - Jd_td);
  return r;
}

std::string TipSineTrajectory::check(double t_end, double dt, const std::array<double, 2>& limits) const {
  const long n = static_cast<long>(std::ceil(t_end / dt));
  for (long k = 0; k <= n; ++k) {
    const double t = std::min(static_cast<double>(k) * dt, t_end);
    const double x = center[0] + amplitude[0] * std::sin(omega * t);
    const double y = center[1] + amplitude[1] * std::sin(omega * t);
    const double c2 = (x * x + y * y - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
    if (std::abs(c2) > 1.0)
      return fmt::format("tip point ({:.4f}, {:.4f}) m at t = {:.4f} s is out of reach (|l1 - l2| <= r <= l1 + l2)", x,
                         y, t);
    if (1.0 - std::abs(c2) < 1e-6)
      return fmt::format("tip point ({:.4f}, {:.4f}) m at t = {:.4f} s is at the straight-arm singularity", x, y, t);
    const auto r = at(t);
    for (int i = 0; i < 2; ++i)
      if (std::abs(r.pos(i)) * 180.0 / M_PI > limits[static_cast<size_t>(i)])
        return fmt::format("joint {} reference {:.2f} deg at t = {:.4f} s exceeds its limit of {} deg", i + 1,
                           r.pos(i) * 180.0 / M_PI, t, limits[static_cast<size_t>(i)]);
  }
  return {};
}

}  // namespace flexarm
