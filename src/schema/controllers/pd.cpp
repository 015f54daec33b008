// controllers.pd of a problem file: joint PD on the joint angles. Listed in src/schema/controller_registry.cpp.
#include <cmath>

#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "flexarm/control/joint_pd.hpp"
#include "schema/controller_support.hpp"

namespace flexarm::io::detail {
namespace {

void read(const YamlReader& s, Problem& p) {
  auto& g = p.controllers.pd;
  s.expect_map({"kp", "kd"});
  read_gain_pairs(s, {{"kp", &g.kp, false}, {"kd", &g.kd, false}});
}

YAML::Node write(const Problem& p) {
  const auto& g = p.controllers.pd;
  return gain_pairs_node({{"kp", &g.kp}, {"kd", &g.kd}});
}

std::unique_ptr<Controller> make(const Problem& p, const ArmModel& /*model*/) {
  const auto& c = p.controllers;
  return std::make_unique<PDController>(v2(c.pd.kp), v2(c.pd.kd));
}

}  // namespace

ControllerKind pd_kind() {
  return {"pd", "joint PD on the joint angles", true, read, write, make, nullptr};
}

}  // namespace flexarm::io::detail
