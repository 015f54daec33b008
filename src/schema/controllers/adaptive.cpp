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

/// After each payload step, how far the estimate went toward the new mass by the next step (or the
/// end): below half of the step, a warning with the numbers and the note "estimate not tracking".
void collect(const Controller& /*controller*/, ControllerRun& run) {
  const auto& log = run.result.log;
  const auto t = log.values("t"), m = log.values("payload"), hat = log.values("mass_hat");
  if (hat.empty() || m.size() != hat.size()) return;
  bool noted = false;
  for (size_t k = 1; k < m.size(); ++k) {
    if (m[k] == m[k - 1]) continue;
    size_t e = k;
    while (e + 1 < m.size() && m[e + 1] == m[k]) ++e;
    const double step = m[k] - m[k - 1], moved = (hat[e] - hat[k - 1]) / step;
    if (moved >= 0.5) continue;
    run.warnings.push_back(fmt::format("the payload estimate followed {:.1f} % of the {:+.3g} kg step at {:.4g} s by {:.4g} "
                                       "s ({:.4g} kg against {:.4g} kg): the adaptation does not learn the payload here",
                                       100 * moved, step, t[k], t[e], hat[e], m[k]));
    if (!noted) run.notes.push_back("estimate not tracking");
    noted = true;
  }
}

}  // namespace

ControllerKind adaptive_kind() {
  return {"adaptive", "Slotine–Li direct adaptive control of the payload", true, read, write, make, collect};
}

}  // namespace flexarm::io::detail
