#include "flexarm/control/arm_lqr.hpp"

#include <cmath>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>

#include "flexarm/core/error.hpp"
#include "flexarm/model/arm_dynamics.hpp"

namespace flexarm {
namespace {

/// Row of x giving the tip deflection of `link` (on the q block; shift by nq for its rate).
Vec tip_row(const ArmModel& model, int link) {
  Vec c = Vec::Zero(model.nq());
  for (int j = 0; j < model.n_modes(link); ++j) c(model.delta_index(link, j)) = model.modes(link).phi_tip(j);
  return c;
}

Vec state_scales(const ArmModel& model, const LqrScales& s) {
  const int n = model.nq();
  Vec xs(2 * n);
  for (int i = 0; i < 2; ++i) {
    xs(i) = s.joint_angle;
    xs(n + i) = s.joint_rate;
    for (int j = 0; j < model.n_modes(i); ++j) {
      const double phi = std::abs(model.modes(i).phi_tip(j));
      xs(model.delta_index(i, j)) = s.tip_deflection / phi;
      xs(n + model.delta_index(i, j)) = s.tip_rate / phi;
    }
  }
  return xs;
}

Vec torque_scales(const ArmModel& model, const LqrScales& s) {
  return Vec2(s.torque_fraction * model.params().actuators.torque_limit(0),
              s.torque_fraction * model.params().actuators.torque_limit(1));
}

void check_scales(const LqrScales& s) {
  for (double v : {s.joint_angle, s.joint_rate, s.tip_deflection, s.tip_rate, s.torque_fraction})
    if (!(v > 0 && std::isfinite(v))) throw InputError(fmt::format("LQR scales must be positive and finite, got {}", v));
}

/// The scales of s with Q = 0, R = diag(1 / u_scale^2).
LqrWeights scaled_zero_weights(const ArmModel& model, const LqrScales& s) {
  check_scales(s);
  LqrWeights w;
  w.x_scale = state_scales(model, s);
  w.u_scale = torque_scales(model, s);
  w.Q = Mat::Zero(2 * model.nq(), 2 * model.nq());
  w.R = w.u_scale.cwiseInverse().cwiseAbs2().asDiagonal();
  return w;
}

}  // namespace

LqrWeights vibration_weights(const ArmModel& model, const LqrScales& s) {
  const int n = model.nq();
  LqrWeights w = scaled_zero_weights(model, s);
  for (int i = 0; i < 2; ++i) {
    w.Q(i, i) += 1.0 / (s.joint_angle * s.joint_angle);
    w.Q(n + i, n + i) += 1.0 / (s.joint_rate * s.joint_rate);
    const Vec c = tip_row(model, i);
    w.Q.topLeftCorner(n, n) += c * c.transpose() / (s.tip_deflection * s.tip_deflection);
    w.Q.bottomRightCorner(n, n) += c * c.transpose() / (s.tip_rate * s.tip_rate);
  }
  return w;
}

LqrWeights paper_weights(const ArmModel& model, const LqrScales& s) {
  const int n = model.nq();
  LqrWeights w = scaled_zero_weights(model, s);
  for (int i = 0; i < 2; ++i) {
    w.Q(i, i) = 1.0;
    w.Q(n + i, n + i) = 1.0;
  }
  w.R = Mat::Identity(2, 2);
  return w;
}

ArmLqr sample_arm(const ArmModel& model, const InertiaTerms& terms, const Eigen::Ref<const Vec>& q_lin,
                  const LqrWeights& w, double T, bool hold_integrated) {
  const int n = model.nq();
  FLEXARM_CHECK(q_lin.size() == n, "sample_arm: q_lin size");
  FLEXARM_CHECK(w.Q.rows() == 2 * n && w.R.rows() == 2, "sample_arm: weight sizes");
  ArmLqr d;
  d.weights = w;
  d.T = T;
  d.hold_integrated = hold_integrated;
  d.x_lin = Vec::Zero(2 * n);
  d.x_lin.head(n) = q_lin;
  const auto lin = linearize(model, terms, q_lin, Vec::Zero(n), Vec2::Zero());
  d.A = lin.A;
  d.B = lin.Bu;
  d.sampled = zoh_discretize_with_cost(d.A, d.B, w.Q, w.R, T);
  if (!hold_integrated) {
    d.sampled.Qd = w.Q * T;
    d.sampled.Rd = w.R * T;
    d.sampled.Sd.setZero();
  }
  return d;
}

RiccatiResult solve_sampled_lqr(const SampledLqr& s) {
  RiccatiProblem p;
  p.domain = TimeDomain::kDiscrete;
  p.A = s.Ad;
  p.B = s.Bd;
  p.Q = s.Qd;
  p.R = s.Rd;
  p.S = s.Sd;
  return solve_riccati(p);
}

ArmLqr design_arm_lqr(const ArmModel& model, const InertiaTerms& terms, const Eigen::Ref<const Vec>& q_lin,
                      const LqrWeights& w, double T, bool hold_integrated) {
  ArmLqr d = sample_arm(model, terms, q_lin, w, T, hold_integrated);
  const RiccatiResult r = solve_sampled_lqr(d.sampled);
  d.status = r.status;
  d.message = r.message;
  if (r.ok()) {
    d.K = r.K;
    d.P = r.X;
    d.spectral_radius = spectral_radius(d.sampled.Ad - d.sampled.Bd * d.K);
  }
  return d;
}

double spectral_radius(const Mat& A) { return Eigen::EigenSolver<Mat>(A, false).eigenvalues().cwiseAbs().maxCoeff(); }

std::optional<Mat> gain_value(const SampledLqr& s, const Mat& K) {
  const Mat Ac = s.Ad - s.Bd * K;  // solve_stein_doubling refuses a closed loop that is not Schur stable
  const Mat M = s.Qd - s.Sd * K - K.transpose() * s.Sd.transpose() + K.transpose() * s.Rd * K;
  auto P = solve_stein_doubling(Ac, 0.5 * (M + M.transpose()));
  if (P) *P = 0.5 * (*P + P->transpose());
  return P;
}

std::optional<double> gain_cost(const SampledLqr& s, const Mat& K, const Mat& Sigma) {
  const auto P = gain_value(s, K);
  if (!P) return std::nullopt;
  return (*P * Sigma).trace();
}

double scaled_gain_error(const Mat& K, const Mat& K_ref, const LqrWeights& w) {
  const Mat Su = w.u_scale.cwiseInverse().asDiagonal();
  const Mat Sx = w.x_scale.asDiagonal();
  return (Su * (K - K_ref) * Sx).norm() / (Su * K_ref * Sx).norm();
}

double scaled_value_error(const Mat& P, const Mat& P_ref, const LqrWeights& w) {
  const Mat Sx = w.x_scale.asDiagonal();
  return (Sx * (P - P_ref) * Sx).norm() / (Sx * P_ref * Sx).norm();
}

}  // namespace flexarm
