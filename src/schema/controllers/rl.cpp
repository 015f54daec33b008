// controllers.rl of a problem file: the paper's online actor–critic on the joint errors. Listed in
// src/schema/controller_registry.cpp.
#include <cmath>

#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "flexarm/control/actor_critic.hpp"
#include "schema/controller_support.hpp"

namespace flexarm::io::detail {
namespace {

void read(const YamlReader& s, Problem& p) {
  auto& c = p.controllers;
  s.expect_map({"inversion", "period", "Q", "R", "discount_rate", "evaluation", "window", "gradient_gain", "K0", "probing_std",
                "max_iterations", "converge_tol"});
  auto& l = c.rl;
  if (s.has("Q")) {
    const auto q = s.get_doubles("Q", 4);
    for (size_t i = 0; i < 4; ++i) {
      if (!(q[i] >= 0)) s.child("Q").item(i).fail(fmt::format("must be >= 0, got {}", q[i]));
      l.Q[i] = q[i];
    }
  }
  l.R = pair_with(s, "R", l.R, true);
  l.inversion = read_inversion(s, l.inversion);
  l.period = positive(s, "period", l.period);
  l.converge_tol = non_negative(s, "converge_tol", l.converge_tol);
  l.discount_rate = non_negative(s, "discount_rate", l.discount_rate);
  l.evaluation = s.get_string("evaluation", l.evaluation);
  if (l.evaluation != "least_squares" && l.evaluation != "gradient")
    s.child("evaluation").fail(fmt::format("must be 'least_squares' or 'gradient', got '{}'", l.evaluation));
  l.window = s.get_integer("window", l.window);
  if (l.window < 10) s.child("window").fail(fmt::format("must be >= 10 (the critic has 10 weights), got {}", l.window));
  l.gradient_gain = positive(s, "gradient_gain", l.gradient_gain);
  if (s.has("K0")) {
    const YamlReader k = s.child("K0");
    k.expect_map({"kp", "kd"});
    l.K0_kp = pair_with(k, "kp", l.K0_kp, false);
    l.K0_kd = pair_with(k, "kd", l.K0_kd, false);
  }
  l.probing_std = non_negative(s, "probing_std", l.probing_std);
  l.max_iterations = s.get_integer("max_iterations", l.max_iterations);
  if (l.max_iterations < 0) s.child("max_iterations").fail(fmt::format("must be >= 0, got {}", l.max_iterations));
  // The rest needs the sampled error model: K0 must stabilise it, the period must fit the hold.
  const std::string why = invalid_reason(rl_options(l, p.seed), p.simulation.control_period);
  if (!why.empty()) s.fail(why);
}

YAML::Node write(const Problem& p) {
  const auto& c = p.controllers;
  YAML::Node rl;
  rl["inversion"] = c.rl.inversion;
  rl["period"] = c.rl.period;
  rl["converge_tol"] = c.rl.converge_tol;
  rl["Q"] = seq(c.rl.Q);
  rl["R"] = seq(c.rl.R);
  rl["discount_rate"] = c.rl.discount_rate;
  rl["evaluation"] = c.rl.evaluation;
  rl["window"] = c.rl.window;
  rl["gradient_gain"] = c.rl.gradient_gain;
  rl["K0"]["kp"] = seq(c.rl.K0_kp);
  rl["K0"]["kd"] = seq(c.rl.K0_kd);
  rl["probing_std"] = c.rl.probing_std;
  rl["max_iterations"] = c.rl.max_iterations;
  return rl;
}

std::unique_ptr<Controller> make(const Problem& p, const ArmModel& model) {
  const auto& c = p.controllers;
  return std::make_unique<ActorCriticRL>(model, rl_options(c.rl, p.seed), p.simulation.control_period);
}

void collect(const Controller& controller, ControllerRun& run) {
  const auto* rl = dynamic_cast<const ActorCriticRL*>(&controller);
  if (!rl) return;
  run.updates = rl->updates();
  warn_if_nothing_accepted(run);
}

}  // namespace

ControllerKind rl_kind() {
  return {"rl", "the paper's online actor–critic on the joint errors", true, read, write, make, collect};
}

}  // namespace flexarm::io::detail
