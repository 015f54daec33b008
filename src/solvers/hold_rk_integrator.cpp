#include "solvers/hold_rk_integrator.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "flexarm/core/error.hpp"

namespace flexarm::solvers {
namespace {

constexpr double kSafety = 0.9, kGrowth = 10.0, kShrink = 0.2, kStretch = 1.1;
constexpr int kMaxFailuresPerStep = 50;

OdeStatus success() { return {0, "HOLD_RK_SUCCESS", {}}; }
OdeStatus failure(int flag, const char* name, std::string message) { return {flag, name, std::move(message)}; }

}  // namespace

HoldRkIntegrator::HoldRkIntegrator(OdeSystem& system, int n, const ErkOptions& options)
    : sys_(system),
      n_(n),
      tab_(erk_butcher_table(options.table)),
      fsal_(tab_.fsal()),
      rtol_(options.rtol),
      atol_(options.atol),
      max_steps_(options.max_steps),
      y0_(Vec::Zero(n)),
      y1_(Vec::Zero(n)),
      f0_(Vec::Zero(n)),
      f1_(Vec::Zero(n)),
      K_(Mat::Zero(n, tab_.stages)),
      ytmp_(Vec::Zero(n)),
      yerr_(Vec::Zero(n)) {}

double HoldRkIntegrator::wrms(const Vec& v, const Vec& ref) const {
  double s = 0.0;
  for (int i = 0; i < n_; ++i) {
    const double w = v(i) / (rtol_ * std::abs(ref(i)) + atol_);
    s += w * w;
  }
  return std::sqrt(s / n_);
}

OdeStatus HoldRkIntegrator::reinit(double t0, const Vec& y0) {
  FLEXARM_CHECK(y0.size() == n_, "state size mismatch");
  if (started_) ++stats_.reinits;
  started_ = true;
  t0_ = t1_ = t0;
  y1_ = y0;
  have_step_ = false;
  f1_valid_ = false;
  const int flag = sys_.rhs(t0, y1_.data(), f1_.data());
  ++stats_.rhs_evals;
  if (flag != 0) return failure(-1, "HOLD_RK_FIRST_RHS_FAIL", fmt::format("the right-hand side failed at t = {}", t0));
  f1_valid_ = true;
  if (h_ <= 0.0) {  // first start: Hairer's estimate h0 = 0.01 ||y|| / ||f|| in the error weights
    const double d0 = wrms(y1_, y1_), d1 = wrms(f1_, y1_);
    h_ = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
  }
  return success();
}

OdeStatus HoldRkIntegrator::input_changed(double t, const Vec& y) {
  if (f1_valid_ && t == t1_ && y.size() == n_ && y == y1_ && sys_.rhs_after_input_change(f1_.data())) {
    ++stats_.input_updates;
    have_step_ = false;  // the interpolant belongs to the old input
    return success();
  }
  return reinit(t, y);
}

int HoldRkIntegrator::attempt(double h, double& err_norm) {
  const int s = tab_.stages;
  K_.col(0) = f1_;
  double* yt = ytmp_.data();
  const double* y = y1_.data();
  for (int i = 1; i < s; ++i) {
    for (int k = 0; k < n_; ++k) yt[k] = y[k];
    for (int j = 0; j < i; ++j) {
      const double a = h * tab_.A(i, j);
      if (a == 0.0) continue;
      const double* kj = K_.col(j).data();
      for (int k = 0; k < n_; ++k) yt[k] += a * kj[k];
    }
    const int flag = sys_.rhs(t1_ + tab_.c(i) * h, yt, K_.col(i).data());
    ++stats_.rhs_evals;
    if (flag != 0) return flag;
  }
  // The solution: for a first-same-as-last table it is the last stage's argument (bitwise, so the
  // system's last evaluation is at the step's end); else the b-weighted sum.
  if (!fsal_) {
    for (int k = 0; k < n_; ++k) yt[k] = y[k];
    for (int j = 0; j < s; ++j) {
      const double bj = h * tab_.b(j);
      if (bj == 0.0) continue;
      const double* kj = K_.col(j).data();
      for (int k = 0; k < n_; ++k) yt[k] += bj * kj[k];
    }
  }
  yerr_.setZero();
  for (int j = 0; j < s; ++j) {
    const double ej = h * tab_.e(j);
    if (ej != 0.0) yerr_ += ej * K_.col(j);
  }
  err_norm = wrms(yerr_, y1_);
  if (!std::isfinite(err_norm) || !ytmp_.allFinite()) err_norm = 1e10;  // reject: too large a step
  return 0;
}

void HoldRkIntegrator::interpolate(double tout, Vec& y) const {
  const double h = t1_ - t0_;
  if (h <= 0.0) {
    y = y1_;
    return;
  }
  const double th = (tout - t0_) / h, th2 = th * th, th3 = th2 * th;
  const double h00 = 2 * th3 - 3 * th2 + 1, h10 = th3 - 2 * th2 + th, h01 = -2 * th3 + 3 * th2, h11 = th3 - th2;
  y = h00 * y0_ + (h10 * h) * f0_ + h01 * y1_ + (h11 * h) * f1_;
}

OdeStatus HoldRkIntegrator::advance(double tout, double tstop, double& t, Vec& y) {
  if (!started_) return failure(-1, "HOLD_RK_NOT_STARTED", "advance() before reinit()");
  const double eps = 1e-12 * std::max(1.0, std::abs(tstop));
  tout = std::min(tout, tstop);
  long steps_here = 0;
  while (true) {
    if (tout <= t1_ + eps) {
      if (tout >= t1_ - eps || !have_step_ || tout < t0_) {  // at the current point
        t = t1_;
        y = y1_;
      } else {  // inside the last step
        t = tout;
        interpolate(tout, y);
      }
      return success();
    }
    if (!f1_valid_) return failure(-1, "HOLD_RK_NO_START", "the right-hand side at the current point is unknown");
    const double rem = tstop - t1_;
    // The rest of the hold in one step when the proposal is within kStretch of it (the proposal aims at
    // an error of 0.9^5 = 0.59 of the tolerance, so a 10 % longer step still expects 0.95), else two
    // even steps rather than a sliver.
    double h = h_ * kStretch >= rem ? rem : h_;
    if (h < rem && h > 0.5 * rem) h = 0.5 * rem;
    int failures = 0;
    bool rejected = false;
    while (true) {
      if (++steps_here > max_steps_)
        return failure(-2, "HOLD_RK_TOO_MUCH_WORK",
                       fmt::format("{} steps without reaching t = {} (at t = {}, h = {:.3g})", max_steps_, tstop, t1_, h));
      if (h <= 1e-14 * std::max(1.0, std::abs(t1_)))
        return failure(-3, "HOLD_RK_STEP_TOO_SMALL", fmt::format("the step size fell to {:.3g} at t = {}", h, t1_));
      double err = 0.0;
      const int flag = attempt(h, err);
      if (flag < 0) return failure(-4, "HOLD_RK_RHS_FAIL", fmt::format("the right-hand side failed at t = {}", t1_));
      if (flag > 0) {  // recoverable: retry with a quarter of the step
        if (++failures > kMaxFailuresPerStep)
          return failure(-5, "HOLD_RK_REPTD_RHS_ERR", fmt::format("{} recoverable right-hand side failures at t = {}",
                                                                  failures - 1, t1_));
        h *= 0.25;
        rejected = true;
        continue;
      }
      const double fac = kSafety * std::pow(std::max(err, 1e-300), -1.0 / (tab_.embedding_order + 1));
      if (err <= 1.0) {
        h_ = h * std::min(rejected ? 1.0 : kGrowth, std::max(kShrink, fac));
        break;
      }
      ++stats_.err_test_fails;
      if (++failures > kMaxFailuresPerStep)
        return failure(-6, "HOLD_RK_ERR_FAILURE", fmt::format("{} error test failures at t = {}", failures - 1, t1_));
      h *= std::min(1.0, std::max(kShrink, fac));
      rejected = true;
    }
    // Accept: [t1_, t1_ + h] becomes the last step.
    ++stats_.steps;
    t0_ = t1_;
    t1_ = (h == rem) ? tstop : t1_ + h;
    y0_.swap(y1_);
    y1_.swap(ytmp_);
    f0_.swap(f1_);
    if (fsal_) {
      f1_ = K_.col(tab_.stages - 1);
    } else {
      const int flag = sys_.rhs(t1_, y1_.data(), f1_.data());
      ++stats_.rhs_evals;
      if (flag != 0) {
        f1_valid_ = false;
        return failure(-4, "HOLD_RK_RHS_FAIL", fmt::format("the right-hand side failed at t = {}", t1_));
      }
    }
    have_step_ = true;
  }
}

}  // namespace flexarm::solvers
