#pragma once
/// @file Joint reference trajectories.
#include <array>
#include <optional>
#include <string>

#include "flexarm/core/types.hpp"

namespace flexarm {

/// Desired joint positions, velocities and accelerations at one time [rad, rad/s, rad/s^2].
struct JointReference {
  Vec2 pos{Vec2::Zero()}, vel{Vec2::Zero()}, acc{Vec2::Zero()};
};

/// What a point-to-point move is, in joint space (the step-response metrics read it).
struct JointMove {
  Vec2 from{Vec2::Zero()}, to{Vec2::Zero()};  ///< [rad]
  double t_start{0.0}, duration{0.0};         ///< [s]; duration 0: a step
};

/// A joint reference over time.
class ReferenceTrajectory {
 public:
  virtual ~ReferenceTrajectory() = default;
  virtual JointReference at(double t) const = 0;
  /// The move, for a point-to-point reference; nullopt for a tracking reference (sines).
  virtual std::optional<JointMove> move() const { return std::nullopt; }
};

/// The quintic blend s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ on τ ∈ [0, 1] and its first two derivatives in τ: zero
/// velocity and acceleration at both ends; peak ṡ = 15/8, peak |s̈| = 10/√3.
std::array<double, 3> quintic_blend(double tau);

/// A joint move from `from_deg` to `to_deg`: held until t_start, the quintic blend over `duration`, held
/// after. duration 0 is a step at t_start (the position jumps; velocity and acceleration are 0).
struct JointMoveTrajectory final : ReferenceTrajectory {
  std::array<double, 2> from_deg{0.0, 0.0}, to_deg{10.0, 10.0};  ///< [deg]
  double t_start{1.0}, duration{2.0};                           ///< [s]

  JointReference at(double t) const override;
  std::optional<JointMove> move() const override;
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

/// The rigid inverse kinematics of the tip path p(t) (with ṗ, p̈): the joint reference of the formulas
/// above. Out-of-reach points are clamped to the boundary (check() says where).
JointReference tip_inverse_kinematics(const Vec2& p, const Vec2& pd, const Vec2& pdd, double l1, double l2, bool elbow_up);

/// A straight tip move from `from` to `to` [m] with the quintic blend over `duration` from t_start
/// (duration 0: a step), turned into joint references by tip_inverse_kinematics.
struct TipMoveTrajectory final : ReferenceTrajectory {
  double l1{0.5}, l2{0.5};
  std::array<double, 2> from{0.6, 0.2}, to{0.5, 0.4};  ///< [m]
  double t_start{1.0}, duration{2.0};                 ///< [s]
  bool elbow_up{false};

  JointReference at(double t) const override;
  std::optional<JointMove> move() const override;
  /// As TipSineTrajectory::check, along the straight path.
  std::string check(double dt, const std::array<double, 2>& joint_limits_deg) const;
};

}  // namespace flexarm
