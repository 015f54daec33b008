#pragma once
/// @file Physical parameters of the planar two-link flexible arm (SI units), as read from a problem file.
#include <array>
#include <string>
#include <vector>

namespace flexarm {

/// One flexible link: an Euler–Bernoulli beam clamped to its hub.
struct LinkParams {
  double length{0.5};           ///< l_i [m]
  double mass_per_length{0.2};  ///< rho_i [kg/m]
  double EI{1.0};               ///< flexural rigidity [N m^2]
  int modes{2};                 ///< assumed modes of this link (1..4)
};

/// Hub i sits at joint i; hub 2 rides on the tip of link 1.
struct HubParams {
  double mass{0.0};     ///< [kg] (hub 1's mass does not enter the planar dynamics)
  double inertia{0.1};  ///< rotational inertia about the joint axis [kg m^2], gear-reflected rotor included
  /// Inertia of the part of hub 2 that rotates with the tip of link 1 (motor 2's stator and clamp)
  /// [kg m^2]; hub 1's is fixed to the ground and does not matter.
  double stator_inertia{0.0};
};

/// Rigid tip body carried by link 2.
struct PayloadParams {
  double mass{0.1};        ///< [kg]
  double inertia{0.0005};  ///< about the tip [kg m^2]
};

/// Damping options (zero by default: the paper's model has none).
struct DampingParams {
  double modal_zeta{0.0};                    ///< modal damping ratio, same for every mode [-]
  std::array<double, 2> joint_viscous{0, 0};  ///< joint viscous friction [N m s/rad]
};

/// Drive data; the torque limit of joint i is gear_ratio * torque_constant * efficiency * max_current.
struct ActuatorParams {
  std::array<double, 2> gear_ratio{100.0, 50.0};         ///< [-]
  std::array<double, 2> torque_constant{0.119, 0.0234};  ///< [N m/A]
  std::array<double, 2> max_current{1.0, 1.0};           ///< [A]
  double efficiency{0.75};                               ///< [-]

  double torque_limit(int joint) const {
    const auto i = static_cast<size_t>(joint);
    return gear_ratio[i] * torque_constant[i] * efficiency * max_current[i];
  }
};

/// Which first-order expansion of the kinetic energy builds the inertia matrix (docs/MODEL.md,
/// "Inertia matrix: which expansion").
enum class InertiaExpansion {
  /// The first-order part of the kinetic energy with exact rotations (default): what the bodies'
  /// kinetic energy really is, to first order in the deflections.
  kConsistent,
  /// De Luca & Siciliano's closed form: the link-2 base frame R(θ1)·E1·R(θ2) with the linearised
  /// E1 = [1 −w′1e; w′1e 1] kept inside the positions. E1 is not a rotation; its missing −w′1e²/2
  /// terms add sx·sin θ2·w′1e·(l1 θ̇1 + ẇ1e)·ẇ′1e to the kinetic energy, first order in B.
  kDeLucaSiciliano,
};

/// The whole arm.
struct ArmParams {
  std::array<LinkParams, 2> links{};
  std::array<HubParams, 2> hubs{HubParams{0.0, 0.1}, HubParams{1.0, 0.1}};
  PayloadParams payload{};  ///< nominal tip body: used for the mode shapes
  DampingParams damping{};
  ActuatorParams actuators{};
  std::array<double, 2> joint_limits_deg{90.0, 90.0};  ///< |theta_i| range [deg]
  InertiaExpansion inertia_expansion{InertiaExpansion::kConsistent};
};

/// "consistent" or "de_luca_siciliano" (the problem-file spelling).
const char* to_string(InertiaExpansion e);

}  // namespace flexarm
