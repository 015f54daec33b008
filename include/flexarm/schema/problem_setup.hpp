#pragma once
/// @file What a problem file sets up for a simulation: the controller named in it, built from its spec
/// (model-dependent checks included), and the simulation setup (options, payload schedule, reference,
/// initial state). Shared by `flexarm simulate`/`run` and every job that simulates a problem (tuning).
#include <memory>
#include <optional>
#include <string>

#include "flexarm/simulation/controller.hpp"
#include "flexarm/schema/problem.hpp"
#include "flexarm/model/arm_model.hpp"
#include "flexarm/simulation/simulator.hpp"

namespace flexarm {

/// The controller `name` (pd, ct_pid, adaptive, rl, lqr, rl_modal, none) of the problem, designed on
/// `model` — the design model (design_model()), which must outlive the controller.
/// @throws InputError when it is not defined in the problem or its spec does not fit the model.
std::unique_ptr<Controller> make_controller(const std::string& name, const Problem& problem, const ArmModel& model);

/// The model the controllers are designed on: `plant` itself, or the model of problem.controller_model
/// (built into `storage`, which must outlive the controllers).
const ArmModel& design_model(const Problem& problem, const ArmModel& plant, std::optional<ArmModel>& storage);

/// Where the modal controllers linearise the arm: at rest at the reference's start, zero deflections.
Vec linearization_point(const Problem& problem, const ArmModel& model);
/// The cost of controllers.lqr (its defaults when the problem has none): also the one rl_modal learns.
LqrWeights lqr_weights(const Problem& problem, const ArmModel& model);
/// controllers.rl_modal.K0 as a 2 x 2nq gain.
Mat rl_modal_initial_gain(const Problem& problem, const ArmModel& model);

/// The problem's simulation setup (options validated, payload schedule, reference, x0 from
/// initial_state). @throws InputError naming the key of an invalid option.
SimulationSetup simulation_setup(const Problem& problem, const ArmModel& model);

}  // namespace flexarm
