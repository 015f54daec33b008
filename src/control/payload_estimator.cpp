#include "flexarm/control/payload_estimator.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "flexarm/core/error.hpp"

namespace flexarm {

const char* to_string(PayloadEstimateStatus s) {
  switch (s) {
    case PayloadEstimateStatus::kOk: return "ok";
    case PayloadEstimateStatus::kNotConverged: return "not_converged";
    case PayloadEstimateStatus::kAtBound: return "at_bound";
    case PayloadEstimateStatus::kModelFailed: return "model_failed";
    case PayloadEstimateStatus::kTooFewSamples: return "too_few_samples";
  }
  return "?";
}

PayloadEstimator::PayloadEstimator(const ArmModel& model, const ArmLqr& design, const StateEstimator& filter,
                                   PayloadEstimatorOptions options)
    : model_(model), design_(design), filter_(filter), opt_(options) {
  FLEXARM_CHECK(!filter.ideal(), "PayloadEstimator: needs the sensors' filter");
  FLEXARM_CHECK(opt_.window > opt_.burn + 1 && opt_.burn >= 0, "PayloadEstimator: window and burn-in");
  FLEXARM_CHECK(opt_.mass_min >= 0 && opt_.mass_max > opt_.mass_min + opt_.step && opt_.step > 0,
                "PayloadEstimator: mass range");
  C_ = filter.sensors().C;
  Y_.resize(C_.rows(), opt_.window);
  X0_.resize(C_.cols(), opt_.window);
  U_.resize(2, opt_.window);
}

void PayloadEstimator::clear() {
  head_ = 0;
  count_ = 0;
}

void PayloadEstimator::add(const Vec& y, const Vec& prior, const Vec2& u) {
  Y_.col(head_) = y;
  X0_.col(head_) = prior;
  U_.col(head_) = u;
  head_ = (head_ + 1) % opt_.window;
  count_ = std::min(count_ + 1, opt_.window);
}

PayloadParams PayloadEstimator::payload(double m) const {
  PayloadParams p = model_.nominal_inertia().payload;
  p.inertia = p.mass > 0 ? p.inertia * m / p.mass : p.inertia;
  p.mass = m;
  return p;
}

const PayloadEstimator::Predictor& PayloadEstimator::predictor(double m) {
  if (auto it = cache_.find(m); it != cache_.end()) return it->second;
  Predictor c;
  c.sampled = sample_arm(model_, model_.inertia_terms(payload(m)), design_.x_lin.head(model_.nq()), design_.weights,
                         design_.T, design_.hold_integrated);
  Mat L, S;
  c.ok = filter_.filter_for(c.sampled.sampled.Ad, L, S, c.why);
  if (c.ok) {
    const Mat& Ad = c.sampled.sampled.Ad;
    c.G = Ad * L;
    c.F = Ad - c.G * C_;
    c.Sinv = S.inverse();
  }
  return cache_.emplace(m, std::move(c)).first->second;
}

const ArmLqr& PayloadEstimator::model_at(double m) { return predictor(m).sampled; }

void PayloadEstimator::replay(const Predictor& c, Mat& E) const {
  const long n = count_, first = (head_ - n + opt_.window) % opt_.window;
  E.resize(C_.rows(), n - opt_.burn);
  Vec x = X0_.col(first), e(C_.rows());
  const Mat& Bd = c.sampled.sampled.Bd;
  for (long k = 0; k < n; ++k) {
    const long i = (first + k) % opt_.window;
    e.noalias() = Y_.col(i) - C_ * x;
    if (k >= opt_.burn) E.col(k - opt_.burn) = e;
    Vec next = c.F * x;
    next.noalias() += c.G * Y_.col(i);
    next.noalias() += Bd * U_.col(i);
    x.swap(next);
  }
}

double PayloadEstimator::score_variance(const Mat& SD, const Mat& E) const {
  const Vec s = (SD.array() * E.array()).colwise().sum().transpose();
  const long n = s.size();
  double v = s.squaredNorm();
  const long lags = std::min<long>(opt_.lags, n / 4);
  for (long l = 1; l <= lags; ++l)
    v += 2.0 * (1.0 - static_cast<double>(l) / static_cast<double>(lags + 1)) * s.head(n - l).dot(s.tail(n - l));
  return std::max(v, 0.0);
}

PayloadEstimate PayloadEstimator::estimate(double m0) {
  PayloadEstimate r;
  r.samples = count_ - opt_.burn;
  if (count_ <= opt_.burn + 1) {
    r.message = fmt::format("{} samples, the burn-in alone is {}", count_, opt_.burn);
    return r;
  }
  if (cache_.size() > 64) cache_.clear();  // here only: predictor() hands out references into it
  const double lo = opt_.mass_min, hi = opt_.mass_max - opt_.step;
  double m = std::clamp(m0, lo, hi);
  Mat E0, E1;
  for (int it = 1; it <= opt_.max_iterations; ++it) {
    r.iterations = it;
    const Predictor& c0 = predictor(m);
    const Predictor& c1 = predictor(m + opt_.step);
    for (const Predictor* c : {&c0, &c1})
      if (!c->ok) {
        r.status = PayloadEstimateStatus::kModelFailed;
        r.message = fmt::format("the filter at payload {:.6g} kg: {}", c == &c0 ? m : m + opt_.step, c->why);
        return r;
      }
    replay(c0, E0);
    replay(c1, E1);
    const Mat D = (E1 - E0) / opt_.step;
    const Mat SD = c0.Sinv * D;
    const double info = (D.array() * SD.array()).sum();
    const double grad = (E0.array() * SD.array()).sum();
    const double chi = (E0.array() * (c0.Sinv * E0).array()).sum();
    r.mass = m;
    r.sigma = info > 0 ? 1.0 / std::sqrt(info) : NAN;
    r.chi2 = chi / static_cast<double>(E0.size());
    if (!std::isfinite(info) || !std::isfinite(grad)) {
      r.status = PayloadEstimateStatus::kModelFailed;
      r.message = "non-finite innovations (a measurement or torque in the window is not finite)";
      r.mass = r.sigma = r.chi2 = NAN;
      return r;
    }
    if (!(info > 0)) {
      r.status = PayloadEstimateStatus::kModelFailed;
      r.message = "the innovations do not depend on the payload (no information in the window)";
      return r;
    }
    const double step = -grad / info;
    const double next = std::clamp(m + step, lo, hi);
    if (std::abs(step) < 1e-2 * r.sigma) {
      r.status = PayloadEstimateStatus::kOk;
      r.sigma_data = std::sqrt(score_variance(SD, E0)) / info;
      return r;
    }
    if (next == m) {
      r.status = PayloadEstimateStatus::kAtBound;
      r.message = fmt::format("the estimate is at the bound {:.6g} kg of the range searched [{:.6g}, {:.6g}] kg", m,
                              opt_.mass_min, opt_.mass_max);
      return r;
    }
    m = next;
  }
  r.status = PayloadEstimateStatus::kNotConverged;
  r.message = fmt::format("Gauss-Newton did not settle in {} iterations (last {:.6g} kg, sigma {:.3g} kg)",
                          opt_.max_iterations, r.mass, r.sigma);
  return r;
}

PayloadBelief PayloadTracker::update(double t, double mass, double sigma) {
  const double w = 1.0 / (sigma * sigma);
  if (!std::isfinite(mass_) || std::abs(mass - mass_) > threshold_ * std::sqrt(sigma * sigma + 1.0 / info_)) {
    mass_ = mass;
    info_ = w;
    t_change_ = t_last_ = t;
    averaging_ = false;
    return {mass_, sigma, true};
  }
  if (!averaging_) {
    // Settling: follow the latest window; average from the first window wholly after the change.
    mass_ = mass;
    info_ = w;
    t_last_ = t;
    averaging_ = t - t_change_ >= window_ - 1e-9;
  } else if (t - t_last_ >= window_ - 1e-9) {
    mass_ = (mass_ * info_ + mass * w) / (info_ + w);
    info_ += w;
    t_last_ = t;
  }
  return belief();
}

}  // namespace flexarm
