// controllers.lqr of a problem file: sampled-data LQR on the modal state, with the sensors' estimator.
// Listed in src/schema/controller_registry.cpp.
#include <cmath>

#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "flexarm/control/modal_lqr.hpp"
#include "schema/controller_support.hpp"

namespace flexarm::io::detail {
namespace {

void read(const YamlReader& s, Problem& p) {
  auto& c = p.controllers;
  s.expect_map({"weights", "scales", "Q", "R"});
  auto& l = c.lqr;
  l.weights = s.get_string("weights", s.has("Q") ? "matrices" : l.weights);
  if (l.weights != "vibration" && l.weights != "paper" && l.weights != "matrices")
    s.child("weights").fail(fmt::format("must be 'vibration', 'paper' or 'matrices', got '{}'", l.weights));
  if (s.has("scales")) {
    const YamlReader k = s.child("scales");
    k.expect_map({"joint_angle_deg", "joint_rate", "tip_deflection", "tip_rate", "torque_fraction"});
    l.scales.joint_angle = positive(k, "joint_angle_deg", l.scales.joint_angle * 180.0 / M_PI) * M_PI / 180.0;
    l.scales.joint_rate = positive(k, "joint_rate", l.scales.joint_rate);
    l.scales.tip_deflection = positive(k, "tip_deflection", l.scales.tip_deflection);
    l.scales.tip_rate = positive(k, "tip_rate", l.scales.tip_rate);
    l.scales.torque_fraction = positive(k, "torque_fraction", l.scales.torque_fraction);
  }
  if (l.weights == "matrices") {
    const long nq = 2 + p.plant.links[0].modes + p.plant.links[1].modes;
    if (!s.has("Q") || !s.has("R")) s.fail("weights: matrices needs both Q and R");
    l.Q = read_weight(s, "Q", 2 * nq, false);
    l.R = read_weight(s, "R", 2, true);
  } else if (s.has("Q") || s.has("R")) {
    s.child(s.has("Q") ? "Q" : "R").fail(fmt::format("is only read with weights: matrices (weights is '{}')", l.weights));
  }
}

YAML::Node write(const Problem& p) {
  const auto& c = p.controllers;
  YAML::Node l;
  l["weights"] = c.lqr.weights;
  const auto& k = c.lqr.scales;
  l["scales"]["joint_angle_deg"] = k.joint_angle * 180.0 / M_PI;
  l["scales"]["joint_rate"] = k.joint_rate;
  l["scales"]["tip_deflection"] = k.tip_deflection;
  l["scales"]["tip_rate"] = k.tip_rate;
  l["scales"]["torque_fraction"] = k.torque_fraction;
  if (c.lqr.weights == "matrices") {
    l["Q"] = rows(c.lqr.Q);
    l["R"] = rows(c.lqr.R);
  }
  return l;
}

std::unique_ptr<Controller> make(const Problem& p, const ArmModel& model) {
  ArmLqr d = checked_design(p, model, lqr_weights(p, model), true, "controllers.lqr");
  auto est = estimator(p, model, d, Vec2::Zero());
  auto lqr = std::make_unique<ModalLqr>(model, d, std::move(est));
  for (const auto& payload : schedule_payloads(p)) {
    const ArmLqr truth = sample_arm(model, model.inertia_terms(payload), d.x_lin.head(model.nq()), d.weights, d.T);
    lqr->payload_stability.push_back(
        {payload.mass, closed_loop_radius(truth.sampled.Ad, truth.sampled.Bd, d.K, lqr->estimator())});
  }
  return lqr;
}

void collect(const Controller& controller, ControllerRun& run) {
  const auto* l = dynamic_cast<const ModalLqr*>(&controller);
  if (!l) return;
  run.gain = l->design().K;
  auto j = modal_design(l->design(), l->estimator());
  j["payload_stability"] = nlohmann::json::array();
  for (const auto& s : l->payload_stability) {
    j["payload_stability"].push_back({{"payload_mass", s.mass}, {"spectral_radius", json_number(s.radius)}});
    if (!(s.radius < 1.0))
      run.warnings.push_back(fmt::format(
          "the design (at the nominal payload{}) is unstable on the linearised arm with a {} kg payload: spectral "
          "radius {:.9f}",
          l->estimator().ideal() ? "" : ", Kalman filter included", s.mass, s.radius));
    if (!(s.radius < 1.0)) run.notes.push_back(fmt::format("unstable at {:g} kg", s.mass));
  }
  run.design_json = j.dump(2) + "\n";
}

}  // namespace

ControllerKind lqr_kind() {
  return {"lqr", "sampled-data LQR on the modal state, with the sensors' estimator", true, read, write, make, collect,
          1.0};
}

}  // namespace flexarm::io::detail
