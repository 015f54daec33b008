#include "flexarm/schema/problem_setup.hpp"

#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "flexarm/schema/controller_registry.hpp"
#include "schema/controller_support.hpp"

namespace flexarm {
namespace io::detail {

Vec2 v2(const std::array<double, 2>& a) { return Vec2(a[0], a[1]); }
Inversion inversion(const std::string& s) { return s == "rigid" ? Inversion::kRigid : Inversion::kJointRows; }

Vec2 torque_limits(const ArmModel& model) {
  return Vec2(model.params().actuators.torque_limit(0), model.params().actuators.torque_limit(1));
}

/// The DARE design or an InputError naming the key.
ArmLqr checked_design(const Problem& p, const ArmModel& model, const LqrWeights& w, bool hold_integrated,
                      const char* key) {
  ArmLqr d = design_arm_lqr(model, model.nominal_inertia(), linearization_point(p, model), w,
                            p.simulation.control_period, hold_integrated);
  if (!d.ok())
    throw InputError(fmt::format("{}: {}: the DARE of the arm's sampled linearisation has no stabilising solution "
                                 "({}: {})",
                                 p.source, key, to_string(d.status), d.message));
  return d;
}

std::unique_ptr<StateEstimator> estimator(const Problem& p, const ArmModel& model, const ArmLqr& d,
                                          const Vec2& extra_torque_std, bool true_state) {
  SensorSpec spec = p.sensors;
  if (true_state) spec.estimator = "ideal";
  try {
    return std::make_unique<StateEstimator>(model, spec, d.sampled.Ad, d.sampled.Bd, d.x_lin, d.weights.x_scale,
                                            torque_limits(model), d.T, p.seed ^ 0x5e45a7e5ULL, extra_torque_std);
  } catch (const InputError& e) {
    throw InputError(fmt::format("{}: {}", p.source, e.what()));
  }
}

/// The distinct payloads of the schedule (the nominal first).
std::vector<PayloadParams> schedule_payloads(const Problem& p) {
  std::vector<PayloadParams> out{p.schedule().at(0.0)};
  for (const auto& s : p.payload_schedule) {
    bool seen = false;
    for (const auto& o : out) seen = seen || (o.mass == s.payload.mass && o.inertia == s.payload.inertia);
    if (!seen) out.push_back(s.payload);
  }
  return out;
}

}  // namespace io::detail

using namespace io::detail;

Vec linearization_point(const Problem& p, const ArmModel& model) {
  Vec q = Vec::Zero(model.nq());
  q.head(2) = p.reference()->at(0.0).pos;
  return q;
}

LqrWeights lqr_weights(const Problem& p, const ArmModel& model) {
  const auto& l = p.controllers.lqr;
  if (l.weights == "paper") return paper_weights(model, l.scales);
  LqrWeights w = vibration_weights(model, l.scales);
  if (l.weights == "matrices") {
    w.Q = l.Q;
    w.R = l.R;
  }
  return w;
}

Mat rl_modal_initial_gain(const Problem& p, const ArmModel& model) {
  const int n = model.nq();
  if (p.controllers.rl_modal.K0 == "paper")
    return checked_design(p, model, paper_weights(model, p.controllers.lqr.scales), true, "controllers.rl_modal.K0").K;
  if (p.controllers.rl_modal.K0 == "lqr")  // the nominal design of controllers.lqr: learning = adapting
    return checked_design(p, model, lqr_weights(p, model), true, "controllers.rl_modal.K0").K;
  Mat K = Mat::Zero(2, 2 * n);
  for (int i = 0; i < 2; ++i) {
    K(i, i) = p.controllers.pd.kp[static_cast<size_t>(i)];
    K(i, n + i) = p.controllers.pd.kd[static_cast<size_t>(i)];
  }
  return K;
}

std::unique_ptr<Controller> make_controller(const std::string& name, const Problem& p, const ArmModel& model) {
  if (name == "none") return std::make_unique<TorqueProfile>(std::vector<double>{}, std::vector<Vec2>{});
  const ControllerKind* kind = find_controller_kind(name);
  if (kind && p.controllers.defines(name)) return kind->make(p, model);
  std::string defined;
  for (const auto& d : p.controllers.defined()) defined += d + ", ";
  throw InputError(fmt::format("{}: controller '{}' is not defined under 'controllers' (defined: {}none)", p.source,
                               name, defined));
}

const ArmModel& design_model(const Problem& p, const ArmModel& plant, std::optional<ArmModel>& storage) {
  if (!p.controller_model) return plant;
  return storage.emplace(*p.controller_model);
}

SimulationSetup simulation_setup(const Problem& p, const ArmModel& model) {
  const int n = model.nq();
  SimulationSetup setup;
  setup.options = p.simulation;
  if (auto why = setup.options.invalid_reason(); !why.empty()) throw InputError("simulation." + why);
  setup.payload = p.schedule();
  setup.trajectory = p.reference();
  if (p.excitation.active()) {
    auto exc = std::make_shared<const Excitation>(p.excitation, p.simulation.control_period, p.simulation.t_end);
    if (p.excitation.on == ExcitationTarget::kTorque)
      setup.torque_excitation = exc;
    else
      setup.trajectory = std::make_shared<ExcitedReference>(setup.trajectory, exc);
  }
  setup.x0 = Vec::Zero(2 * n);
  // A move starts from rest at its start point unless the file says where the arm starts.
  if (const auto move = setup.trajectory->move(); move && p.q0.empty()) setup.x0.head<2>() = move->from;
  if (!p.q0.empty()) setup.x0.head(n) = Eigen::Map<const Vec>(p.q0.data(), n);
  if (!p.qdot0.empty()) setup.x0.tail(n) = Eigen::Map<const Vec>(p.qdot0.data(), n);
  return setup;
}

}  // namespace flexarm
