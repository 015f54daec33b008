#include "flexarm/simulation/trajectory.hpp"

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

JointReference tip_inverse_kinematics(const Vec2& p, const Vec2& pd, const Vec2& pdd, double l1, double l2, bool elbow_up) {
  JointReference r;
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

JointReference TipSineTrajectory::at(double t) const {
  Vec2 p, pd, pdd;
  for (int i = 0; i < 2; ++i) {
    const auto k = static_cast<size_t>(i);
    p(i) = center[k] + amplitude[k] * std::sin(omega * t);
    pd(i) = amplitude[k] * omega * std::cos(omega * t);
    pdd(i) = -amplitude[k] * omega * omega * std::sin(omega * t);
  }
  return tip_inverse_kinematics(p, pd, pdd, l1, l2, elbow_up);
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

namespace flexarm {
namespace {

/// The blend of a move at t: s, ds/dt, d2s/dt2 (a step when duration is 0).
std::array<double, 3> blend_at(double t, double t_start, double duration) {
  if (t < t_start) return {0.0, 0.0, 0.0};
  if (duration <= 0.0 || t >= t_start + duration) return {1.0, 0.0, 0.0};
  const auto b = quintic_blend((t - t_start) / duration);
  return {b[0], b[1] / duration, b[2] / (duration * duration)};
}

Vec2 pair(const std::array<double, 2>& a) { return Vec2(a[0], a[1]); }

}  // namespace

std::array<double, 3> quintic_blend(double tau) {
  const double t2 = tau * tau, t3 = t2 * tau;
  return {t3 * (10.0 - 15.0 * tau + 6.0 * t2), 30.0 * t2 * (1.0 - 2.0 * tau + t2), 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * t2)};
}

JointReference JointMoveTrajectory::at(double t) const {
  const auto [s, sd, sdd] = blend_at(t, t_start, duration);
  const Vec2 a = pair(from_deg) * (M_PI / 180.0), d = (pair(to_deg) - pair(from_deg)) * (M_PI / 180.0);
  JointReference r;
  r.pos = a + s * d;
  r.vel = sd * d;
  r.acc = sdd * d;
  return r;
}

std::optional<JointMove> JointMoveTrajectory::move() const {
  return JointMove{pair(from_deg) * (M_PI / 180.0), pair(to_deg) * (M_PI / 180.0), t_start, duration};
}

JointReference TipMoveTrajectory::at(double t) const {
  const auto [s, sd, sdd] = blend_at(t, t_start, duration);
  const Vec2 d = pair(to) - pair(from);
  return tip_inverse_kinematics(pair(from) + s * d, sd * d, sdd * d, l1, l2, elbow_up);
}

std::optional<JointMove> TipMoveTrajectory::move() const {
  return JointMove{at(t_start - 1.0).pos, at(t_start + duration + 1.0).pos, t_start, duration};
}

std::string TipMoveTrajectory::check(double dt, const std::array<double, 2>& limits) const {
  const long n = std::max(1L, static_cast<long>(std::ceil(std::max(duration, dt) / dt)));
  for (long k = 0; k <= n; ++k) {
    const double s = static_cast<double>(k) / static_cast<double>(n);
    const Vec2 p = pair(from) + s * (pair(to) - pair(from));
    const double c2 = (p.squaredNorm() - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
    if (std::abs(c2) > 1.0)
      return fmt::format("tip point ({:.4f}, {:.4f}) m on the move is out of reach (|l1 - l2| <= r <= l1 + l2)", p(0), p(1));
    if (1.0 - std::abs(c2) < 1e-6)
      return fmt::format("tip point ({:.4f}, {:.4f}) m on the move is at the straight-arm singularity", p(0), p(1));
    const auto r = tip_inverse_kinematics(p, Vec2::Zero(), Vec2::Zero(), l1, l2, elbow_up);
    for (int i = 0; i < 2; ++i)
      if (std::abs(r.pos(i)) * 180.0 / M_PI > limits[static_cast<size_t>(i)])
        return fmt::format("joint {} reference {:.2f} deg at tip point ({:.4f}, {:.4f}) m exceeds its limit of {} deg", i + 1,
                           r.pos(i) * 180.0 / M_PI, p(0), p(1), limits[static_cast<size_t>(i)]);
  }
  return {};
}

}  // namespace flexarm
