#include "flexarm/identification/greybox_job.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <mutex>
#include <random>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "flexarm/core/error.hpp"
#include "flexarm/core/parallel.hpp"
#include "flexarm/identification/subspace.hpp"
#include "flexarm/model/arm_dynamics.hpp"

namespace flexarm {
namespace {

GreyBoxData slice(const GreyBoxJob& job, Eigen::Index a, Eigen::Index b) {
  GreyBoxData d;
  d.dt = job.dt;
  d.outputs = job.outputs;
  d.u = job.u.middleRows(a, b - a);
  d.y = job.y.middleRows(a, b - a);
  return d;
}

/// Starts 1 … K−1 (start 0 is the problem's values): a seeded Latin hypercube in log space over
/// [nominal / 3, 3 nominal] (each parameter's range cut into K − 1 strata, one start per stratum, the
/// strata shuffled per parameter), clipped to the bounds; uniform over [0, 3 scale] when the nominal
/// value is 0. Space-filling: every parameter is tried low, middle and high, whatever K.
std::vector<Vec> start_design(const GreyBoxModel& m, std::uint64_t seed, int K) {
  std::vector<Vec> out;
  if (K <= 1) return out;
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32)};
  std::mt19937_64 gen(seq);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const int n = K - 1;
  out.assign(static_cast<size_t>(n), Vec(m.np()));
  std::vector<int> strata(static_cast<size_t>(n));
  for (int i = 0; i < m.np(); ++i) {
    for (int k = 0; k < n; ++k) strata[static_cast<size_t>(k)] = k;
    std::shuffle(strata.begin(), strata.end(), gen);
    const auto& g = m.parameters()[static_cast<size_t>(i)];
    for (int k = 0; k < n; ++k) {
      const double u = (strata[static_cast<size_t>(k)] + U(gen)) / n;
      const double x = g.nominal > 0 ? g.nominal * std::pow(9.0, u - 0.5) : 3 * g.scale * u;
      out[static_cast<size_t>(k)](i) = std::clamp(x, g.lower, g.upper);
    }
  }
  return out;
}

/// One identification run: the estimation and validation parts, the fit options, the model (rebuilt at
/// each mode-basis refit) and the progress reports.
class GreyBoxRun {
 public:
  explicit GreyBoxRun(const GreyBoxJob& job) : job_(job), t0_(std::chrono::steady_clock::now()) {
    if (!(job.dt > 0)) throw InputError("grey-box identification needs the sample time in seconds (a time column t, or the option dt)");
    if (!(job.split > 0 && job.split < 1)) throw InputError(fmt::format("option split must be in (0, 1), got {}", job.split));
    if (job.u.cols() != 2) throw InputError(fmt::format("option inputs: the grey-box model has the two joint torques as inputs, got {} column(s)", job.u.cols()));
    if (job.starts < 1) throw InputError(fmt::format("option starts must be >= 1, got {}", job.starts));
    model_ = std::make_unique<GreyBoxModel>(job.plant, job.keys);
    (void)model_->output_matrix(job.outputs);  // unknown outputs are refused here
    user_params_ = model_->parameters();      // the bounds the user's plant sets
    N_ = job.y.rows();
    ne_ = static_cast<Eigen::Index>(std::floor(job.split * static_cast<double>(N_)));
    if (ne_ < 2 * job.segment_samples || N_ - ne_ < job.segment_samples)
      throw InputError(fmt::format("the record has {} samples: with split {} the estimation part ({}) needs at least two "
                                   "segments of {} and the validation part ({}) one",
                                   N_, job.split, ne_, job.segment_samples, N_ - ne_));
    est_ = slice(job, 0, ne_);
    val_ = slice(job, ne_, N_);
    opt_.segment_samples = job.segment_samples;
    opt_.threads = job.threads;
    opt_.linear_solver = job.linear_solver;
    opt_.derivatives = job.derivatives;
    opt_.stop = job.stop;
    if (const std::string why = opt_.invalid_reason(); !why.empty()) throw InputError(why);
  }

  GreyBoxReport run() {
    rep_.n_estimation = static_cast<int>(ne_);
    rep_.n_validation = static_cast<int>(N_ - ne_);
    fit_from_starts();
    solve_mode_basis();
    rep_.protocol = fmt::format(
        "estimation on samples 1-{} ({} s), validation on {}-{}; multiple shooting over segments of {} samples with "
        "their initial states estimated; RK4 with {} substeps per {} s sample (torques held); outputs scaled by their "
        "standard deviation; {} start(s) (1: the problem's values; the others a Latin hypercube over [value / 3, "
        "3 value]); continuity weight in stages {}; validation: free run from an initial state fitted by least "
        "squares on the validation part",
        ne_, static_cast<double>(ne_) * job_.dt, ne_ + 1, N_, job_.segment_samples, rep_.fit.substeps, job_.dt, job_.starts,
        fmt::join(opt_.continuity_weights, ", "));
    fit_halves();
    validate_held_out();
    describe_identified();
    rep_.reasons = greybox_reasons(rep_, job_.keys, user_params_, job_.acceptance);
    rep_.status = rep_.reasons.empty() ? IdentifyStatus::kOk : rep_.reasons.front().status;
    rep_.message = rep_.reasons.empty() ? std::string() : rep_.reasons.front().message;
    rep_.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    return std::move(rep_);
  }

 private:
  /// Every fit reports under its name (the starts from several threads: one at a time).
  std::function<void(int, int, double)> progress(std::string which) {
    if (!job_.on_progress) return {};
    return [this, which = std::move(which)](int stage, int it, double cost) {
      const std::lock_guard<std::mutex> lock(progress_mutex_);
      job_.on_progress({which, stage, it, cost, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count()});
    };
  }

  /// A warm fit: from a fit of the same record's states (all of them, or a run of them), at the same
  /// scales, at the last weight only (the segments are joined already).
  GreyBoxFitOptions warm_from(const GreyBoxFit& f, std::vector<Vec> states, std::string which) {
    GreyBoxFitOptions warm = opt_;
    warm.segment_states = std::move(states);
    warm.state_scale = f.state_scale;
    warm.continuity_weights = {opt_.continuity_weights.back()};
    warm.on_iteration = progress(std::move(which));
    return warm;
  }

  /// Multi-start, the starts in parallel (each fit on its share of the threads): start 0 at the problem's
  /// values, the others a space-filling design. The best start: the lowest cost among the converged ones
  /// (any if none converged); the spread of the best starts (compared with sigma by greybox_reasons).
  void fit_from_starts() {
    std::vector<Vec> start_values{model_->nominal_values()};
    for (auto& v : start_design(*model_, job_.seed, job_.starts)) start_values.push_back(std::move(v));
    std::vector<GreyBoxFit> start_fits(start_values.size());
    const unsigned threads = std::max(1u, job_.threads);
    const unsigned workers = std::min<unsigned>(threads, static_cast<unsigned>(start_values.size()));
    parallel_for(start_values.size(), workers, [&](std::size_t s) {
      GreyBoxFitOptions o = opt_;
      o.threads = std::max(1u, threads / workers);
      o.on_iteration = progress(fmt::format("start {}/{}", s + 1, job_.starts));
      start_fits[s] = fit_greybox(*model_, est_, start_values[s], o);
    });
    auto rank = [](const GreyBoxFit& f) { return std::make_pair(!f.converged, f.cost); };
    for (size_t s = 0; s < start_fits.size(); ++s) {
      const GreyBoxFit& f = start_fits[s];
      rep_.starts.push_back({start_values[s], f.values, f.cost, f.converged, f.iterations});
      if (s == 0 || rank(f) < rank(rep_.fit)) rep_.fit = f;
    }
    rep_.start_spread = Vec::Constant(model_->np(), std::nan(""));  // unknown unless the best start converged
    if (!rep_.fit.converged) return;
    Vec lo = rep_.fit.values, hi = rep_.fit.values;
    for (size_t s = 0; s < rep_.starts.size(); ++s) {
      const auto& st = rep_.starts[s];
      if (!st.converged || st.cost > rep_.fit.cost * (1 + job_.acceptance.start_cost_rel)) continue;
      rep_.best_starts.push_back(static_cast<int>(s));
      lo = lo.cwiseMin(st.values);
      hi = hi.cwiseMax(st.values);
    }
    rep_.start_spread = hi - lo;
  }

  /// A consistent mode basis. The model's clamped-mass modes are those of the problem's payload; when
  /// the payload is estimated, the fit at a fixed basis describes an arm whose modes belong to another
  /// payload, and the difference is traded against the other parameters (biased EI and damping). So the
  /// basis payload b is solved for: g(b) = the payload the fit estimates with the modes of b, and
  /// b = g(b) (to 1e-6 relative or sigma/100) is the consistent estimate (the model that would simulate
  /// it). g is a contraction with slope about 0.5 here (plain iteration gains one bit per refit), so the
  /// fixed point is found by the secant method on r(b) = g(b) - b, per payload parameter, from b0 = the
  /// problem's value, b1 = g(b0).
  void solve_mode_basis() {
    std::vector<int> payload_index;
    for (int i = 0; i < model_->np(); ++i)
      if (job_.keys[static_cast<size_t>(i)].rfind("plant.payload.", 0) == 0) payload_index.push_back(i);
    if (payload_index.empty()) return;
    Vec b_prev = model_->nominal_values(), r_prev = rep_.fit.values - b_prev;
    Vec b = rep_.fit.values;
    std::string path = fmt::format("{:.6g} -> {:.6g}", b_prev(payload_index[0]), b(payload_index[0]));
    int refits = 0;
    bool settled = false;
    while (refits < 8 && !settled) {
      Vec at = rep_.fit.values;  // the other parameters at their latest estimate, the payload at the basis b
      for (const int i : payload_index) at(i) = b(i);
      model_ = std::make_unique<GreyBoxModel>(model_->plant_with(at), job_.keys, user_params_);  // the user's box
      // From the latest fit's segment states: the refit only moves them a little.
      GreyBoxFit f = fit_greybox(*model_, est_, at,
                                 warm_from(rep_.fit, rep_.fit.segment_states, fmt::format("mode basis refit {}", refits + 1)));
      ++refits;
      settled = f.converged;
      const bool pinned = payload_pinned(f.values, b, payload_index);
      Vec b_next = b;
      for (const int i : payload_index) {
        const auto& g = model_->parameters()[static_cast<size_t>(i)];
        const double r = f.values(i) - b(i);
        // Settled when the basis is off by 1e-6 relative, or by a hundredth of the estimate's own sigma
        // (beyond that the refit's convergence tolerance, not the basis, moves the estimate).
        const double sigma = f.sigma.size() > i && std::isfinite(f.sigma(i)) ? f.sigma(i) : 0.0;
        settled = settled && std::abs(r) <= std::max(1e-6 * std::max(std::abs(b(i)), g.scale), 1e-2 * sigma);
        const double slope = (r - r_prev(i)) / (b(i) - b_prev(i));
        // Secant step where the slope is that of a contraction's residual (g' < 1), else a plain step.
        const double step = std::isfinite(slope) && slope < -0.05 ? -r / slope : r;
        b_next(i) = std::clamp(b(i) + step, g.lower, g.upper);
        r_prev(i) = r;
      }
      path += fmt::format(" | basis {:.6g}: {:.6g}", b(payload_index[0]), f.values(payload_index[0]));
      b_prev = b;
      b = b_next;
      rep_.fit = std::move(f);
      if (pinned) {
        path += " (at its bound)";
        settled = true;
      }
    }
    rep_.notes.push_back(fmt::format("mode basis solved for the estimated {} ({} refit(s){}): {}",
                                     job_.keys[static_cast<size_t>(payload_index[0])], refits, settled ? "" : ", NOT settled", path));
    if (!settled) {
      rep_.fit.converged = false;
      rep_.fit.message = "the mode basis did not settle at the estimated payload in 8 refits";
    }
  }

  /// A payload pinned at a bound of the box with the basis at that bound is a fixed point too: the data
  /// want it beyond the box (at_bound says so); no further refit can move it.
  bool payload_pinned(const Vec& values, const Vec& basis, const std::vector<int>& payload_index) const {
    bool pinned = true;
    for (const int i : payload_index) {
      const auto& g = model_->parameters()[static_cast<size_t>(i)];
      const double tol = job_.acceptance.bound_rel * g.scale;
      const bool low = values(i) <= g.lower + tol && basis(i) <= g.lower + tol;
      const bool high = values(i) >= g.upper - tol && basis(i) >= g.upper - tol;
      pinned = pinned && (low || high);
    }
    return pinned;
  }

  /// Split-record check: each half of the estimation part alone, from the best estimate. The cut is on a
  /// segment boundary, so each half's segments are the full fit's and start from its states.
  void fit_halves() {
    const Eigen::Index L = job_.segment_samples, h = (ne_ / 2 / L) * L;
    if (!(h >= 2 * L && ne_ - h >= 2 * L)) {
      rep_.notes.push_back("estimation part too short for the split-record check (each half needs two segments)");
      return;
    }
    const auto first_of_second = static_cast<std::ptrdiff_t>(h / L);
    for (int k = 0; k < 2; ++k) {
      const auto& all = rep_.fit.segment_states;
      std::vector<Vec> states = k == 0 ? std::vector<Vec>(all.begin(), all.begin() + first_of_second)
                                       : std::vector<Vec>(all.begin() + first_of_second, all.end());
      rep_.halves.push_back(fit_greybox(*model_, slice(job_, k * h, k == 0 ? h : ne_), rep_.fit.values,
                                        warm_from(rep_.fit, std::move(states), fmt::format("half {}/2", k + 1))));
    }
  }

  /// Validation: free run over the held-out part, from the estimation fit's trajectory continued to the
  /// first held-out sample (its last segment run to the end of the estimation part), refined by least
  /// squares on the held-out part.
  void validate_held_out() {
    const GreyBoxModel& model = *model_;
    Vec x_end = rep_.fit.segment_states.back();
    const Eigen::Index last_cut = (static_cast<Eigen::Index>(rep_.fit.segment_states.size()) - 1) * job_.segment_samples;
    bool continued = true;
    for (Eigen::Index k = last_cut; k < ne_ && continued; ++k)
      continued = model.step(rep_.fit.values.data(), x_end, Vec2(job_.u(k, 0), job_.u(k, 1)), job_.dt, rep_.fit.substeps);
    rep_.x0_validation = fit_greybox_initial_state(model, rep_.fit.values, val_, rep_.fit.substeps, continued ? x_end : Vec());
    const Mat C = model.output_matrix(job_.outputs);
    const auto sim = simulate_greybox(model, rep_.fit.values, rep_.x0_validation, val_.u, job_.dt, rep_.fit.substeps, C);
    rep_.y_validation = val_.y;
    if (sim) {
      rep_.yhat_validation = *sim;
      rep_.fit_validation = fit_percent(val_.y, *sim);
      rep_.vaf_validation = vaf_percent(val_.y, *sim);
    } else {
      rep_.notes.push_back("the validation free run left the model's range (inertia not positive definite)");
    }
  }

  /// The identified plant and its clamped-mass and locked-joint frequencies.
  void describe_identified() {
    rep_.identified = model_->plant_with(rep_.fit.values);
    const ArmModel idm(rep_.identified);
    rep_.clamped_hz.resize(2);
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < idm.n_modes(i); ++j)
        rep_.clamped_hz[static_cast<size_t>(i)].push_back(idm.modes(i).omega[static_cast<size_t>(j)] / (2 * M_PI));
    rep_.locked_hz = locked_joint_frequencies_hz(idm, idm.nominal_inertia(), Vec::Zero(idm.nq()));
  }

  const GreyBoxJob& job_;
  const std::chrono::steady_clock::time_point t0_;
  std::unique_ptr<GreyBoxModel> model_;
  std::vector<GreyParameter> user_params_;
  Eigen::Index N_{0}, ne_{0};
  GreyBoxData est_, val_;
  GreyBoxFitOptions opt_;
  std::mutex progress_mutex_;
  GreyBoxReport rep_;
};

}  // namespace

std::string GreyBoxFitOptions::invalid_reason() const {
  if (segment_samples < 2) return fmt::format("option segment_samples must be >= 2, got {}", segment_samples);
  if (derivatives != "analytic" && derivatives != "jets")
    return fmt::format("option derivatives: '{}' is not analytic or jets", derivatives);
  if (linear_solver != "dense_qr" && linear_solver != "dense_schur" && linear_solver != "sparse_schur")
    return fmt::format("option linear_solver: '{}' is not dense_qr, dense_schur or sparse_schur", linear_solver);
  if (continuity_weights.empty()) return "option continuity_weights: no stage";
  for (const double w : continuity_weights)
    if (!(w > 0 && std::isfinite(w))) return fmt::format("option continuity_weights: {} is not a finite weight > 0", w);
  if (max_iterations < 1) return fmt::format("option max_iterations must be >= 1, got {}", max_iterations);
  return {};
}

GreyBoxReport run_greybox_identification(const GreyBoxJob& job) { return GreyBoxRun(job).run(); }

std::vector<IdentifyReason> greybox_reasons(const GreyBoxReport& r, const std::vector<std::string>& keys,
                                            const std::vector<GreyParameter>& params, const IdentifyAcceptance& a) {
  std::vector<IdentifyReason> out;
  const auto np = static_cast<Eigen::Index>(params.size());
  if (!r.fit.converged) out.push_back({IdentifyStatus::kNotConverged, r.fit.message});
  if (r.fit_validation.size() == 0 || !r.fit_validation.allFinite())
    out.push_back({IdentifyStatus::kValidationFailed, "the validation free run left the model's range"});
  auto at_bound = [&](Eigen::Index i) {
    const auto& g = params[static_cast<size_t>(i)];
    const double v = r.fit.values(i), tol = a.bound_rel * g.scale;
    return v <= g.lower + tol || v >= g.upper - tol;
  };
  // No covariance: a parameter off its bounds without a sigma (one at a bound has none by design).
  bool missing = r.fit.sigma.size() != np || r.fit.values.size() != np;
  for (Eigen::Index i = 0; i < np && !missing; ++i) missing = !std::isfinite(r.fit.sigma(i)) && !at_bound(i);
  if (missing) out.push_back({IdentifyStatus::kNoCovariance, r.fit.covariance_note});
  if (r.fit.values.size() != np) return out;
  for (Eigen::Index i = 0; i < np; ++i) {
    const auto& g = params[static_cast<size_t>(i)];
    const double v = r.fit.values(i), tol = a.bound_rel * g.scale;
    if (at_bound(i))
      out.push_back({IdentifyStatus::kAtBound, fmt::format("{} = {:.6g} is at its {} bound {:.6g} (the data want it beyond; "
                                                           "its sigma is not an uncertainty)",
                                                           keys[static_cast<size_t>(i)], v, v <= g.lower + tol ? "lower" : "upper",
                                                           v <= g.lower + tol ? g.lower : g.upper)});
  }
  if (r.halves.size() == 2 && r.halves[0].values.size() == np && r.halves[1].values.size() == np) {
    for (Eigen::Index i = 0; i < np; ++i) {
      if (at_bound(i)) continue;  // held at the bound in the halves too: at_bound has said it
      const double d = std::abs(r.halves[0].values(i) - r.halves[1].values(i));
      const double s0 = r.halves[0].sigma.size() == np ? r.halves[0].sigma(i) : NAN;
      const double s1 = r.halves[1].sigma.size() == np ? r.halves[1].sigma(i) : NAN;
      const double floor =
          a.split_resolution_rel * std::max(std::abs(r.halves[0].values(i)), std::abs(r.halves[1].values(i)));
      const double z = d / std::sqrt(s0 * s0 + s1 * s1 + floor * floor);
      if (!(z <= a.split_sigmas))  // NaN (a half without covariance) counts as disagreeing
        out.push_back({IdentifyStatus::kSplitInconsistent,
                       fmt::format("{}: the record's halves give {:.6g} and {:.6g}, {} sigma apart (their own sigma, and "
                                   "a resolution of {} of the value; above {})",
                                   keys[static_cast<size_t>(i)], r.halves[0].values(i), r.halves[1].values(i),
                                   std::isfinite(z) ? fmt::format("{:.3g}", z) : std::string("an unknown number of"),
                                   a.split_resolution_rel, a.split_sigmas)});
    }
  }
  // The starts (fitted at the first mode basis, so compared with each other): any of about the best
  // start's cost that ends elsewhere means the record does not pin the parameters down.
  size_t best = r.starts.size();
  for (size_t k = 0; k < r.starts.size(); ++k)
    if (r.starts[k].converged && r.starts[k].values.size() == np && (best == r.starts.size() || r.starts[k].cost < r.starts[best].cost))
      best = k;
  if (best < r.starts.size() && r.fit.sigma.size() == np && r.fit.sigma.allFinite())
    for (size_t k = 0; k < r.starts.size(); ++k) {
      const auto& st = r.starts[k];
      if (k == best || !st.converged || st.values.size() != np || st.cost > r.starts[best].cost * (1 + a.start_cost_rel)) continue;
      for (Eigen::Index i = 0; i < np; ++i) {
        const double z = std::abs(st.values(i) - r.starts[best].values(i)) / r.fit.sigma(i);
        if (z > a.start_sigmas) {
          out.push_back({IdentifyStatus::kStartsDisagree,
                         fmt::format("start {} ends at {} = {:.6g}, {:.3g} sigma from start {}'s {:.6g} at a cost within {} % of it",
                                     k, keys[static_cast<size_t>(i)], st.values(i), z, best, r.starts[best].values(i),
                                     100 * a.start_cost_rel)});
          break;
        }
      }
    }
  for (Eigen::Index i = 0; i < r.fit_validation.size(); ++i)
    if (std::isfinite(r.fit_validation(i)) && r.fit_validation(i) < a.min_fit_percent)
      out.push_back({IdentifyStatus::kPoorValidation,
                     fmt::format("output {}: held-out FIT {:.3g} % is below {} %", i + 1, r.fit_validation(i), a.min_fit_percent)});
  return out;
}

}  // namespace flexarm
