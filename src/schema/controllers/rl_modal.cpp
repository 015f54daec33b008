// controllers.rl_modal of a problem file: online learner on the modal state whose gain converges to the
// arm's DARE. Listed in src/schema/controller_registry.cpp.
#include <cmath>

#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "flexarm/control/modal_rl.hpp"
#include "schema/controller_support.hpp"

namespace flexarm::io::detail {
namespace {

void read(const YamlReader& s, Problem& p) {
  auto& c = p.controllers;
  s.expect_map({"learner", "window", "update_period", "probing", "adapt_filter", "instruments", "state", "K0", "q_iterations",
                "max_condition", "payload_range", "max_gain_sigma", "probing_cutoff_hz", "probing_weights",
                "probing_frequency_hz", "actor_step", "critic", "critic_horizon", "critic_targets"});
  auto& l = c.rl_modal;
  l.learner = s.get_string("learner", l.learner);
  if (l.learner != "identify_dare" && l.learner != "q_learning" && l.learner != "actor_critic" && l.learner != "payload")
    s.child("learner").fail(
        fmt::format("must be 'identify_dare', 'q_learning', 'actor_critic' or 'payload', got '{}'", l.learner));
  l.update_period = positive(s, "update_period", l.update_period);
  l.window = positive(s, "window", l.window);
  if (l.window < 2 * l.update_period)
    s.child("window").fail(fmt::format("must be at least two update periods ({} s: the split-half check), got {}",
                                       2 * l.update_period, l.window));
  if (l.update_period < p.simulation.control_period)
    s.child("update_period").fail(fmt::format("must be >= the control period {} s, got {}", p.simulation.control_period,
                                              l.update_period));
  l.probing = non_negative(s, "probing", l.probing);
  if (l.probing > 1.0) s.child("probing").fail(fmt::format("is a fraction of the torque limit, at most 1, got {}", l.probing));
  l.adapt_filter = s.get_bool("adapt_filter", l.adapt_filter);
  l.instruments = s.get_string("instruments", l.instruments);
  l.state = s.get_string("state", l.state);
  if (l.state != "estimate" && l.state != "true")
    s.child("state").fail(fmt::format("must be 'estimate' (the sensors' estimator) or 'true', got '{}'", l.state));
  if (l.instruments != "model" && l.instruments != "regressors")
    s.child("instruments").fail(fmt::format("must be 'model' or 'regressors', got '{}'", l.instruments));
  l.K0 = s.get_string("K0", l.K0);
  if (l.K0 != "pd" && l.K0 != "paper" && l.K0 != "lqr")
    s.child("K0").fail(fmt::format("must be 'pd', 'paper' or 'lqr', got '{}'", l.K0));
  l.q_iterations = s.get_integer("q_iterations", l.q_iterations);
  if (l.q_iterations < 1 || l.q_iterations > 100)
    s.child("q_iterations").fail(fmt::format("must be from 1 to 100, got {}", l.q_iterations));
  l.max_condition = positive(s, "max_condition", l.max_condition);
  l.actor_step = positive(s, "actor_step", l.actor_step);
  if (l.actor_step > 1.0)
    s.child("actor_step").fail(fmt::format("is a Gauss-Newton step toward the greedy gain, in (0, 1], got {}", l.actor_step));
  l.critic_horizon = s.get_integer("critic_horizon", l.critic_horizon);
  if (l.critic_horizon < 1 || static_cast<double>(l.critic_horizon) * p.simulation.control_period > l.window / 4)
    s.child("critic_horizon").fail(fmt::format("must be from 1 to a quarter of the window ({} steps), got {}",
                                               std::floor(l.window / 4 / p.simulation.control_period), l.critic_horizon));
  l.critic_targets = s.get_string("critic_targets", l.critic_targets);
  if (l.critic_targets != "model" && l.critic_targets != "measured")
    s.child("critic_targets").fail(fmt::format("must be 'model' (the window fit's prediction) or 'measured', got '{}'",
                                               l.critic_targets));
  l.critic = s.get_string("critic", l.critic);
  if (l.critic != "affine" && l.critic != "quadratic")
    s.child("critic").fail(fmt::format("must be 'affine' (linear and constant terms) or 'quadratic', got '{}'", l.critic));
  l.payload_range = s.get_pair("payload_range", l.payload_range);
  if (!(l.payload_range[0] >= 0.0 && l.payload_range[1] > l.payload_range[0] + 1e-3 && l.payload_range[1] <= 1e4))
    s.child("payload_range").fail(fmt::format("must be [min, max] kg with 0 <= min < max - 0.001 and max <= 1e4 (the "
                                              "masses a problem accepts), got [{}, {}]",
                                              l.payload_range[0], l.payload_range[1]));
  l.max_gain_sigma = positive(s, "max_gain_sigma", l.max_gain_sigma);
  l.probing_cutoff_hz = non_negative(s, "probing_cutoff_hz", l.probing_cutoff_hz);
  if (l.probing_cutoff_hz >= 0.5 / p.simulation.control_period)
    s.child("probing_cutoff_hz").fail(fmt::format("must be below the Nyquist frequency {} Hz of the control period, got {}",
                                                  0.5 / p.simulation.control_period, l.probing_cutoff_hz));
  l.probing_frequency_hz = non_negative(s, "probing_frequency_hz", l.probing_frequency_hz);
  if (l.probing_frequency_hz >= 0.5 / p.simulation.control_period)
    s.child("probing_frequency_hz").fail(fmt::format("must be below the Nyquist frequency {} Hz of the control period, got {}",
                                                     0.5 / p.simulation.control_period, l.probing_frequency_hz));
  if (l.probing_frequency_hz > 0 && l.probing_cutoff_hz > 0)
    s.child("probing_frequency_hz").fail("a sinusoidal probe has no low-pass corner: set probing_cutoff_hz 0 or this 0");
  l.probing_weights = s.get_pair("probing_weights", l.probing_weights);
  const double wmax = std::max(std::abs(l.probing_weights[0]), std::abs(l.probing_weights[1]));
  if (!(wmax > 0 && l.probing * wmax <= 1.0))
    s.child("probing_weights").fail(fmt::format("must be two weights, not both 0, with probing x |weight| <= 1, got [{}, {}]",
                                                l.probing_weights[0], l.probing_weights[1]));
  if (l.learner == "payload" && l.state == "true")
    s.child("learner").fail("'payload' estimates the payload from the sensors' Kalman filter: it needs state: estimate");
}

YAML::Node write(const Problem& p) {
  const auto& c = p.controllers;
  YAML::Node l;
  const auto& m = c.rl_modal;
  l["learner"] = m.learner;
  l["window"] = m.window;
  l["update_period"] = m.update_period;
  l["probing"] = m.probing;
  l["adapt_filter"] = m.adapt_filter;
  l["instruments"] = m.instruments;
  l["state"] = m.state;
  l["K0"] = m.K0;
  l["q_iterations"] = m.q_iterations;
  l["max_condition"] = m.max_condition;
  l["actor_step"] = m.actor_step;
  l["critic"] = m.critic;
  l["critic_horizon"] = m.critic_horizon;
  l["critic_targets"] = m.critic_targets;
  l["payload_range"] = std::vector<double>{m.payload_range[0], m.payload_range[1]};
  l["max_gain_sigma"] = m.max_gain_sigma;
  l["probing_cutoff_hz"] = m.probing_cutoff_hz;
  l["probing_frequency_hz"] = m.probing_frequency_hz;
  l["probing_weights"] = std::vector<double>{m.probing_weights[0], m.probing_weights[1]};
  return l;
}

std::unique_ptr<Controller> make(const Problem& p, const ArmModel& model) {
  const auto& c = p.controllers;
  const auto& s = c.rl_modal;
  ArmLqr d = checked_design(p, model, lqr_weights(p, model), false, "controllers.rl_modal (the cost of controllers.lqr)");
  Mat K0 = rl_modal_initial_gain(p, model);
  const double rho = spectral_radius(d.sampled.Ad - d.sampled.Bd * K0);
  if (!(rho < 1.0))
    throw InputError(fmt::format("{}: controllers.rl_modal.K0: the initial gain '{}' does not stabilise the arm's "
                                 "sampled linearisation (spectral radius {:.9g})",
                                 p.source, s.K0, rho));
  ModalRlOptions o;
  o.learner = s.learner == "q_learning"     ? ModalLearner::kQLearning
              : s.learner == "actor_critic" ? ModalLearner::kActorCritic
              : s.learner == "payload"      ? ModalLearner::kPayload
                                            : ModalLearner::kIdentifyDare;
  o.actor_step = s.actor_step;
  o.critic_affine = s.critic == "affine";
  o.critic_horizon = static_cast<int>(s.critic_horizon);
  o.critic_model_targets = s.critic_targets == "model";
  o.payload_min = s.payload_range[0];
  o.payload_max = s.payload_range[1];
  o.max_gain_sigma = s.max_gain_sigma;
  o.probing_cutoff_hz = s.probing_cutoff_hz;
  o.probing_frequency_hz = s.probing_frequency_hz;
  o.probing_weights = Vec2(s.probing_weights[0], s.probing_weights[1]);
  o.window = s.window;
  o.update_period = s.update_period;
  o.probing = s.probing;
  o.adapt_filter = s.adapt_filter;
  o.model_instruments = s.instruments == "model";
  o.q_iterations = static_cast<int>(s.q_iterations);
  o.max_condition = s.max_condition;
  o.seed = p.seed;
  auto est = estimator(p, model, d, Vec2::Zero(), s.state == "true");  // the probing is a known input, not noise
  return std::make_unique<ModalRL>(model, d, std::move(K0), std::move(est), o, p.schedule());
}

/// Per payload segment of the schedule, how rl_k_err (the gain in force against that payload's K*) went.
std::vector<GainTracking> gain_tracking(const ModalRL& m, const Table& log) {
  std::vector<GainTracking> out;
  const auto t = log.values("t"), err = log.values("rl_k_err");
  if (t.empty() || err.size() != t.size()) return out;
  const auto& refs = m.references();
  for (size_t i = 0; i < refs.size(); ++i) {
    GainTracking g;
    g.t_from = refs[i].t_from;
    g.payload_mass = refs[i].payload_mass;
    g.t_end = i + 1 < refs.size() ? refs[i + 1].t_from : t.back();
    if (!(g.t_end > g.t_from)) continue;
    double settled = NAN;
    for (size_t k = 0; k < t.size(); ++k) {
      if (t[k] < g.t_from || t[k] >= g.t_end) continue;
      if (!(err[k] <= 0.01)) {
        settled = NAN;
      } else if (std::isnan(settled)) {
        settled = t[k] - g.t_from;
      }
      if (t[k] <= g.t_from + 3.0) g.error_at_3s = g.t_from + 3.0 < g.t_end ? err[k] : NAN;
      g.error_at_end = err[k];
    }
    g.settled_after_s = settled;
    out.push_back(g);
  }
  return out;
}

void collect(const Controller& controller, ControllerRun& run) {
  const auto* m = dynamic_cast<const ModalRL*>(&controller);
  if (!m) return;
  run.updates = m->updates();
  run.updates_file = "rl_modal_updates.csv";
  run.gain = m->gain();
  auto j = modal_design(m->design(), m->estimator());
  // Per refusal kind, and every proposal's reason in words (with its numbers) beside its time.
  std::map<std::string, int> why;
  nlohmann::json reasons = nlohmann::json::array();
  const int code = m->updates().column("refusal");
  const auto& rows = m->updates().rows;
  for (size_t k = 0; k < rows.size(); ++k) {
    const int c = static_cast<int>(rows[k][static_cast<size_t>(code)]);
    if (c != 0) ++why[modal_refusal_name(c)];
    const std::string& words = k < m->update_reasons().size() ? m->update_reasons()[k] : std::string();
    reasons.push_back({{"t", rows[k][0]}, {"refusal", c}, {"reason", words}});
  }
  j["refusals"] = why;
  j["proposals"] = reasons;
  run.probing = m->probing_cost();
  run.adaptation = gain_tracking(*m, run.result.log);
  run.design_json = j.dump(2) + "\n";
  warn_if_nothing_accepted(run);
}

}  // namespace

ControllerKind rl_modal_kind() {
  return {"rl_modal", "online learner on the modal state whose gain converges to the arm's DARE", false, read, write, make, collect,
          2.5};
}

}  // namespace flexarm::io::detail
