#pragma once
/// @file Joint reference trajectories.
#include <array>

#include "flexarm/core/types.hpp"

namespace flexarm {

/// Desired joint positions, velocities and accelerations at one time [rad, rad/s, rad/s^2].
struct JointReference {
  Vec2 pos{Vec2::Zero()}, vel{Vec2::Zero()}, acc{Vec2::Zero()};
};

/// theta_d,i(t) = offset_i + amplitude_i sin(omega_i t); the paper's eq. (25) is amplitude 10 deg,
/// omega 0.05 rad/s on both joints (the paper's "10" must be degrees: 10 rad leaves the +-90 deg range).
struct SineTrajectory {
  std::array<double, 2> amplitude_deg{10.0, 10.0};  ///< [deg]
  std::array<double, 2> omega{0.05, 0.05};          ///< [rad/s]
  std::array<double, 2> offset_deg{0.0, 0.0};       ///< [deg]

  JointReference at(double t) const;
};

}  // namespace flexarm
