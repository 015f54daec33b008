#pragma once
/// @file The closed loop of a simulation, linearised: the arm linearised at rest at the reference's
/// start (q = [θd(0); 0], q̇ = 0, the carried payload at t = 0) and sampled with a zero-order hold at the
/// control period, and the controller's torque map τ = τ0 + Kc (x − x0), linearised by central
/// differences from its reset state — so its integral, adaptation, learning and filter states are
/// frozen (a static map: exact for the state-feedback LQR, the linear part for the others) — or, for a
/// controller that has one (Controller::linear_compensator: the LQR through its Kalman filter), its exact
/// linear dynamics from its readings. What the
/// tuning's stability constraint and `flexarm linearize --controller` read.
#include "flexarm/simulation/controller.hpp"
#include "flexarm/model/arm_model.hpp"
#include "flexarm/simulation/simulator.hpp"

namespace flexarm {

struct SampledLoop {
  Vec x0;     ///< the expansion point [q; q̇]
  Vec2 tau0;  ///< the controller's torque there
  Mat A, B;   ///< the arm linearised at x0 (continuous)
  Mat Ad, Bd; ///< ZOH-sampled at T
  Mat Kc;     ///< 2 x 2nq: ∂τ/∂x of the controller (a static map; with a compensator its feedthrough D · measurement)
  double T{0.0};
  /// A controller with a state of its own (the Kalman filter): its exact linear dynamics from its
  /// readings instead of Kc.
  std::optional<LinearCompensator> compensator;
  /// The sampled closed loop's transition matrix: Ad + Bd Kc, or over [x; ξ] with the compensator.
  Mat closed() const;
};

SampledLoop sampled_loop(const ArmModel& model, const SimulationSetup& setup, Controller& controller);

}  // namespace flexarm
