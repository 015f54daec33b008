#include "flexarm/control/state_estimator.hpp"

#include <fmt/format.h>

#include "flexarm/core/error.hpp"

namespace flexarm {

StateEstimator::StateEstimator(const ArmModel& model, const SensorSpec& spec, const Mat& Ad, const Mat& Bd,
                               const Vec& x_lin, const Vec& x_scale, const Vec2& torque_limits, double T,
                               std::uint64_t seed, const Vec2& extra_torque_std)
    : spec_(spec), x_lin_(x_lin), x_scale_(x_scale), limits_(torque_limits), seed_(seed), rng_(seed) {
  const auto n = Ad.rows();
  if (!spec_.ideal()) {
    sensors_ = make_sensor_model(model, spec_);
    if (auto why = unobservable_mode(model, Ad, sensors_, x_scale, T); !why.empty())
      throw InputError("sensors: " + why);
    Vec2 tq(std::hypot(spec_.torque_noise[0], extra_torque_std(0)), std::hypot(spec_.torque_noise[1], extra_torque_std(1)));
    if (!(tq.minCoeff() > 0 || spec_.state_noise_fraction > 0))
      throw InputError("sensors: the filter needs a torque_noise or a state_noise_fraction > 0");
    W_ = (spec_.state_noise_fraction * x_scale).cwiseAbs2().asDiagonal();
    W_ += Bd * tq.cwiseAbs2().asDiagonal() * Bd.transpose();
    std::string why;
    if (!design(Ad, Bd, why)) throw InputError("sensors: the Kalman filter has no steady-state solution: " + why);
  }
  err_ = Vec::Zero(n);
  reset();
}

bool StateEstimator::filter_for(const Mat& Ad, Mat& L, Mat& S, std::string& why) const {
  Mat P;
  return solve_filter(Ad, P, L, S, why);
}

bool StateEstimator::solve_filter(const Mat& Ad, Mat& P, Mat& L, Mat& S, std::string& why) const {
  RiccatiProblem p;
  p.domain = TimeDomain::kDiscrete;
  p.A = Ad.transpose();
  p.B = sensors_.C.transpose();
  p.Q = W_;
  p.R = sensors_.effective_std().cwiseAbs2().asDiagonal();
  const RiccatiResult r = solve_riccati(p);
  if (!r.ok()) {
    why = fmt::format("{}: {}", to_string(r.status), r.message);
    return false;
  }
  P = r.X;
  S = sensors_.C * P * sensors_.C.transpose() + Mat(p.R);
  L = P * sensors_.C.transpose() * S.inverse();
  return true;
}

bool StateEstimator::design(const Mat& Ad, const Mat& Bd, std::string& why) {
  Mat P, L, S;
  if (!solve_filter(Ad, P, L, S, why)) return false;  // W stays the one built from the constructor's Bd
  Ad_ = Ad;
  Bd_ = Bd;
  P_ = std::move(P);
  L_ = std::move(L);
  return true;
}

bool StateEstimator::set_model(const Mat& Ad, const Mat& Bd) {
  if (spec_.ideal()) return true;
  std::string why;
  return design(Ad, Bd, why);
}

void StateEstimator::reset() {
  rng_.seed(seed_);
  normal_.reset();  // its cached second draw belongs to the old sequence
  xprior_ = Vec::Zero(x_lin_.size());  // the arm starts at rest at the expansion point
  xhat_ = x_lin_;
}

const Vec& StateEstimator::update(const Eigen::Ref<const Vec>& x) {
  if (spec_.ideal()) {
    xhat_ = x;
    err_.setZero();
    return xhat_;
  }
  if (sensors_.quantised()) {  // the reading is rounded in absolute units, then taken about x_lin
    y_ = measure(sensors_, x, [&] { return normal_(rng_); }) - sensors_.C * x_lin_;
  } else {
    y_ = sensors_.C * (x - x_lin_);
    for (Eigen::Index i = 0; i < y_.size(); ++i) y_(i) += sensors_.noise_std(i) * normal_(rng_);
  }
  const Vec dx = xprior_ + L_ * (y_ - sensors_.C * xprior_);
  xhat_ = x_lin_ + dx;
  err_ = xhat_ - x;
  return xhat_;
}

void StateEstimator::predict(const Vec2& tau) {
  if (spec_.ideal()) return;
  const Vec2 u = tau.cwiseMax(-limits_).cwiseMin(limits_);
  xprior_ = Ad_ * (xhat_ - x_lin_) + Bd_ * u;
}

std::optional<LinearCompensator> StateEstimator::compensator(const Mat& K) const {
  if (spec_.ideal()) return std::nullopt;
  const Mat& C = sensors_.C;
  const Mat I_LC = Mat::Identity(Ad_.rows(), Ad_.cols()) - L_ * C;
  const Mat Acl = Ad_ - Bd_ * K;
  LinearCompensator c;
  c.A = Acl * I_LC;
  c.B = Acl * L_;
  c.C = -K * I_LC;
  c.D = -K * L_;
  c.measurement = C;
  c.names = sensors_.names;
  return c;
}

std::vector<std::string> StateEstimator::measurement_names() const {
  if (!logs_measurements()) return {};
  return measurement_columns(sensors_);
}

void StateEstimator::append_measurement(std::vector<double>& out) const {
  if (!logs_measurements()) return;
  if (y_.size() == 0) {  // before the first sample
    out.insert(out.end(), static_cast<size_t>(sensors_.size()), std::nan(""));
    return;
  }
  const Vec y = y_ + sensors_.C * x_lin_;
  out.insert(out.end(), y.data(), y.data() + y.size());
}

}  // namespace flexarm
