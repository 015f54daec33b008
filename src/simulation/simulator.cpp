#include "flexarm/simulation/simulator.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "solvers/arkode_erk_integrator.hpp"
#include "solvers/cvode_integrator.hpp"
#include "solvers/hold_rk_integrator.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/model/arm_dynamics.hpp"

namespace flexarm {
namespace {

// The arm as an ODE for CVODE: y = [q; qd], constant held torque.
class ArmOde final : public solvers::OdeSystem {
 public:
  ArmOde(const ArmModel& model, bool analytic_jacobian)
      : model_(model), ws_(model), n_(model.nq()), analytic_(analytic_jacobian) {}
  int rhs(double /*t*/, const double* y, double* ydot) override {
    Eigen::Map<const Vec> q(y, n_), qd(y + n_, n_);
    last_ok_ = forward_dynamics(model_, *terms, q, qd, tau, ws_);
    tau_eval_ = tau;
    if (!last_ok_) {
      singular = true;
      return 1;  // recoverable: the integrator retries with a smaller step
    }
    Eigen::Map<Vec>(ydot, n_) = qd;
    Eigen::Map<Vec>(ydot + n_, n_) = ws_.qdd;
    return 0;
  }
  /// qdd = B^-1([tau; 0] - ...) is affine in tau: a new held torque adds B^-1 [dtau; 0], with the
  /// factor of B kept from the last evaluation.
  bool rhs_after_input_change(double* ydot) override {
    if (!last_ok_) return false;
    ws_.rhs.setZero();
    ws_.rhs.head<2>() = tau - tau_eval_;
    ws_.llt.solve_in_place(ws_.rhs);
    Eigen::Map<Vec>(ydot + n_, n_) += ws_.rhs;
    tau_eval_ = tau;
    return true;
  }
  int jacobian(double /*t*/, const double* y, double* J) override {
    Eigen::Map<const Vec> q(y, n_), qd(y + n_, n_);
    if (!forward_dynamics(model_, *terms, q, qd, tau, ws_)) return 1;
    Eigen::Map<Mat> Jm(J, 2 * n_, 2 * n_);
    state_jacobian(model_, *terms, q, qd, ws_, Jm);
    return 0;
  }
  bool has_jacobian() const override { return analytic_; }

  const InertiaTerms* terms{nullptr};
  Vec2 tau{Vec2::Zero()};
  bool singular{false};  ///< B(q) was not positive definite at some evaluation

 private:
  const ArmModel& model_;
  ArmWorkspace ws_;
  int n_;
  bool analytic_;
  bool last_ok_{false};
  Vec2 tau_eval_{Vec2::Zero()};  ///< the torque of the last evaluation
};

bool is_multistep(const std::string& method) { return method == "bdf" || method == "adams"; }

std::unique_ptr<solvers::OdeIntegrator> make_integrator(const SimulationOptions& opt, solvers::OdeSystem& ode, int dim) {
  if (is_multistep(opt.method))
    return std::make_unique<solvers::CvodeIntegrator>(
        ode, dim,
        solvers::CvodeOptions{opt.method == "bdf", opt.nonlinear_solver == "fixed_point", opt.warm_restart, opt.rtol,
                              opt.atol, opt.max_steps, 0.0});
  solvers::ErkOptions e;
  e.table = opt.method == "fehlberg78" ? solvers::ErkTable::kFehlberg78 : solvers::ErkTable::kDormandPrince45;
  e.rtol = opt.rtol;
  e.atol = opt.atol;
  e.max_steps = opt.max_steps;
  if (opt.method == "hold_dp5") return std::make_unique<solvers::HoldRkIntegrator>(ode, dim, e);
  return std::make_unique<solvers::ArkodeErkIntegrator>(ode, dim, e);
}

}  // namespace

const std::vector<std::string>& simulation_methods() {
  static const std::vector<std::string> m = {"hold_dp5", "dopri5", "fehlberg78", "bdf", "adams"};
  return m;
}

std::string integrator_name(const SimulationOptions& o) {
  if (o.method == "hold_dp5") return "Dormand-Prince 5(4) per hold (ARKODE's table; first stage by the torque update)";
  if (o.method == "dopri5") return "ARKODE ERK Dormand-Prince 5(4)";
  if (o.method == "fehlberg78") return "ARKODE ERK Fehlberg 7(8)";
  return std::string("CVODE ") + (o.method == "bdf" ? "BDF" : "Adams") +
         (o.nonlinear_solver == "fixed_point" ? ", fixed-point iteration" : ", Newton with the dense direct solver");
}

const char* to_string(SimulationStatus s) {
  switch (s) {
    case SimulationStatus::kOk: return "ok";
    case SimulationStatus::kIntegratorFailure: return "integrator_failure";
    case SimulationStatus::kSingularInertia: return "singular_inertia";
    case SimulationStatus::kControllerFailure: return "controller_failure";
    case SimulationStatus::kInterrupted: return "interrupted";
  }
  return "unknown";
}

std::string SimulationOptions::invalid_reason() const {
  auto pos = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!pos(t_end)) return fmt::format("t_end must be positive, got {}", t_end);
  if (!pos(control_period)) return fmt::format("control_period must be positive, got {}", control_period);
  if (control_period > t_end) return fmt::format("control_period {} exceeds t_end {}", control_period, t_end);
  if (!pos(rtol) || rtol >= 1.0) return fmt::format("rtol must be in (0, 1), got {}", rtol);
  if (!pos(atol)) return fmt::format("atol must be positive, got {}", atol);
  if (!pos(output_period)) return fmt::format("output_period must be positive, got {}", output_period);
  // Counts that fit (and a log that fits in memory): a float-to-integer overflow would simulate nothing.
  if (t_end / control_period > kMaxSamples)
    return fmt::format("control_period {} gives {:.3g} samples over t_end = {} s: at most {:.0e}", control_period,
                       t_end / control_period, t_end, kMaxSamples);
  if (t_end / output_period > kMaxOutputRows)
    return fmt::format("output_period {} gives {:.3g} log rows over t_end = {} s: at most {:.0e}", output_period,
                       t_end / output_period, t_end, kMaxOutputRows);
  if (!(std::isfinite(reinit_torque_jump) && reinit_torque_jump >= 0))
    return fmt::format("reinit_torque_jump must be >= 0, got {}", reinit_torque_jump);
  if (std::find(simulation_methods().begin(), simulation_methods().end(), method) == simulation_methods().end())
    return fmt::format("method must be one of {}, got '{}'", fmt::join(simulation_methods(), ", "), method);
  if (nonlinear_solver != "newton" && nonlinear_solver != "fixed_point")
    return fmt::format("nonlinear_solver must be 'newton' or 'fixed_point', got '{}'", nonlinear_solver);
  if (max_steps < 1) return fmt::format("max_steps must be >= 1, got {}", max_steps);
  return {};
}

std::vector<std::string> log_columns(const ArmModel& model, const Controller& controller) {
  std::vector<std::string> cols = {"t", "theta1", "theta2"};
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < model.n_modes(i); ++j) cols.push_back(fmt::format("delta{}_{}", i + 1, j + 1));
  cols.insert(cols.end(), {"dtheta1", "dtheta2"});
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < model.n_modes(i); ++j) cols.push_back(fmt::format("ddelta{}_{}", i + 1, j + 1));
  cols.insert(cols.end(), {"tau1", "tau2", "payload", "tip_x", "tip_y", "tip_defl1", "tip_defl2", "energy",
                           "theta1_ref", "theta2_ref", "e1", "e2", "tau1_cmd", "tau2_cmd"});
  const auto internal_names = controller.internal_names();
  cols.insert(cols.end(), internal_names.begin(), internal_names.end());
  return cols;
}

double log_bytes(const SimulationOptions& opt, std::size_t columns) {
  const double rows = std::floor(opt.t_end / opt.output_period + 1e-9) + 1.0;
  return rows * (8.0 * static_cast<double>(columns) + 40.0);
}

namespace {

/// One closed-loop run: the integrator over each hold, the controller at each sample, the log.
class SimulationRun {
 public:
  SimulationRun(const ArmModel& model, const SimulationSetup& setup, Controller& controller, Vec x0)
      : model_(model), setup_(setup), opt_(setup.options), controller_(controller), n_(model.nq()), x_(std::move(x0)),
        ode_(model, opt_.analytic_jacobian), terms_(model.inertia_terms(setup.payload.at(0.0))),
        integrator_(make_integrator(opt_, ode_, 2 * n_)),
        // A one-step method restarts at every change of the held torque (cheap: no history to lose, and
        // its first stage must see the new torque); a multistep method only at jumps above reinit_torque_jump.
        reinit_jump_(is_multistep(opt_.method) ? opt_.reinit_torque_jump : 0.0), dt_(opt_.control_period),
        out_dt_(opt_.output_period), eps_(1e-9 * std::min(dt_, out_dt_)),
        n_out_(static_cast<long>(std::floor(opt_.t_end / out_dt_ + 1e-9))),
        limit_(model.params().actuators.torque_limit(0), model.params().actuators.torque_limit(1)), log_ws_(model) {
    ode_.terms = &terms_;
    res_.log.columns = log_columns(model, controller);
  }

  SimulationResult run() {
    const auto start = std::chrono::steady_clock::now();
    controller_.reset();
    auto st = integrator_->reinit(0.0, x_);
    if (!st.ok()) fail(SimulationStatus::kIntegratorFailure, st.name + " " + st.message, 0.0);
    const long n_samples = static_cast<long>(std::ceil(opt_.t_end / dt_ - 1e-9));
    for (long k = 0; k < n_samples && res_.ok(); ++k) {
      const double tk = static_cast<double>(k) * dt_;
      const double tnext = std::min(static_cast<double>(k + 1) * dt_, opt_.t_end);
      if (setup_.stop && setup_.stop->load(std::memory_order_relaxed)) {
        fail(SimulationStatus::kInterrupted, fmt::format("interrupted at t = {}", tk), tk);
        break;
      }
      if (!command(tk) || !hold(tk)) break;
      flush_outputs(tk);
      ++res_.stats.samples;
      if (!integrate_to(tnext)) break;
      t_ = tnext;
    }
    if (res_.ok()) {
      flush_outputs(opt_.t_end);
      res_.t_reached = opt_.t_end;
    }
    copy_stats();
    res_.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return std::move(res_);
  }

 private:
  void fail(SimulationStatus s, const std::string& msg, double t) {
    res_.status = s;
    res_.message = msg;
    res_.t_reached = t;
  }

  void log_row(double t) {
    const auto ref = setup_.trajectory->at(t);
    std::vector<double> row;
    row.reserve(res_.log.columns.size());
    row.push_back(t);
    for (int i = 0; i < 2 * n_; ++i) row.push_back(x_(i));
    const auto q = x_.head(n_), qd = x_.tail(n_);
    mass_matrix(terms_, q, log_ws_.B);
    const double energy = 0.5 * qd.dot(log_ws_.B * qd) + 0.5 * q.dot(model_.stiffness().diagonal().cwiseProduct(q));
    const Vec2 tip = model_.tip_position(q), w = model_.tip_deflections(q);
    row.insert(row.end(), {tau_(0), tau_(1), terms_.payload.mass, tip(0), tip(1), w(0), w(1), energy, ref.pos(0),
                           ref.pos(1), ref.pos(0) - x_(0), ref.pos(1) - x_(1), tau_cmd_(0), tau_cmd_(1)});
    controller_.internals(internals_);
    row.insert(row.end(), internals_.begin(), internals_.end());
    res_.log.rows.push_back(std::move(row));
  }

  void flush_outputs(double t) {
    while (j_out_ <= n_out_ && static_cast<double>(j_out_) * out_dt_ <= t + eps_) {
      log_row(t);
      ++j_out_;
    }
  }

  /// The controller's torque at sample time tk (plus the torque excitation); false on its failure.
  bool command(double tk) {
    try {
      tau_cmd_ = controller_.torque(tk, x_, setup_.trajectory->at(tk), dt_);
      if (setup_.torque_excitation) tau_cmd_ += setup_.torque_excitation->value(tk);
    } catch (const std::exception& e) {  // a numerical failure inside a controller is a status, not a crash
      fail(SimulationStatus::kControllerFailure, fmt::format("controller failed at t = {}: {}", tk, e.what()), tk);
      return false;
    }
    if (!tau_cmd_.allFinite()) {
      fail(SimulationStatus::kControllerFailure, fmt::format("controller returned a non-finite torque at t = {}", tk), tk);
      return false;
    }
    return true;
  }

  /// The held torque (saturated), and the integrator told when it changed (k = 0 too: the integrator
  /// was started with the zero torque); false on the integrator's failure.
  bool hold(double tk) {
    Vec2 new_tau = tau_cmd_;
    if (opt_.saturate) new_tau = tau_cmd_.cwiseMax(-limit_).cwiseMin(limit_);
    if ((new_tau - tau_cmd_).cwiseAbs().maxCoeff() > 0.0) ++res_.saturated_samples;
    if (((new_tau - tau_).cwiseAbs().array() > reinit_jump_ * limit_.array()).any()) {
      ode_.tau = new_tau;
      const auto st = integrator_->input_changed(tk, x_);  // CVODE and ARKODE restart; hold_dp5 updates its first stage
      if (!st.ok()) {
        fail(SimulationStatus::kIntegratorFailure, st.name + " " + st.message, tk);
        return false;
      }
    }
    tau_ = new_tau;
    ode_.tau = tau_;
    return true;
  }

  /// Integrates the hold to tnext, stopping at output times and payload steps; false on a failure.
  bool integrate_to(double tnext) {
    while (t_ < tnext - eps_) {
      const double tev = setup_.payload.next_change_after(t_ + eps_);
      const double tstop = std::min(tnext, tev);
      const double tout_log = static_cast<double>(j_out_) * out_dt_;
      const double tout = (j_out_ <= n_out_ && tout_log < tstop - eps_) ? tout_log : tstop;
      ode_.singular = false;
      auto st = integrator_->advance(tout, tstop, t_, x_);
      if (!st.ok()) {
        advance_failed(st);
        return false;
      }
      if (std::abs(t_ - tev) <= eps_) {  // payload step: new mass data, restart from the same state
        t_ = tev;
        terms_ = model_.inertia_terms(setup_.payload.at(tev + eps_));
        st = integrator_->reinit(t_, x_);
        if (!st.ok()) {
          fail(SimulationStatus::kIntegratorFailure, st.name + " " + st.message, t_);
          return false;
        }
      }
      if (t_ < tnext - eps_) flush_outputs(t_);
    }
    return true;
  }

  template <class Status>
  void advance_failed(const Status& st) {
    const bool stiff_hint =
        !ode_.singular && !is_multistep(opt_.method) &&
        (st.name.find("TOO_MUCH_WORK") != std::string::npos || st.name.find("STEP_TOO_SMALL") != std::string::npos);
    fail(ode_.singular ? SimulationStatus::kSingularInertia : SimulationStatus::kIntegratorFailure,
         st.name + (st.message.empty() ? "" : ": " + st.message) +
             (ode_.singular ? " (the inertia matrix lost positive definiteness: deflections far beyond the "
                              "first-order model's range)"
                            : "") +
             (stiff_hint ? " (an explicit method's stable step became tiny: the system is stiff here; "
                           "simulation.method: bdf handles that)"
                         : ""),
         t_);
  }

  void copy_stats() { static_cast<OdeCounters&>(res_.stats) = integrator_->stats(); }

  const ArmModel& model_;
  const SimulationSetup& setup_;
  const SimulationOptions& opt_;
  Controller& controller_;
  const int n_;
  Vec x_;
  ArmOde ode_;
  InertiaTerms terms_;
  std::unique_ptr<solvers::OdeIntegrator> integrator_;
  const double reinit_jump_, dt_, out_dt_, eps_;
  const long n_out_;
  const Vec2 limit_;
  ArmWorkspace log_ws_;
  SimulationResult res_;
  std::vector<double> internals_;
  long j_out_{0};
  double t_{0.0};
  Vec2 tau_{Vec2::Zero()}, tau_cmd_{Vec2::Zero()};
};

}  // namespace

SimulationResult simulate(const ArmModel& model, const SimulationSetup& setup, Controller& controller) {
  const auto& opt = setup.options;
  if (auto why = opt.invalid_reason(); !why.empty()) throw InputError("simulation." + why);
  const int n = model.nq();
  Vec x = setup.x0.size() == 0 ? Vec::Zero(2 * n) : setup.x0;
  if (x.size() != 2 * n)
    throw InputError(fmt::format("initial state has {} entries, the model needs {}", x.size(), 2 * n));
  return SimulationRun(model, setup, controller, std::move(x)).run();
}

}  // namespace flexarm
