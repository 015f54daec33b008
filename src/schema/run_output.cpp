#include "flexarm/schema/run_output.hpp"

#include "flexarm/io/json.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "flexarm/schema/controller_registry.hpp"
#include "flexarm/io/csv.hpp"
#include "flexarm/io/versions.hpp"
#include "schema/controller_support.hpp"

namespace flexarm {
namespace {

nlohmann::json to_json(const SignalStats& s) { return {{"rms", s.rms}, {"max_abs", s.max_abs}}; }

nlohmann::json to_json(const RunMetrics& m) {
  nlohmann::json j;
  j["e1"] = to_json(m.e1);
  j["e2"] = to_json(m.e2);
  j["tip_defl1"] = to_json(m.tip_defl1);
  j["tip_defl2"] = to_json(m.tip_defl2);
  j["tau1"] = to_json(m.tau1);
  j["tau2"] = to_json(m.tau2);
  j["saturated_time_s"] = m.saturated_time_s;
  j["segments"] = nlohmann::json::array();
  for (const auto& s : m.segments) {
    nlohmann::json g = {{"t_begin", s.t_begin}, {"t_end", s.t_end}, {"e1", to_json(s.e1)}, {"e2", to_json(s.e2)}};
    g["settling_time_s"] = s.settling_time ? nlohmann::json(*s.settling_time) : nlohmann::json(nullptr);
    j["segments"].push_back(g);
  }
  if (m.move) {
    auto opt = [](const std::array<std::optional<double>, 2>& v) {
      nlohmann::json a = nlohmann::json::array();
      for (const auto& x : v) a.push_back(x ? nlohmann::json(*x) : nlohmann::json(nullptr));
      return a;
    };
    j["move"] = {{"overshoot_pct", opt(m.move->overshoot_pct)},
                 {"rise_time_s", opt(m.move->rise_time)},
                 {"settling_time_s", opt(m.move->settling_time)},
                 {"settling_band", "2 % of the move"},
                 {"residual_vibration_m", json_number(m.move->residual_vibration)}};
  }
  return j;
}

}  // namespace

std::string summary_json(const Problem& problem, const std::vector<ControllerRun>& runs, double wall_time_s) {
  nlohmann::json j;
  j["problem"] = problem.name;
  std::string not_ok;
  for (const auto& r : runs)
    if (!r.result.ok()) not_ok += fmt::format("{}{}: {}", not_ok.empty() ? "" : "; ", r.name, to_string(r.result.status));
  put_status(j, not_ok.empty() ? Status{} : Status{"not_ok", not_ok});
  j["wall_time_s"] = wall_time_s;
  j["settling_band_rad"] = problem.settling_band_rad;
  if (problem.excitation.active()) j["excitation"] = describe(problem.excitation, problem.simulation.control_period);
  // What the columns tip_x, tip_y mean: the kinematics of the model's inertia expansion.
  j["inertia_expansion"] = to_string(problem.plant.inertia_expansion);
  j["tip_position"] = problem.plant.inertia_expansion == InertiaExpansion::kDeLucaSiciliano
                          ? "R(theta1) (l1, w1e) + R(theta1) E1 R(theta2) (l2, w2e), E1 = [1 -w1e'; w1e' 1] (linearised)"
                          : "R(theta1) (l1, w1e) + R(theta1 + w1e' + theta2) (l2, w2e) (exact rotation by link 1's tip slope)";
  j["controllers"] = nlohmann::json::object();
  for (const auto& run : runs) {
    const auto& r = run.result;
    nlohmann::json c;
    c["status"] = to_string(r.status);
    c["message"] = r.message;
    c["t_reached"] = r.t_reached;
    c["wall_time_s"] = r.wall_time_s;
    c["log"] = run.name + ".csv";
    c["integrator"] = {{"method", integrator_name(problem.simulation)},
                       {"jacobian", problem.simulation.analytic_jacobian ? "analytic" : "difference_quotient"},
                       {"rtol", problem.simulation.rtol},
                       {"atol", problem.simulation.atol}};
    r.stats.for_each([&](const char* name, long value) { c["integrator"][name] = value; });
    c["metrics"] = to_json(run.metrics);
    c["metrics"]["saturated_samples"] = r.saturated_samples;
    if (!run.updates.rows.empty()) {
      long accepted = 0;
      const auto col = static_cast<size_t>(run.updates.column("accepted"));
      for (const auto& u : run.updates.rows) accepted += u[col] > 0.5 ? 1 : 0;
      c["policy_updates"] = {{"file", run.updates_file},
                             {"evaluations", run.updates.rows.size()},
                             {"accepted", accepted},
                             {"verdict", accepted > 0 ? "learned" : "not_learned"}};
      if (run.gain.size() == 0) {
        const auto& last = run.updates.rows.back();
        std::vector<double> K(last.end() - 8, last.end());
        c["policy_updates"]["final_K"] = K;
      }
    }
    if (run.gain.size()) c["final_gain"] = json_rows(run.gain);
    if (!run.design_json.empty()) c["design"] = {{"file", run.name + "_design.json"}};
    if (run.probing) {
      const ProbingCost& pc = *run.probing;
      auto v2 = [](const Vec2& v) { return nlohmann::json::array({json_number(v(0)), json_number(v(1))}); };
      auto share = [](const Vec2& part, const Vec2& total) { return Vec2(part.cwiseAbs2().cwiseQuotient(total.cwiseAbs2())); };
      c["probing"] = {{"tip_rms", v2(pc.tip_rms)},
                      {"tip_total_rms", v2(pc.tip_total_rms)},
                      {"tip_variance_share", v2(share(pc.tip_rms, pc.tip_total_rms))},
                      {"torque_rms", v2(pc.torque_rms)},
                      {"torque_total_rms", v2(pc.torque_total_rms)},
                      {"torque_variance_share", v2(share(pc.torque_rms, pc.torque_total_rms))},
                      {"method", "the probe's response through the sampled loop with the gain in force"}};
    }
    if (!run.adaptation.empty()) {
      c["adaptation"] = nlohmann::json::array();
      for (const auto& g : run.adaptation)
        c["adaptation"].push_back({{"t_from", g.t_from},
                                   {"payload_mass", g.payload_mass},
                                   {"t_end", g.t_end},
                                   {"within_1pct_after_s", json_number(g.settled_after_s)},
                                   {"gain_error_at_3s", json_number(g.error_at_3s)},
                                   {"gain_error_at_end", json_number(g.error_at_end)}});
    }
    c["warnings"] = run.warnings;
    c["notes"] = run.notes;
    j["controllers"][run.name] = c;
  }
  return j.dump(2) + "\n";
}

namespace io::detail {
nlohmann::json modal_design(const ArmLqr& d, const StateEstimator& e) {
  nlohmann::json j;
  put_status(j, status_of(d.status, d.ok() ? std::string() : d.message));
  j["sample_period"] = d.T;
  j["cost"] = d.hold_integrated ? "integrated over the hold (Van Loan)" : "sampled: Qd = Q T, Rd = R T";
  j["x_lin"] = std::vector<double>(d.x_lin.data(), d.x_lin.data() + d.x_lin.size());
  j["x_scale"] = std::vector<double>(d.weights.x_scale.data(), d.weights.x_scale.data() + d.weights.x_scale.size());
  j["u_scale"] = std::vector<double>(d.weights.u_scale.data(), d.weights.u_scale.data() + d.weights.u_scale.size());
  j["Q"] = json_rows(d.weights.Q);
  j["R"] = json_rows(d.weights.R);
  j["A"] = json_rows(d.A);
  j["B"] = json_rows(d.B);
  j["Ad"] = json_rows(d.sampled.Ad);
  j["Bd"] = json_rows(d.sampled.Bd);
  j["Qd"] = json_rows(d.sampled.Qd);
  j["Rd"] = json_rows(d.sampled.Rd);
  j["Sd"] = json_rows(d.sampled.Sd);
  j["K"] = json_rows(d.K);
  j["P"] = json_rows(d.P);
  j["spectral_radius"] = json_number(d.spectral_radius);
  if (e.ideal()) {
    j["estimator"] = "ideal (the true state)";
  } else {
    j["estimator"] = "steady-state Kalman filter";
    j["sensors"] = e.sensors().names;
    j["C"] = json_rows(e.sensors().C);
    j["noise_std"] = std::vector<double>(e.sensors().noise_std.data(),
                                         e.sensors().noise_std.data() + e.sensors().noise_std.size());
    j["filter_gain"] = json_rows(e.gain());
    j["prior_covariance"] = json_rows(e.covariance());
  }
  return j;
}

/// "Learned nothing" is not what an ok status suggests: say it.
void warn_if_nothing_accepted(ControllerRun& run) {
  const int col = run.updates.column("accepted");
  if (col < 0) return;
  long accepted = 0;
  for (const auto& u : run.updates.rows) accepted += u[static_cast<size_t>(col)] > 0.5 ? 1 : 0;
  if (accepted == 0) {
    run.warnings.push_back(fmt::format("the learner accepted none of its {} updates: the gain stayed the initial one",
                                       run.updates.rows.size()));
    run.notes.push_back("learned nothing");
  }
}
}  // namespace io::detail

std::string modal_design_json(const ArmLqr& design, const StateEstimator& estimator) {
  return io::detail::modal_design(design, estimator).dump(2) + "\n";
}

void collect_controller_outputs(const Controller& controller, ControllerRun& run) {
  const ControllerKind* kind = find_controller_kind(controller.name());
  if (kind && kind->collect) kind->collect(controller, run);
}

void write_run_files(const StagedDirectory& dir, const Problem& problem, const std::vector<ControllerRun>& runs,
                     double wall_time_s) {
  write_file_atomic(dir.path() / "problem.resolved.yaml", to_yaml(problem));
  write_file_atomic(dir.path() / "versions.json", versions_json());
  for (const auto& r : runs) {
    write_file_atomic(dir.path() / (r.name + ".csv"), to_csv(r.result.log));
    if (!r.updates.rows.empty()) write_file_atomic(dir.path() / r.updates_file, to_csv(r.updates));
    if (!r.design_json.empty()) write_file_atomic(dir.path() / (r.name + "_design.json"), r.design_json);
  }
  write_file_atomic(dir.path() / "summary.json", summary_json(problem, runs, wall_time_s));
}

std::string comparison_table(const std::vector<ControllerRun>& runs) {
  size_t w = 10;  // the name column fits the longest name (tune's comparison: tuned_<scenario>)
  for (const auto& r : runs) w = std::max(w, r.name.size());
  std::string out = fmt::format("{:<{}} {:>8} {:>11} {:>11} {:>11} {:>11} {:>11} {:>11} {:>9} {:>9} {:>8}  {}\n",
                                "controller", w, "status", "rms e1", "rms e2", "max |e1|", "max |e2|", "rms w1e", "rms w2e",
                                "peak t1", "peak t2", "wall s", "notes (warnings below)");
  out += fmt::format("{:<{}} {:>8} {:>11} {:>11} {:>11} {:>11} {:>11} {:>11} {:>9} {:>9} {:>8}\n", "", w, "", "[rad]",
                     "[rad]", "[rad]", "[rad]", "[m]", "[m]", "[N m]", "[N m]", "");
  for (const auto& r : runs) {
    const auto& m = r.metrics;
    std::string notes;
    for (const auto& n : r.notes) notes += (notes.empty() ? "" : "; ") + n;
    out += fmt::format("{:<{}} {:>8} {:>11.3e} {:>11.3e} {:>11.3e} {:>11.3e} {:>11.3e} {:>11.3e} {:>9.4f} {:>9.4f} {:>8.3f}  {}\n",
                       r.name, w, r.result.ok() ? "ok" : to_string(r.result.status), m.e1.rms, m.e2.rms, m.e1.max_abs,
                       m.e2.max_abs, m.tip_defl1.rms, m.tip_defl2.rms, m.tau1.max_abs, m.tau2.max_abs,
                       r.result.wall_time_s, notes.empty() ? "-" : notes);
  }
  for (const auto& r : runs) {
    if (!r.probing || r.probing->samples == 0) continue;
    const ProbingCost& pc = *r.probing;
    auto pct = [](double part, double total) { return total > 0 ? 100.0 * part * part / (total * total) : NAN; };
    out += fmt::format("{} probing: rms w1e {:.3e} m, w2e {:.3e} m ({:.0f} %, {:.0f} % of the tip variance); "
                       "rms t1 {:.3g} N m, t2 {:.3g} N m ({:.0f} %, {:.0f} % of the torque's mean square)\n",
                       r.name, pc.tip_rms(0), pc.tip_rms(1), pct(pc.tip_rms(0), pc.tip_total_rms(0)),
                       pct(pc.tip_rms(1), pc.tip_total_rms(1)), pc.torque_rms(0), pc.torque_rms(1),
                       pct(pc.torque_rms(0), pc.torque_total_rms(0)), pct(pc.torque_rms(1), pc.torque_total_rms(1)));
  }
  for (const auto& r : runs) {
    if (r.adaptation.empty()) continue;
    out += fmt::format("{} gain against each payload's K* (scaled): ", r.name);
    for (size_t i = 0; i < r.adaptation.size(); ++i) {
      const GainTracking& g = r.adaptation[i];
      const std::string settled = std::isfinite(g.settled_after_s) ? fmt::format("within 1 % after {:.2f} s", g.settled_after_s)
                                                                   : std::string("never within 1 % to the end");
      const std::string at3 = std::isfinite(g.error_at_3s) ? fmt::format(", {:.2g} % at 3 s", 100 * g.error_at_3s) : "";
      out += fmt::format("{}{:.4g} kg from {:g} s: {}{}, {:.2g} % at {:g} s", i ? "; " : "", g.payload_mass, g.t_from,
                         settled, at3, 100 * g.error_at_end, g.t_end);
    }
    out += "\n";
  }
  if (!runs.empty() && runs.front().metrics.move) {
    auto f = [](const std::optional<double>& v, const char* fmt_) {
      return v ? fmt::format(fmt::runtime(fmt_), *v) : std::string("-");
    };
    out += fmt::format("\nstep response of the move (times from its start; settled: within 2 % of the move):\n"
                       "{:<{}} {:>11} {:>11} {:>10} {:>10} {:>10} {:>10} {:>14}\n",
                       "controller", w, "overshoot1", "overshoot2", "rise1 s", "rise2 s", "settle1 s", "settle2 s",
                       "residual w [m]");
    for (const auto& r : runs) {
      if (!r.metrics.move) continue;
      const auto& m = *r.metrics.move;
      out += fmt::format("{:<{}} {:>11} {:>11} {:>10} {:>10} {:>10} {:>10} {:>14.3e}\n", r.name, w,
                         f(m.overshoot_pct[0], "{:.2f} %"), f(m.overshoot_pct[1], "{:.2f} %"), f(m.rise_time[0], "{:.3f}"),
                         f(m.rise_time[1], "{:.3f}"), f(m.settling_time[0], "{:.3f}"), f(m.settling_time[1], "{:.3f}"),
                         m.residual_vibration);
    }
  }
  return out;
}

}  // namespace flexarm
