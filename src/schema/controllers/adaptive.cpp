// controllers.adaptive of a problem file: Slotine–Li direct adaptive control of the payload. Listed in
// src/schema/controller_registry.cpp.
#include <cmath>

#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "flexarm/control/slotine_li.hpp"
#include "schema/controller_support.hpp"

namespace flexarm::io::detail {
namespace {

void read(const YamlReader& s, Problem& p) {
  auto& g = p.controllers.adaptive;
  s.expect_map({"lambda", "kd", "gamma"});
  read_gain_pairs(s, {{"lambda", &g.lambda, true}, {"kd", &g.kd, true}, {"gamma", &g.gamma, false}});
}

YAML::Node write(const Problem& p) {
  const auto& g = p.controllers.adaptive;
  return gain_pairs_node({{"lambda", &g.lambda}, {"kd", &g.kd}, {"gamma", &g.gamma}});
}

std::unique_ptr<Controller> make(const Problem& p, const ArmModel& model) {
  const auto& c = p.controllers;
  return std::make_unique<SlotineLiAdaptive>(model, v2(c.adaptive.lambda), v2(c.adaptive.kd), v2(c.adaptive.gamma));
}

}  // namespace

ControllerKind adaptive_kind() {
  return {"adaptive", "Slotine–Li direct adaptive control of the payload", true, read, write, make, nullptr};
}

}  // namespace flexarm::io::detail
