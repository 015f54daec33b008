#include "flexarm/control/statespace_controller.hpp"

#include <cmath>

#include <Eigen/LU>
#include <fmt/format.h>

#include "flexarm/core/error.hpp"

namespace flexarm {

DiscreteSystem tustin_notch(double frequency_hz, double zeta, double T) {
  if (!(frequency_hz > 0 && frequency_hz < 0.5 / T) || !(zeta > 0 && std::isfinite(zeta)))
    throw InputError(fmt::format("notch: frequency {} Hz must be in (0, {}) (the Nyquist frequency) and damping {} > 0",
                                 frequency_hz, 0.5 / T, zeta));
  // The continuous notch at the prewarped frequency, as x' = A x + B u, y = C x + D u (controllable form):
  // N(s) = 1 + (−2ζw s) / (s² + 2ζw s + w²).
  const double w = (2.0 / T) * std::tan(M_PI * frequency_hz * T);
  Mat A(2, 2), B(2, 1), C(1, 2), D(1, 1);
  A << 0, 1, -w * w, -2 * zeta * w;
  B << 0, 1;
  C << 0, -2 * zeta * w;
  D << 1;
  // Tustin: with a = T/2 and M = (I − a A)⁻¹: Ad = M (I + a A), Bd = T M B, Cd = C M, Dd = D + a C M B.
  const double a = T / 2;
  const Mat M = (Mat::Identity(2, 2) - a * A).inverse();
  DiscreteSystem d;
  d.A = M * (Mat::Identity(2, 2) + a * A);
  d.B = T * M * B;
  d.C = C * M;
  d.D = D + a * C * M * B;
  return d;
}

DiscreteSystem in_series(const DiscreteSystem& f, const DiscreteSystem& s) {
  const auto n1 = f.A.rows(), n2 = s.A.rows();
  DiscreteSystem d;
  d.A = Mat::Zero(n1 + n2, n1 + n2);
  d.A.topLeftCorner(n1, n1) = f.A;
  d.A.bottomLeftCorner(n2, n1) = s.B * f.C;
  d.A.bottomRightCorner(n2, n2) = s.A;
  d.B.resize(n1 + n2, f.B.cols());
  d.B.topRows(n1) = f.B;
  d.B.bottomRows(n2) = s.B * f.D;
  d.C.resize(s.C.rows(), n1 + n2);
  d.C.leftCols(n1) = s.D * f.C;
  d.C.rightCols(n2) = s.C;
  d.D = s.D * f.D;
  return d;
}

StateSpaceController::StateSpaceController(const ArmModel& model, SensorModel readings, DiscreteSystem law,
                                           std::uint64_t seed, bool log_readings)
    : model_(model), readings_(std::move(readings)), law_(std::move(law)), seed_(seed), log_(log_readings), rng_(seed) {
  const auto n = law_.A.rows(), p = static_cast<Eigen::Index>(readings_.size());
  if (law_.A.cols() != n || law_.B.rows() != n || law_.B.cols() != p || law_.C.rows() != 2 || law_.C.cols() != n ||
      law_.D.rows() != 2 || law_.D.cols() != p)
    throw InputError(fmt::format("controllers.statespace: A {}x{}, B {}x{}, C {}x{}, D {}x{} do not fit {} reading(s) and "
                                 "2 torques (A n x n, B n x {}, C 2 x n, D 2 x {})",
                                 law_.A.rows(), law_.A.cols(), law_.B.rows(), law_.B.cols(), law_.C.rows(), law_.C.cols(),
                                 law_.D.rows(), law_.D.cols(), p, p, p));
  reset();
}

void StateSpaceController::reset() {
  rng_.seed(seed_);
  normal_.reset();
  xi_ = Vec::Zero(law_.A.rows());
  y_.resize(0);
}

Vec2 StateSpaceController::torque(double /*t*/, const Eigen::Ref<const Vec>& x, const JointReference& ref, double /*dt*/) {
  const int n = model_.nq();
  x_ref_ = Vec::Zero(2 * n);
  x_ref_.head<2>() = ref.pos;
  x_ref_.segment<2>(n) = ref.vel;
  y_ = measure(readings_, x, [&] { return normal_(rng_); });
  const Vec e = readings_.C * x_ref_ - y_;
  const Vec2 tau = law_.C * xi_ + law_.D * e;
  xi_ = law_.A * xi_ + law_.B * e;
  return tau;
}

std::vector<std::string> StateSpaceController::internal_names() const {
  return log_ ? measurement_columns(readings_) : std::vector<std::string>{};
}

void StateSpaceController::internals(std::vector<double>& out) const {
  out.clear();
  if (!log_) return;
  if (y_.size() == 0) {
    out.assign(static_cast<size_t>(readings_.size()), std::nan(""));
    return;
  }
  out.assign(y_.data(), y_.data() + y_.size());
}

std::optional<LinearCompensator> StateSpaceController::linear_compensator() const {
  LinearCompensator c;
  c.A = law_.A;
  c.B = -law_.B;  // e = −y about the reference
  c.C = law_.C;
  c.D = -law_.D;
  c.measurement = readings_.C;
  c.names = readings_.names;
  return c;
}

}  // namespace flexarm
