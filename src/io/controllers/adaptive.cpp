// controllers.adaptive of a problem file: Slotine–Li direct adaptive control of the payload. Listed in
// src/io/controller_registry.cpp.
#include <cmath>

#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "flexarm/control/slotine_li.hpp"
#include "io/controller_support.hpp"

namespace flexarm::io::detail {
namespace {

void read(const YamlReader& s, Problem& p) {
  auto& c = p.controllers;
  s.expect_map({"lambda", "kd", "gamma"});
  c.adaptive.lambda = pair_with(s, "lambda", c.adaptive.lambda, true);
  c.adaptive.kd = pair_with(s, "kd", c.adaptive.kd, true);
  c.adaptive.gamma = pair_with(s, "gamma", c.adaptive.gamma, false);
}

YAML::Node write(const Problem& p) {
  const auto& c = p.controllers;
  YAML::Node node;
  node["lambda"] = seq(c.adaptive.lambda);
  node["kd"] = seq(c.adaptive.kd);
  node["gamma"] = seq(c.adaptive.gamma);
  return node;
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
