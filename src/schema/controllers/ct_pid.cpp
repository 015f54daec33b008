// controllers.ct_pid of a problem file: feedback-linearisation (computed-torque) PID. Listed in
// src/schema/controller_registry.cpp.
#include <cmath>

#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "flexarm/control/computed_torque.hpp"
#include "schema/controller_support.hpp"

namespace flexarm::io::detail {
namespace {

void read(const YamlReader& s, Problem& p) {
  auto& c = p.controllers;
  s.expect_map({"kp", "ki", "kd", "inversion"});
  c.ct_pid.inversion = read_inversion(s, c.ct_pid.inversion);
  read_gain_pairs(s, {{"kp", &c.ct_pid.kp, true}, {"ki", &c.ct_pid.ki, false}, {"kd", &c.ct_pid.kd, true}});
  // Routh: s^3 + kd s^2 + kp s + ki is stable iff kd kp > ki.
  for (size_t i = 0; i < 2; ++i)
    if (!(c.ct_pid.kd[i] * c.ct_pid.kp[i] > c.ct_pid.ki[i]))
      s.child("ki").item(i).fail(fmt::format("must be < kp kd = {} for a stable error dynamics, got {}",
                                             c.ct_pid.kd[i] * c.ct_pid.kp[i], c.ct_pid.ki[i]));
}

YAML::Node write(const Problem& p) {
  const auto& g = p.controllers.ct_pid;
  YAML::Node node = gain_pairs_node({{"kp", &g.kp}, {"ki", &g.ki}, {"kd", &g.kd}});
  node["inversion"] = g.inversion;
  return node;
}

std::unique_ptr<Controller> make(const Problem& p, const ArmModel& model) {
  const auto& c = p.controllers;
  return std::make_unique<ComputedTorquePID>(model, v2(c.ct_pid.kp), v2(c.ct_pid.ki), v2(c.ct_pid.kd),
                                               inversion(c.ct_pid.inversion));
}

}  // namespace

ControllerKind ct_pid_kind() {
  return {"ct_pid", "feedback-linearisation (computed-torque) PID", true, read, write, make, nullptr};
}

}  // namespace flexarm::io::detail
