#pragma once
/// @file Recording the TLFM's joint error dynamics for the learners: the arm is simulated under the RL
/// controller's feedback-linearising inner loop (its model with the nominal payload) and the outer loop
/// frozen at K0 plus probing, u = -K0 x + n; every RL period gives a sample (x_k, u_k, x_{k+1}) of
/// x = [e1, e2, de1, de2]. With a payload mismatch or flexible links the samples are not those of
/// the double integrator the inner loop is designed to produce: that is what the learners face.
#include "flexarm/control/actor_critic.hpp"
#include "flexarm/simulation/simulator.hpp"

namespace flexarm {

struct ErrorDynamicsRecord {
  SimulationResult simulation;  ///< its status says whether the record is complete
  Mat X, U, Xn;                 ///< columns x_k, u_k, x_{k+1}
};

/// options.learn and options.record are overridden (false, true).
ErrorDynamicsRecord record_error_dynamics(const ArmModel& model, const SimulationSetup& setup,
                                          ActorCriticOptions options);

}  // namespace flexarm
