#include "flexarm/control/actor_critic.hpp"

#include <cmath>

#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "flexarm/learning/quadratic_critic.hpp"

namespace flexarm {
void sampled_error_model(double dt, Mat& A, Mat& B) { sampled_double_integrator(dt, A, B); }

std::string invalid_reason(const ActorCriticOptions& o, double dt) {
  const double ratio = o.period / dt;
  if (!(o.period > 0) || std::abs(ratio - std::round(ratio)) > 1e-9 * ratio || std::round(ratio) < 1)
    return fmt::format("period must be a positive multiple of the hold period {} s, got {}", dt, o.period);
  if (!(o.converge_tol >= 0)) return fmt::format("converge_tol must be >= 0, got {}", o.converge_tol);
  if (o.Q.size() != 4 || !(o.Q.array() >= 0).all()) return "Q must be 4 values >= 0";
  if (o.R.size() != 2 || !(o.R.array() > 0).all()) return "R must be 2 values > 0";
  if (!(o.discount_rate >= 0)) return fmt::format("discount_rate must be >= 0, got {}", o.discount_rate);
  if (o.evaluation != "least_squares" && o.evaluation != "gradient")
    return fmt::format("evaluation must be 'least_squares' or 'gradient', got '{}'", o.evaluation);
  if (o.window < quadratic_basis_size(4))
    return fmt::format("window must be >= {} samples (the critic has {} weights), got {}", quadratic_basis_size(4),
                       quadratic_basis_size(4), o.window);
  if (!(o.gradient_gain > 0)) return fmt::format("gradient_gain must be positive, got {}", o.gradient_gain);
  if (!(o.probing_std >= 0)) return fmt::format("probing_std must be >= 0, got {}", o.probing_std);
  if (o.K0.rows() != 2 || o.K0.cols() != 4) return "K0 must be 2 x 4";
  Mat A, B;
  sampled_error_model(o.period, A, B);
  const double gamma = std::exp(-o.discount_rate * o.period);
  const Mat Ac = A - B * o.K0;
  const double rho = Ac.eigenvalues().cwiseAbs().maxCoeff();
  if (!(std::sqrt(gamma) * rho < 1.0))
    return fmt::format("K0 does not stabilise the sampled error dynamics (spectral radius {:.9f} at T = {} s)", rho,
                       o.period);
  return {};
}

ActorCriticRL::ActorCriticRL(const ArmModel& model, ActorCriticOptions options, double dt)
    : model_(model),
      ws_(model),
      opt_(std::move(options)),
      dt_(dt),
      gamma_(std::exp(-opt_.discount_rate * opt_.period)),
      grad_(4, opt_.gradient_gain, Vec::Zero(quadratic_basis_size(4))) {
  if (auto why = invalid_reason(opt_, dt); !why.empty()) throw InputError("controllers.rl: " + why);
  ratio_ = std::lround(opt_.period / dt);
  sampled_error_model(opt_.period, A_, B_);
  Qd_ = opt_.Q.asDiagonal() * opt_.period;
  Rd_ = opt_.R.asDiagonal() * opt_.period;
  updates_.columns = {"t", "iteration", "samples", "rank", "condition", "accepted", "refusal"};
  for (int i = 0; i < 4; ++i)
    for (int j = i; j < 4; ++j) updates_.columns.push_back(fmt::format("P{}{}", i + 1, j + 1));
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 4; ++j) updates_.columns.push_back(fmt::format("K{}_{}", i + 1, j + 1));
  samples_.columns = {"t", "x1", "x2", "x3", "x4", "u1", "u2"};
  reset();
}

void ActorCriticRL::reset() {
  K_ = opt_.K0;
  rng_.seed(opt_.seed);
  have_prev_ = false;
  xs_.clear();
  xns_.clear();
  rs_.clear();
  iteration_ = 0;
  updates_.rows.clear();
  sample_ = 0;
  u_hold_.setZero();
  learning_ = opt_.learn;
  samples_.rows.clear();
  stopped_.clear();
  // Start the gradient critic from the value of K0 on the nominal model (a stabilising policy's P).
  const auto P0 = evaluate_policy(A_, B_, Qd_, Rd_, K_, gamma_);
  grad_.reset(P0 ? matrix_to_weights(*P0) : Vec::Zero(quadratic_basis_size(4)));
}

std::vector<std::string> ActorCriticRL::internal_names() const {
  return {"rl_iteration", "rl_learning", "rl_kp1", "rl_kp2", "rl_kd1", "rl_kd2", "rl_u1", "rl_u2"};
}

void ActorCriticRL::internals(std::vector<double>& out) const {
  out = {static_cast<double>(iteration_), learning_ ? 1.0 : 0.0, K_(0, 0), K_(1, 1), K_(0, 2), K_(1, 3),
         u_hold_(0), u_hold_(1)};
}

void ActorCriticRL::finish_window(double t) {
  CriticFit fit;
  if (opt_.evaluation == "least_squares") {
    fit = fit_critic_least_squares(xs_, xns_, rs_, gamma_, opt_.rank_tol);
  } else {
    fit.ok = true;
    fit.W = grad_.weights();
    fit.P = weights_to_matrix(fit.W, 4);
    fit.samples = static_cast<int>(xs_.size());
    fit.rank = quadratic_basis_size(4);
  }
  // refusal: 0 accepted, 1 regression rank deficient, 2 critic not positive definite, 3 improved gain
  // not stabilising
  std::vector<double> row = {t, static_cast<double>(iteration_ + (fit.ok ? 1 : 0)), static_cast<double>(fit.samples),
                             static_cast<double>(fit.rank), fit.condition, fit.ok ? 1.0 : 0.0, fit.ok ? 0.0 : 1.0};
  if (fit.ok) {
    // A critic that is not positive definite cannot be the value of a stabilising policy: refuse it.
    Eigen::SelfAdjointEigenSolver<Mat> eig(fit.P);
    if (eig.eigenvalues().minCoeff() <= 0.0) {
      fit.ok = false;
      row[1] = iteration_;
      row[5] = 0.0;
      row[6] = 2.0;
    }
  }
  // the fitted weights are kept even when refused (an indefinite P is worth seeing)
  const Vec W = fit.W.size() > 0 ? fit.W : Vec::Constant(quadratic_basis_size(4), std::nan(""));
  for (int i = 0; i < W.size(); ++i) row.push_back(W(i));
  if (fit.ok) {
    const Mat Knew = improve_policy(A_, B_, Rd_, fit.P, gamma_);
    // Never apply a gain that does not stabilise the (nominal) sampled error dynamics.
    const double rho = (A_ - B_ * Knew).eigenvalues().cwiseAbs().maxCoeff();
    if (std::sqrt(gamma_) * rho < 1.0) {
      const double change = (Knew - K_).norm() / Knew.norm();
      K_ = Knew;
      ++iteration_;
      if (change <= opt_.converge_tol) {
        learning_ = false;
        stopped_ = "converged";
      }
    } else {
      row[1] = iteration_;
      row[5] = 0.0;
      row[6] = 3.0;
    }
  }
  if (opt_.max_iterations > 0 && iteration_ >= opt_.max_iterations) learning_ = false;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 4; ++j) row.push_back(K_(i, j));
  updates_.rows.push_back(std::move(row));
  xs_.clear();
  xns_.clear();
  rs_.clear();
}

Vec2 ActorCriticRL::torque(double t, const Eigen::Ref<const Vec>& xs, const JointReference& ref, double /*dt*/) {
  const int n = model_.nq();
  const auto q = xs.head(n), qd = xs.tail(n);
  if (sample_++ % ratio_ == 0) {  // an RL sample: learn from the last transition, then act
    Vec x(4);
    x << ref.pos - q.head(2), ref.vel - qd.head(2);
    if (have_prev_ && learning_) {
      // The transition the policy K alone would have made (removes the probing, and the previous gain
      // on the first sample after an update): x' = x_{k+1} - B (u_applied - (-K x_k)).
      const Vec u = -K_ * x_prev_;
      const Vec xn = x - B_ * (u_prev_ - u);
      const double r = x_prev_.dot(Qd_ * x_prev_) + u.dot(Rd_ * u);
      xs_.push_back(x_prev_);
      xns_.push_back(xn);
      rs_.push_back(r);
      if (opt_.evaluation == "gradient") grad_.update(x_prev_, xn, r, gamma_);
      if (static_cast<int>(xs_.size()) >= opt_.window) finish_window(t);
    }
    Vec nvec = Vec::Zero(2);
    if (learning_ || !opt_.learn) nvec << opt_.probing_std * noise_(rng_), opt_.probing_std * noise_(rng_);
    u_hold_ = -K_ * x + nvec;
    if (opt_.record) samples_.rows.push_back({t, x(0), x(1), x(2), x(3), u_hold_(0), u_hold_(1)});
    x_prev_ = x;
    u_prev_ = u_hold_;
    have_prev_ = true;
  }
  const auto js = inverse_model(opt_.inversion, model_, model_.nominal_inertia(), q, qd, ws_);
  return js.M * (ref.acc - Vec2(u_hold_(0), u_hold_(1))) + js.N;
}

}  // namespace flexarm
