#include "flexarm/io/problem_setup.hpp"

#include <fmt/format.h>

#include "flexarm/control/actor_critic.hpp"
#include "flexarm/control/computed_torque.hpp"
#include "flexarm/control/slotine_li.hpp"
#include "flexarm/core/error.hpp"

namespace flexarm {
namespace {

Vec2 v2(const std::array<double, 2>& a) { return Vec2(a[0], a[1]); }
Inversion inversion(const std::string& s) { return s == "rigid" ? Inversion::kRigid : Inversion::kJointRows; }

}  // namespace

std::unique_ptr<Controller> make_controller(const std::string& name, const Problem& p, const ArmModel& model) {
  const auto& c = p.controllers;
  if (name == "none") return std::make_unique<TorqueProfile>(std::vector<double>{}, std::vector<Vec2>{});
  if (name == "pd" && c.has_pd) return std::make_unique<PDController>(v2(c.pd.kp), v2(c.pd.kd));
  if (name == "ct_pid" && c.has_ct_pid)
    return std::make_unique<ComputedTorquePID>(model, v2(c.ct_pid.kp), v2(c.ct_pid.ki), v2(c.ct_pid.kd),
                                               inversion(c.ct_pid.inversion));
  if (name == "adaptive" && c.has_adaptive)
    return std::make_unique<SlotineLiAdaptive>(model, v2(c.adaptive.lambda), v2(c.adaptive.kd), v2(c.adaptive.gamma));
  if (name == "rl" && c.has_rl)
    return std::make_unique<ActorCriticRL>(model, rl_options(c.rl, p.seed), p.simulation.control_period);
  throw InputError(fmt::format("{}: controller '{}' is not defined under 'controllers' (defined: {}{}{}{}none)",
                               p.source, name, c.has_pd ? "pd, " : "", c.has_ct_pid ? "ct_pid, " : "",
                               c.has_adaptive ? "adaptive, " : "", c.has_rl ? "rl, " : ""));
}

SimulationSetup simulation_setup(const Problem& p, const ArmModel& model) {
  const int n = model.nq();
  SimulationSetup setup;
  setup.options = p.simulation;
  if (auto why = setup.options.invalid_reason(); !why.empty()) throw InputError("simulation." + why);
  setup.payload = p.schedule();
  setup.trajectory = p.reference();
  setup.x0 = Vec::Zero(2 * n);
  if (!p.q0.empty()) setup.x0.head(n) = Eigen::Map<const Vec>(p.q0.data(), n);
  if (!p.qdot0.empty()) setup.x0.tail(n) = Eigen::Map<const Vec>(p.qdot0.data(), n);
  return setup;
}

}  // namespace flexarm
