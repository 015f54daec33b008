#pragma once
/// @file What a tuning job weighs in one closed-loop run: the objective terms (integrals over the
/// simulator's log) and the constraint values (≤ 0 when satisfied). Definitions, units and the
/// integration rule are in docs/TUNING.md; every integral is the trapezoidal rule on the log's
/// output times.
#include <map>
#include <string>
#include <vector>

#include "flexarm/simulation/controller.hpp"
#include "flexarm/model/arm_model.hpp"
#include "flexarm/simulation/simulator.hpp"

namespace flexarm {

/// ise_joint, ise_joint_rate, ise_joint_accel, itae_joint, ise_tip, itae_tip, rms_tip_deflection,
/// effort, settling, and for a move reference overshoot, rise_time, settling_move, residual_vibration
/// (docs/TUNING.md).
const std::vector<std::string>& objective_term_names();
/// The terms that only a move reference (joint_move, tip_move) has.
bool is_move_term(const std::string& name);
/// peak_torque, joint_range, stability.
const std::vector<std::string>& constraint_names();

/// Every objective term of a run that reached t_end. `settling_band` is the |e| band [rad] of the
/// settling time after each payload step.
std::map<std::string, double> objective_terms(const SimulationResult& run, const ArmModel& model,
                                              const SimulationSetup& setup, double settling_band);

/// peak_torque = max_i max_t |τ_cmd,i| / limit_i − 1 and joint_range = max_i max_t |θ_i| / limit_i − 1.
std::map<std::string, double> run_constraints(const SimulationResult& run, const ArmModel& model);

/// Spectral radius of the sampled closed loop of simulation/sampled_loop.hpp, linearised at rest at the reference's start
/// (q = [θd(0); 0], q̇ = 0, the reference held there): the arm linearised and sampled with a zero-order
/// hold at the control period, the controller's torque map linearised by central differences from its
/// reset state (its integral, adaptation and learning states frozen). < 1: asymptotically stable.
double closed_loop_spectral_radius(const ArmModel& model, const SimulationSetup& setup, Controller& controller);

}  // namespace flexarm
