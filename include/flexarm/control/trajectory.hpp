#pragma once
/// @file Joint reference trajectories.
#include <array>

#include "flexarm/core/types.hpp"

namespace flexarm {

/// Desired joint positions, velocities and accelerations at one time [rad, rad/s, rad/s^2].
struct JointReference {
  Vec2 pos{Vec2::Zero()}, vel{Vec2::Zero()}, acc{Vec2::Zero()};
};

/// A joint reference over time.
class ReferenceTrajectory {
 public:
  virtual ~ReferenceTrajectory() = default;
  virtual JointReference at(double t) const = 0;
};

/// theta_d,i(t) = offset_i + amplitude_i sin(omega_i t); the paper's eq. (25) is amplitude 10 deg,
/// omega 0.05 rad/s on both joints (the paper's "10" must be degrees: 10 rad leaves the +-90 deg range).
struct SineTrajectory final : ReferenceTrajectory {
  std::array<double, 2> amplitude_deg{10.0, 10.0};  ///< [deg]
  std::array<double, 2> omega{0.05, 0.05};          ///< [rad/s]
  std::array<double, 2> offset_deg{0.0, 0.0};       ///< [deg]

  JointReference at(double t) const override;
};

/// A Cartesian tip trajectory p(t) = center + amplitude .* sin(omega t) turned into joint references by
/// the rigid inverse kinematics of the paper's eqs. (22)-(24) (link lengths l1, l2):
///   cos th2 = (x^2 + y^2 - l1^2 - l2^2) / (2 l1 l2),  th2 = atan2(+-sqrt(1 - cos^2), cos th2),
///   th1 = atan2(y, x) - atan2(l2 sin th2, l1 + l2 cos th2),
/// with thetadot = J^-1 pdot and thetadd = J^-1 (pdd - Jdot thetadot). elbow_up selects th2 < 0.
struct TipSineTrajectory final : ReferenceTrajectory {
  double l1{0.5}, l2{0.5};                  ///< [m]
  std::array<double, 2> center{0.6, 0.2};   ///< [m]
  std::array<double, 2> amplitude{0.05, 0.05};  ///< [m]
  double omega{0.05};                       ///< [rad/s]
  bool elbow_up{false};

  JointReference at(double t) const override;
  /// Empty if p(t) is reachable, away from the straight-arm singularity and inside the joint limits
  /// for all t in [0, t_end] (checked every `dt`); else the reason, naming the first bad time.
  std::string check(double t_end, double dt, const std::array<double, 2>& joint_limits_deg) const;
};

}  // namespace flexarm
