#include "flexarm/tuning_job/run_terms.hpp"

#include <cmath>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "flexarm/core/zoh.hpp"
#include "flexarm/model/arm_dynamics.hpp"
#include "flexarm/simulation/metrics.hpp"
#include "flexarm/simulation/sampled_loop.hpp"

namespace flexarm {
namespace {

/// Column values of the log, checked to exist.
std::vector<double> column(const Table& log, const std::string& name) {
  const int c = log.column(name);
  FLEXARM_CHECK(c >= 0, "the simulator's log has no column " + name);
  std::vector<double> v;
  v.reserve(log.rows.size());
  for (const auto& r : log.rows) v.push_back(r[static_cast<size_t>(c)]);
  return v;
}

/// Trapezoidal rule of f(k) over the log times t.
template <class F>
double trapezoid(const std::vector<double>& t, F&& f) {
  double s = 0.0;
  for (size_t k = 1; k < t.size(); ++k) s += 0.5 * (t[k] - t[k - 1]) * (f(k - 1) + f(k));
  return s;
}

}  // namespace

const std::vector<std::string>& objective_term_names() {
  static const std::vector<std::string> names = {"ise_joint", "ise_joint_rate", "ise_joint_accel",
                                                 "itae_joint", "ise_tip", "itae_tip",
                                                 "rms_tip_deflection", "effort", "settling",
                                                 "overshoot", "rise_time", "settling_move", "residual_vibration"};
  return names;
}

bool is_move_term(const std::string& name) {
  return name == "overshoot" || name == "rise_time" || name == "settling_move" || name == "residual_vibration";
}

const std::vector<std::string>& constraint_names() {
  static const std::vector<std::string> names = {"peak_torque", "joint_range", "stability"};
  return names;
}

std::map<std::string, double> objective_terms(const SimulationResult& run, const ArmModel& model,
                                              const SimulationSetup& setup, double settling_band) {
  const Table& log = run.log;
  const int n = model.nq();
  const size_t N = log.rows.size();
  const auto t = column(log, "t");
  const auto tip_x = column(log, "tip_x"), tip_y = column(log, "tip_y");
  const auto w1 = column(log, "tip_defl1"), w2 = column(log, "tip_defl2");
  const auto tau1 = column(log, "tau1"), tau2 = column(log, "tau2");
  const Vec2 limit(model.params().actuators.torque_limit(0), model.params().actuators.torque_limit(1));

  // Per row: joint errors and their derivatives against the reference, tip error against the rigid
  // kinematics of the reference, joint accelerations from the model at the logged state and torque.
  std::vector<Vec2> e(N), ed(N), edd(N);
  std::vector<double> tip_err(N);
  ArmWorkspace ws(model);
  const auto& pay = setup.payload;
  PayloadParams current = pay.at(t.empty() ? 0.0 : t.front());
  InertiaTerms terms = model.inertia_terms(current);
  Vec q(n), qd(n), q_ref = Vec::Zero(n);
  for (size_t k = 0; k < N; ++k) {
    const auto& row = log.rows[k];
    for (int i = 0; i < n; ++i) {
      q(i) = row[static_cast<size_t>(1 + i)];
      qd(i) = row[static_cast<size_t>(1 + n + i)];
    }
    const auto ref = setup.trajectory->at(t[k]);
    const PayloadParams& p = pay.at(t[k]);
    if (p.mass != current.mass || p.inertia != current.inertia) {
      current = p;
      terms = model.inertia_terms(current);
    }
    const Vec2 tau(tau1[k], tau2[k]);
    Vec2 qdd = Vec2::Constant(std::nan(""));
    if (forward_dynamics(model, terms, q, qd, tau, ws)) qdd = ws.qdd.head<2>();
    e[k] = ref.pos - q.head<2>();
    ed[k] = ref.vel - qd.head<2>();
    edd[k] = ref.acc - qdd;
    q_ref.head<2>() = ref.pos;
    tip_err[k] = (Vec2(tip_x[k], tip_y[k]) - model.tip_position(q_ref)).norm();
  }

  std::map<std::string, double> m;
  m["ise_joint"] = trapezoid(t, [&](size_t k) { return e[k].squaredNorm(); });
  m["ise_joint_rate"] = trapezoid(t, [&](size_t k) { return ed[k].squaredNorm(); });
  m["ise_joint_accel"] = trapezoid(t, [&](size_t k) { return edd[k].squaredNorm(); });
  m["itae_joint"] = trapezoid(t, [&](size_t k) { return t[k] * e[k].lpNorm<1>(); });
  m["ise_tip"] = trapezoid(t, [&](size_t k) { return tip_err[k] * tip_err[k]; });
  m["itae_tip"] = trapezoid(t, [&](size_t k) { return t[k] * tip_err[k]; });
  const double span = N > 1 ? t.back() - t.front() : 0.0;
  m["rms_tip_deflection"] =
      span > 0 ? std::sqrt(trapezoid(t, [&](size_t k) { return w1[k] * w1[k] + w2[k] * w2[k]; }) / span) : 0.0;
  m["effort"] = trapezoid(t, [&](size_t k) { return std::pow(tau1[k] / limit(0), 2) + std::pow(tau2[k] / limit(1), 2); });
  // Settling after each payload step inside the run (the whole segment if it never settles).
  const auto move = setup.trajectory->move();
  const RunMetrics metrics =
      compute_metrics(log, pay, settling_band, run.saturated_samples, setup.options.control_period, move);
  double settling = 0.0;
  for (size_t s = 1; s < metrics.segments.size(); ++s) {
    const auto& seg = metrics.segments[s];
    settling += seg.settling_time ? *seg.settling_time : seg.t_end - seg.t_begin;
  }
  m["settling"] = settling;
  // A move's step response (docs/TUNING.md): the worse joint; a joint that never rises or settles counts
  // the whole time after the move's start.
  if (move) {
    const auto& mm = *metrics.move;
    const double rest = t.back() - move->t_start;
    double over = 0.0, rise = 0.0, settle = 0.0;
    for (size_t i = 0; i < 2; ++i) {
      over = std::max(over, mm.overshoot_pct[i].value_or(0.0));
      if ((move->to - move->from)(static_cast<Eigen::Index>(i)) != 0.0) rise = std::max(rise, mm.rise_time[i].value_or(rest));
      settle = std::max(settle, mm.settling_time[i].value_or(rest));
    }
    m["overshoot"] = over;
    m["rise_time"] = rise;
    m["settling_move"] = settle;
    m["residual_vibration"] = mm.residual_vibration;
  }
  return m;
}

std::map<std::string, double> run_constraints(const SimulationResult& run, const ArmModel& model) {
  const auto& a = model.params().actuators;
  const auto& lim = model.params().joint_limits_deg;
  const auto c1 = column(run.log, "tau1_cmd"), c2 = column(run.log, "tau2_cmd");
  const auto th1 = column(run.log, "theta1"), th2 = column(run.log, "theta2");
  double torque = 0.0, range = 0.0;
  for (size_t k = 0; k < c1.size(); ++k) {
    torque = std::max({torque, std::abs(c1[k]) / a.torque_limit(0), std::abs(c2[k]) / a.torque_limit(1)});
    range = std::max({range, std::abs(th1[k]) / (lim[0] * M_PI / 180.0), std::abs(th2[k]) / (lim[1] * M_PI / 180.0)});
  }
  return {{"peak_torque", torque - 1.0}, {"joint_range", range - 1.0}};
}

double closed_loop_spectral_radius(const ArmModel& model, const SimulationSetup& setup, Controller& controller) {
  const Mat closed = sampled_loop(model, setup, controller).closed();
  if (!closed.allFinite()) return std::numeric_limits<double>::infinity();
  return closed.eigenvalues().cwiseAbs().maxCoeff();
}

}  // namespace flexarm
