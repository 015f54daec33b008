#include "flexarm/control/modal_rl.hpp"

#include <chrono>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "flexarm/learning/learners.hpp"
#include "flexarm/learning/q_critic.hpp"

namespace flexarm {

const char* to_string(ModalLearner l) {
  switch (l) {
    case ModalLearner::kIdentifyDare: return "identify_dare";
    case ModalLearner::kQLearning: return "q_learning";
    case ModalLearner::kActorCritic: return "actor_critic";
    case ModalLearner::kPayload: return "payload";
  }
  return "?";
}

const char* modal_refusal_name(int code) {
  switch (code) {
    case 0: return "accepted";
    case 1: return "not enough information in the window";
    case 2: return "the estimate or its DARE failed";
    case 3: return "does not stabilise the identified models";
    case 4: return "no improvement beyond the estimate's uncertainty";
    case 5: return "the identified model contradicts the data";
  }
  return "?";
}

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

SampledLqr with_cost(const Mat& Ad, const Mat& Bd, const SampledLqr& cost) {
  SampledLqr s = cost;
  s.Ad = Ad;
  s.Bd = Bd;
  return s;
}

/// trace(P_K Sigma) on s, +inf when K does not stabilise it.
double cost_or_inf(const SampledLqr& s, const Mat& K, const Mat& Sigma) {
  const auto J = gain_cost(s, K, Sigma);
  return J ? *J : std::numeric_limits<double>::infinity();
}

}  // namespace

ModalRL::ModalRL(const ArmModel& model, const ArmLqr& design, Mat K0, std::unique_ptr<StateEstimator> estimator,
                 ModalRlOptions options, const PayloadSchedule& truth)
    : model_(model), design_(design), K0_(std::move(K0)), estimator_(std::move(estimator)), opt_(options), ff_(model),
      window_(static_cast<int>(design.sampled.Ad.rows()), 2, 2) {
  const int nx = static_cast<int>(design_.sampled.Ad.rows());
  FLEXARM_CHECK(K0_.rows() == 2 && K0_.cols() == nx, "ModalRL: K0 size");
  FLEXARM_CHECK(design_.T > 0 && !design_.hold_integrated, "ModalRL: the design must carry the sampled stage cost");
  FLEXARM_CHECK(opt_.window > 0 && opt_.update_period > 0, "ModalRL: window and update period");
  limits_ = Vec2(model.params().actuators.torque_limit(0), model.params().actuators.torque_limit(1));
  probing_std_ = opt_.probing * limits_.cwiseProduct(opt_.probing_weights);
  Sigma_ = design_.weights.x_scale.cwiseAbs2().asDiagonal();
  per_block_ = std::max(1L, std::lround(opt_.update_period / design_.T));
  blocks_ = std::max(2L, std::lround(opt_.window / opt_.update_period));
  window_ = TransitionWindow(nx, 2, static_cast<int>(blocks_));
  // The optimum for every payload the schedule holds (the report's reference).
  std::vector<std::pair<double, PayloadParams>> steps{{0.0, truth.at(0.0)}};
  for (const auto& s : truth.steps())
    if (s.t > 0.0) steps.emplace_back(s.t, s.payload);
  for (const auto& [t, payload] : steps) {
    // A payload met before (the release back to the nominal one): its optimum is already known.
    bool known = false;
    for (size_t i = 0; i < refs_.size() && !known; ++i) {
      if (refs_[i].payload_mass != payload.mass || steps[i].second.inertia != payload.inertia) continue;
      ModalReference r = refs_[i];
      r.t_from = t;
      refs_.push_back(std::move(r));
      known = true;
    }
    if (known) continue;
    const ArmLqr opt = design_arm_lqr(model, model.inertia_terms(payload), design_.x_lin.head(model.nq()),
                                      design_.weights, design_.T, false);
    ModalReference r;
    r.t_from = t;
    r.payload_mass = payload.mass;
    r.sampled = opt.sampled;
    if (opt.ok()) {
      r.K = opt.K;
      r.P = opt.P;
      r.cost = (r.P * Sigma_).trace();
    }
    refs_.push_back(std::move(r));
  }
  updates_.columns = {"t", "payload", "samples", "condition", "accepted", "refusal", "updates", "rho_identified",
                      "rho_physics", "improvement", "spread", "K_err", "K_err_scaled", "P_err", "P_err_scaled",
                      "cost_gap_new", "cost_gap_kept", "update_s"};
  for (const char* which : {"K", "Kstar"})
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < nx; ++j) updates_.columns.push_back(fmt::format("{}{}_{}", which, i + 1, j + 1));
  for (const char* c : {"payload_estimate", "payload_sigma", "gain_sigma", "chi2", "payload_sigma_data", "payload_belief",
                        "payload_belief_sigma"}) updates_.columns.push_back(c);
  if (opt_.learner == ModalLearner::kPayload) {
    FLEXARM_CHECK(!estimator_->ideal(), "ModalRL: the payload learner estimates from the sensors' filter");
    PayloadEstimatorOptions po;
    po.mass_min = opt_.payload_min;
    po.mass_max = opt_.payload_max;
    po.window = std::max(20L, std::lround(opt_.window / design_.T));
    po.burn = std::min(100L, po.window / 10);
    payload_ = std::make_unique<PayloadEstimator>(model, design_, *estimator_, po);
    tracker_ = PayloadTracker(opt_.window, 3.0);
  }
  reset();
}

const ModalReference& ModalRL::reference_at(double t) const {
  size_t k = 0;
  for (size_t i = 0; i < refs_.size(); ++i)
    if (t >= refs_[i].t_from) k = i;
  return refs_[k];
}

void ModalRL::reset() {
  K_ = K0_;
  estimator_->reset();
  window_.clear();
  xs_.clear();
  us_.clear();
  aux_xs_.clear();
  aux_us_.clear();
  rec_x_.clear();
  rec_u_.clear();
  aux_Ad_ = design_.sampled.Ad;
  aux_Bd_ = design_.sampled.Bd;
  aux_x_ = Vec::Zero(design_.x_lin.size());
  aux_u_ = Vec::Zero(2);
  samples_ = 0;
  have_prev_ = false;
  rng_.seed(opt_.seed);
  accepted_ = 0;
  cache_accepted_ = -1;
  cache_ref_ = nullptr;
  updates_.rows.clear();
  reasons_.clear();
  t_now_ = 0.0;
  if (payload_) payload_->clear();
  m_guess_ = model_.nominal_inertia().payload.mass;
  m_force_ = kNaN;
  last_mass_ = last_sigma_ = last_gain_sigma_ = last_chi2_ = last_sigma_data_ = last_belief_ = last_belief_sigma_ = kNaN;
  tracker_.reset();
  probe_state_.setZero();
  if (opt_.probing_frequency_hz > 0) {
    std::uniform_real_distribution<double> phase(0.0, 2.0 * M_PI);
    probe_phase_ = Vec2::Constant(phase(rng_));  // one phase: the weights' signs set the torque direction
  }
  probe_x_ = Vec::Zero(design_.x_lin.size());
  sum_tip2_probe_.setZero();
  sum_tip2_.setZero();
  sum_tau2_probe_.setZero();
  sum_tau2_.setZero();
  cost_samples_ = 0;
}

Vec2 ModalRL::draw_probe() {
  if (opt_.probing_frequency_hz > 0) {
    const double wt = 2.0 * M_PI * opt_.probing_frequency_hz * t_now_;
    return std::sqrt(2.0) * probing_std_.cwiseProduct(Vec2(std::sin(wt + probe_phase_(0)), std::sin(wt + probe_phase_(1))));
  }
  Vec2 w;
  for (int i = 0; i < 2; ++i) w(i) = normal_(rng_);
  if (opt_.probing_cutoff_hz > 0) {
    // First-order low-pass with unit stationary variance: n_k = a n_k-1 + sqrt(1 - a^2) w_k.
    const double a = std::exp(-2.0 * M_PI * opt_.probing_cutoff_hz * design_.T);
    probe_state_ = a * probe_state_ + std::sqrt(1.0 - a * a) * w;
    w = probe_state_;
  }
  return probing_std_.cwiseProduct(w);
}

ProbingCost ModalRL::probing_cost() const {
  ProbingCost c;
  c.samples = cost_samples_;
  if (cost_samples_ == 0) return c;
  const double n = static_cast<double>(cost_samples_);
  c.tip_rms = (sum_tip2_probe_ / n).cwiseSqrt();
  c.tip_total_rms = (sum_tip2_ / n).cwiseSqrt();
  c.torque_rms = (sum_tau2_probe_ / n).cwiseSqrt();
  c.torque_total_rms = (sum_tau2_ / n).cwiseSqrt();
  return c;
}

Vec2 ModalRL::torque(double t, const Eigen::Ref<const Vec>& x, const JointReference& ref, double /*dt*/) {
  t_now_ = t;
  xhat_ = estimator_->update(x);
  const Vec dx = xhat_ - design_.x_lin;
  if (have_prev_) {
    if (!payload_) record_transition(dx);
    ++samples_;
    if (opt_.learn && samples_ % per_block_ == 0) {
      if (payload_) {
        if (payload_->ready()) propose_payload(t);
      } else {
        window_.close_block();
        if (window_.full()) propose(t);
      }
    }
  }
  const Vec2 tau_ff = ff_.evaluate(ref, x_ref_);
  Vec2 tau = tau_ff - K_ * (xhat_ - x_ref_);
  const Vec2 probe = draw_probe();
  tau += probe;
  // The instrument model's torque: the same law on its own state, the same probing.
  if (!payload_)
    aux_u_ = (tau_ff - K_ * (aux_x_ + design_.x_lin - x_ref_) + probe).cwiseMax(-limits_).cwiseMin(limits_);
  const Vec2 applied = tau.cwiseMax(-limits_).cwiseMin(limits_);
  // What the probe alone moves: its response through the sampled loop with the gain in force.
  const Vec2 probe_tau = probe - K_ * probe_x_;
  const Vec2 tip_probe = model_.tip_deflections(probe_x_.head(model_.nq()));
  const Vec2 tip_true = model_.tip_deflections(x.head(model_.nq()));
  sum_tip2_probe_ += tip_probe.cwiseAbs2();
  sum_tip2_ += tip_true.cwiseAbs2();
  sum_tau2_probe_ += probe_tau.cwiseAbs2();
  sum_tau2_ += applied.cwiseAbs2();
  ++cost_samples_;
  probe_x_ = design_.sampled.Ad * probe_x_ + design_.sampled.Bd * probe_tau;
  if (payload_) payload_->add(estimator_->measurement(), estimator_->prior(), applied);
  // The actor-critic's coordinates: the tracking error and the torque beside the feedforward, in which
  // the behaviour is the gain in force plus the probe (v = -K e + n), whatever the reference does.
  if (opt_.learner == ModalLearner::kActorCritic) keep_window_sample(xhat_ - x_ref_, applied - tau_ff);
  estimator_->predict(applied);
  if (opt_.record) {
    rec_x_.push_back(dx);
    rec_u_.push_back(applied);
  }
  dx_prev_ = dx;
  u_prev_ = applied;
  have_prev_ = true;
  return tau;
}

void ModalRL::record_transition(const Vec& dx) {
  const int nx = static_cast<int>(dx.size());
  Vec z(nx + 3), zeta(nx + 3);
  z << dx_prev_, u_prev_, 1.0;
  if (opt_.model_instruments) {
    zeta << aux_x_, aux_u_, 1.0;
  } else {
    zeta = z;
  }
  window_.add(z, zeta, dx);
  if (opt_.learner == ModalLearner::kQLearning) {
    keep_window_sample(dx_prev_, u_prev_);
    aux_xs_.push_back(aux_x_);
    aux_us_.push_back(aux_u_);
    if (aux_xs_.size() > xs_.size()) {
      aux_xs_.pop_front();
      aux_us_.pop_front();
    }
  }
  if (opt_.model_instruments) aux_x_ = aux_Ad_ * aux_x_ + aux_Bd_ * aux_u_;  // the instrument model at this sample
}

void ModalRL::propose_payload(double t) {
  propose_start_ = std::chrono::steady_clock::now();
  const ModalReference& ref = reference_at(t);
  const Mat none;
  const PayloadEstimate e = payload_->estimate(m_guess_);
  last_mass_ = e.mass;
  last_sigma_ = e.sigma;
  last_chi2_ = e.chi2;
  last_sigma_data_ = e.sigma_data;
  last_gain_sigma_ = kNaN;
  if (!e.ok())
    return log(t, 2, e.samples, kNaN, none, none, kNaN, kNaN, kNaN, ref,
               fmt::format("payload estimate {}: {}", to_string(e.status), e.message));
  m_guess_ = e.mass;
  // The window estimate's uncertainty from the data (the sandwich); the Cramer-Rao bound of the filter's
  // noise model (e.sigma) when the data cannot say. The belief combines the windows (PayloadTracker).
  const double sigma_window = std::isfinite(e.sigma_data) && e.sigma_data > 0 ? e.sigma_data : e.sigma;
  const PayloadBelief belief = tracker_.update(t, e.mass, sigma_window);
  last_belief_ = belief.mass;
  last_belief_sigma_ = belief.sigma;
  const double mass = belief.mass, sigma = belief.sigma;
  const Vec q_lin = design_.x_lin.head(model_.nq());
  auto design_at = [&](double m) {
    return design_arm_lqr(model_, model_.inertia_terms(payload_->payload(m)), q_lin, design_.weights, design_.T,
                          design_.hold_integrated);
  };
  const ArmLqr d = design_at(mass);
  if (!d.ok())
    return log(t, 2, e.samples, kNaN, none, none, kNaN, kNaN, kNaN, ref,
               fmt::format("DARE at the estimated payload {:.6g} kg: {}: {}", mass, to_string(d.status), d.message));
  // The gain's uncertainty: what one sigma of the payload moves it by.
  const ArmLqr d1 = design_at(std::min(mass + sigma, opt_.payload_max));
  last_gain_sigma_ = d1.ok() ? scaled_gain_error(d1.K, d.K, design_.weights) : kNaN;
  if (!(last_gain_sigma_ <= opt_.max_gain_sigma))
    return log(t, 1, e.samples, kNaN, d.K, d.P, kNaN, kNaN, kNaN, ref,
               fmt::format("the data's information is too small: payload {:.4g} +- {:.2g} kg moves the gain by "
                           "{:.2g} (scaled), above max_gain_sigma {:.2g}",
                           mass, sigma, last_gain_sigma_, opt_.max_gain_sigma));
  // Switch only on evidence: a payload change beyond 2 sigma of the estimate.
  if (std::isfinite(m_force_)) {
    if (std::abs(mass - m_force_) < 2.0 * sigma)
      return log(t, 4, e.samples, kNaN, d.K, d.P, kNaN, kNaN, kNaN, ref,
                 fmt::format("the estimate {:.4g} +- {:.2g} kg is no significant change from the payload in force {:.4g} kg",
                             mass, sigma, m_force_));
  }
  // The LQG loop with the filter at the estimate: stable at the estimate, and over the models within
  // 3 sigma stable or no less stable than the loop in force (do no harm: the arm may sit anywhere there).
  StateEstimator filter = *estimator_;
  if (!filter.set_model(d.sampled.Ad, d.sampled.Bd))
    return log(t, 2, e.samples, kNaN, d.K, d.P, kNaN, kNaN, kNaN, ref,
               fmt::format("the Kalman filter at the estimated payload {:.6g} kg has no steady state", mass));
  const ArmLqr& at = payload_->model_at(mass);
  const double rho = closed_loop_radius(at.sampled.Ad, at.sampled.Bd, d.K, filter);
  double rho_new = rho, rho_kept = 0.0;
  for (double m : {mass - 3.0 * sigma, mass + 3.0 * sigma}) {
    const ArmLqr& s = payload_->model_at(std::clamp(m, opt_.payload_min, opt_.payload_max));
    rho_new = std::max(rho_new, closed_loop_radius(s.sampled.Ad, s.sampled.Bd, d.K, filter));
    rho_kept = std::max(rho_kept, closed_loop_radius(s.sampled.Ad, s.sampled.Bd, K_, *estimator_));
  }
  if (!(rho < 1.0) || !(rho_new < 1.0 || rho_new <= rho_kept))
    return log(t, 3, e.samples, kNaN, d.K, d.P, std::max(rho, rho_new), kNaN, kNaN, ref,
               fmt::format("the LQG loop at the estimate {:.4g} kg is unstable there or within 3 sigma, and less stable "
                           "there than the loop in force (spectral radius {:.9g} at the estimate, {:.9g} against {:.9g} kept)",
                           mass, rho, rho_new, rho_kept));
  *estimator_ = filter;  // the filter at the belief, checked above; the report's rho_physics is then the new loop's
  log(t, 0, e.samples, kNaN, d.K, d.P, rho, kNaN, kNaN, ref);
  K_ = d.K;
  ++accepted_;
  m_force_ = mass;
}

void ModalRL::propose(double t) {
  propose_start_ = std::chrono::steady_clock::now();
  const int nx = static_cast<int>(K_.cols());
  const ModalReference& ref = reference_at(t);
  const TransitionSums all = window_.sum(0, static_cast<int>(blocks_));
  const int half = static_cast<int>(blocks_ / 2);
  const TransitionFit fit = fit_transitions(all, nx, 2, opt_.max_condition);
  const Mat none;
  if (!fit.ok) return log(t, 1, all.count, fit.condition, none, none, kNaN, kNaN, kNaN, ref, fit.reason);
  const TransitionFit fa = fit_transitions(window_.sum(0, half), nx, 2, opt_.max_condition);
  const TransitionFit fb = fit_transitions(window_.sum(half, static_cast<int>(blocks_)), nx, 2, opt_.max_condition);
  const SampledLqr model = with_cost(fit.Ad, fit.Bd, design_.sampled);
  Mat K_new, P_new;
  if (opt_.learner == ModalLearner::kIdentifyDare) {
    const RiccatiResult r = solve_sampled_lqr(model);
    if (!r.ok())
      return log(t, 2, all.count, fit.condition, none, none, kNaN, kNaN, kNaN, ref,
                 fmt::format("DARE of the identified model: {}: {}", to_string(r.status), r.message));
    K_new = r.K;
    P_new = r.X;
  } else {
    std::string why;
    if (!propose_model_free(fit, K_new, P_new, why))
      return log(t, 2, all.count, fit.condition, none, none, kNaN, kNaN, kNaN, ref, why);
  }
  // Safety: the proposal must stabilise every identified model of the window.
  // Every cost below is +inf when the gain does not stabilise the model (the Stein equation's own check),
  // so the costs are the stability checks of the state feedback too.
  const bool halves = fa.ok && fb.ok;
  const SampledLqr ma = halves ? with_cost(fa.Ad, fa.Bd, design_.sampled) : model;
  const SampledLqr mb = halves ? with_cost(fb.Ad, fb.Bd, design_.sampled) : model;
  const double J_new = cost_or_inf(model, K_new, Sigma_), J_new_a = cost_or_inf(ma, K_new, Sigma_),
               J_new_b = cost_or_inf(mb, K_new, Sigma_);
  // With a Kalman filter the loop that must stay stable is the LQG one (filter at its own model): a
  // filter model that no longer matches the arm can destabilise the nearly uncontrollable high mode
  // even where the state feedback alone would not (measured after the payload step, docs/LEARNING.md).
  double rho = closed_loop_radius(fit.Ad, fit.Bd, K_new, *estimator_);
  if (!estimator_->ideal() && halves)
    for (const auto* f : {&fa, &fb}) rho = std::max(rho, closed_loop_radius(f->Ad, f->Bd, K_new, *estimator_));
  if (!(rho < 1.0) || std::isinf(J_new) || std::isinf(J_new_a) || std::isinf(J_new_b))
    return log(t, 3, all.count, fit.condition, K_new, P_new, rho, kNaN, kNaN, ref,
               "the proposal does not stabilise the identified models");
  // The gain in force stabilised the arm that produced the data: a model that says otherwise is wrong.
  const double J_cur = cost_or_inf(model, K_, Sigma_);
  if (std::isinf(J_cur))
    return log(t, 5, all.count, fit.condition, K_new, P_new, rho, kNaN, kNaN, ref,
               "the identified model contradicts the data (the gain in force is unstable on it)");
  // Predicted improvement on the whole window's model against its spread between the halves.
  const double improvement = J_cur - J_new;
  double spread = std::numeric_limits<double>::infinity();
  bool both_halves = true;
  if (halves) {
    const double da = cost_or_inf(ma, K_, Sigma_) - J_new_a;
    const double db = cost_or_inf(mb, K_, Sigma_) - J_new_b;
    spread = std::isinf(da) && std::isinf(db) ? 0.0 : std::abs(da - db);
    both_halves = da > 0 && db > 0;
  }
  // The actor's step is local to the gain in force: it is trusted only where each half's model agrees
  // that it descends (a window across a payload step otherwise proposes steps far from either optimum).
  const bool local_step = opt_.learner == ModalLearner::kActorCritic;
  const bool accept = improvement > 0 && improvement > spread && (!local_step || both_halves);
  log(t, accept ? 0 : 4, all.count, fit.condition, K_new, P_new, rho, improvement, spread, ref,
      accept ? std::string() : std::string("the predicted improvement does not exceed its split-window spread"));
  if (accept) {
    K_ = K_new;
    ++accepted_;
    if (opt_.adapt_filter && estimator_->set_model(fit.Ad, fit.Bd)) {
      aux_Ad_ = fit.Ad;
      aux_Bd_ = fit.Bd;
    }
  }
}

bool ModalRL::propose_model_free(const TransitionFit& fit, Mat& K_new, Mat& P_new, std::string& why) const {
  auto fail = [&](std::string reason) {
    why = std::move(reason);
    return false;
  };
  // q_learning and actor_critic, in the LQR scales (x~ = x / x_scale, u~ = u / u_scale), from the current gain.
  const Vec& xs = design_.weights.x_scale;
  const Vec& us = design_.weights.u_scale;
  ScaledWindow w = scaled_window();
  const Mat Qs = xs.asDiagonal() * design_.sampled.Qd * xs.asDiagonal();
  const Mat Rs = us.asDiagonal() * design_.sampled.Rd * us.asDiagonal();
  const Mat Ks = us.cwiseInverse().asDiagonal() * K_ * xs.asDiagonal();
  Mat Kn, Pn;
  if (opt_.learner == ModalLearner::kActorCritic) {
    // Critic: the Q-function of the gain in force by least-squares TD; actor: one Gauss-Newton step.
    if (opt_.critic_model_targets) {
      // The window model's prediction, in the scaled coordinates: x~' = S^-1 A^ S x~ + S^-1 B^ Su u~.
      const Mat As = xs.cwiseInverse().asDiagonal() * fit.Ad * xs.asDiagonal();
      const Mat Bs = xs.cwiseInverse().asDiagonal() * fit.Bd * us.asDiagonal();
      w.Xn = As * w.X + Bs * w.U;
    }
    QCriticOptions co;
    co.affine = opt_.critic_affine;
    co.horizon = opt_.critic_horizon;
    const QCritic critic = evaluate_q_function(w.X, w.U, w.Xn, Qs, Rs, Ks, co);
    if (!critic.ok) return fail("critic: " + critic.reason);
    Kn = actor_step(Ks, critic, opt_.actor_step);
    Pn = critic.P;
  } else {
    LearnSettings s;
    s.max_iterations = opt_.q_iterations;
    s.tol = 1e-9;
    s.rank_tol = 1e-12;
    const LearnTrace tr = learn_q_batch(w.X, w.U, w.Xn, Qs, Rs, 1.0, Ks, s, opt_.model_instruments ? &w.iv : nullptr);
    if (tr.iterates.empty() || !tr.ok()) return fail("q-learning: " + tr.status_text());
    Kn = tr.iterates.back().K;
    Pn = tr.iterates.back().P;
  }
  K_new = us.asDiagonal() * Kn * xs.cwiseInverse().asDiagonal();
  P_new = xs.cwiseInverse().asDiagonal() * Pn * xs.cwiseInverse().asDiagonal();
  return true;
}

void ModalRL::keep_window_sample(const Vec& x, const Vec& u) {
  xs_.push_back(x);
  us_.push_back(u);
  if (xs_.size() > static_cast<size_t>(per_block_ * blocks_) + 1) {
    xs_.pop_front();
    us_.pop_front();
  }
}

ModalRL::ScaledWindow ModalRL::scaled_window() const {
  const Vec& xs = design_.weights.x_scale;
  const Vec& us = design_.weights.u_scale;
  const auto nx = static_cast<Eigen::Index>(xs.size());
  const long N = static_cast<long>(xs_.size()) - 1;
  const bool iv = aux_xs_.size() == xs_.size();
  const long Ni = iv ? N : 0;
  ScaledWindow w{Mat(nx, N), Mat(2, N), Mat(nx, N), QInstruments{Mat(nx, Ni), Mat(2, Ni), Mat(nx, Ni)}};
  for (long k = 0; k < N; ++k) {
    const auto i = static_cast<size_t>(k);
    w.X.col(k) = xs_[i].cwiseQuotient(xs);
    w.U.col(k) = us_[i].cwiseQuotient(us);
    w.Xn.col(k) = xs_[i + 1].cwiseQuotient(xs);
    if (!iv) continue;
    w.iv.X.col(k) = aux_xs_[i].cwiseQuotient(xs);
    w.iv.U.col(k) = aux_us_[i].cwiseQuotient(us);
    w.iv.Xn.col(k) = aux_xs_[i + 1].cwiseQuotient(xs);
  }
  return w;
}

void ModalRL::log(double t, int code, long samples, double condition, const Mat& K_new, const Mat& P_new,
                  double rho_id, double improvement, double spread, const ModalReference& ref, std::string reason) {
  reasons_.push_back(std::move(reason));
  const auto report_start = std::chrono::steady_clock::now();
  const int nx = static_cast<int>(K_.cols());
  const bool have = K_new.size() > 0 && ref.K.size() > 0;
  std::vector<double> row{t, ref.payload_mass, static_cast<double>(samples), condition, code == 0 ? 1.0 : 0.0,
                          static_cast<double>(code), static_cast<double>(accepted_ + (code == 0 ? 1 : 0)), rho_id};
  row.push_back(have ? closed_loop_radius(ref.sampled.Ad, ref.sampled.Bd, K_new, *estimator_) : kNaN);
  row.push_back(improvement);
  row.push_back(spread);
  row.push_back(have ? (K_new - ref.K).norm() / ref.K.norm() : kNaN);
  row.push_back(have ? scaled_gain_error(K_new, ref.K, design_.weights) : kNaN);
  row.push_back(have && P_new.size() ? (P_new - ref.P).norm() / ref.P.norm() : kNaN);
  row.push_back(have && P_new.size() ? scaled_value_error(P_new, ref.P, design_.weights) : kNaN);
  row.push_back(have ? cost_or_inf(ref.sampled, K_new, Sigma_) / ref.cost - 1.0 : kNaN);
  row.push_back(ref.K.size() ? cost_or_inf(ref.sampled, K_, Sigma_) / ref.cost - 1.0 : kNaN);
  // The proposal's own cost (fit, DARE or Q-learning, checks), without this report's reference figures.
  row.push_back(std::chrono::duration<double>(report_start - propose_start_).count());
  for (const Mat* M : {&K_new, &ref.K})
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < nx; ++j) row.push_back(M->size() ? (*M)(i, j) : kNaN);
  for (double v : {last_mass_, last_sigma_, last_gain_sigma_, last_chi2_, last_sigma_data_, last_belief_, last_belief_sigma_})
    row.push_back(v);
  updates_.rows.push_back(std::move(row));
}

Mat ModalRL::recorded_states() const {
  Mat X(design_.x_lin.size(), static_cast<Eigen::Index>(rec_x_.size()));
  for (size_t k = 0; k < rec_x_.size(); ++k) X.col(static_cast<Eigen::Index>(k)) = rec_x_[k];
  return X;
}

Mat ModalRL::recorded_inputs() const {
  Mat U(2, static_cast<Eigen::Index>(rec_u_.size()));
  for (size_t k = 0; k < rec_u_.size(); ++k) U.col(static_cast<Eigen::Index>(k)) = rec_u_[k];
  return U;
}

std::vector<std::string> ModalRL::internal_names() const {
  std::vector<std::string> names{"rl_updates", "rl_k_err", "rl_cost_gap", "est_tip1", "est_tip2"};
  const auto meas = estimator_->measurement_names();
  names.insert(names.end(), meas.begin(), meas.end());
  return names;
}

void ModalRL::internals(std::vector<double>& out) const {
  const ModalReference& ref = reference_at(t_now_);
  out.assign(5, kNaN);
  out[0] = accepted_;
  if (ref.K.size()) {
    // The gain changes only at accepted proposals and the reference at payload steps: cache.
    if (cache_ref_ != &ref || cache_accepted_ != accepted_) {
      cache_ref_ = &ref;
      cache_accepted_ = accepted_;
      cache_err_ = scaled_gain_error(K_, ref.K, design_.weights);
      cache_gap_ = cost_or_inf(ref.sampled, K_, Sigma_) / ref.cost - 1.0;
    }
    out[1] = cache_err_;
    out[2] = cache_gap_;
  }
  if (xhat_.size()) {
    const Vec2 w = model_.tip_deflections(xhat_.head(model_.nq()));
    out[3] = w(0);
    out[4] = w(1);
  }
  estimator_->append_measurement(out);
}

}  // namespace flexarm
