#pragma once
/// @file The sampled-data LQR of the flexible arm on its modal state x = [q; qdot] (2 nq states:
/// joint angles, modal deflections and their rates), input the two joint torques.
///
/// Design: the arm is linearised at rest at q_lin (the reference's start, zero deflections), sampled
/// with the zero-order hold of the control period T, and the running cost
///   int (x^T Q x + u^T R u) dt
/// integrated exactly over each hold (Van Loan: core/zoh.hpp) gives the DARE with the
/// cross term Sd; K solves it (riccati area, u = -K (x - x_lin)).
///
/// Weights (docs/LEARNING.md, "The modal LQR"):
///  * paper: Q = I on the joint angles and rates, R = I (the RL controller's weights, in torque units);
///  * vibration (the default): Bryson's rule on the outputs an engineer specifies — joint angle error,
///    joint rate, tip deflection and tip deflection rate of each link, torque —
///      Q = sum_o c_o c_o^T / o_max^2,   R = diag(1 / tau_max^2),
///    with c_o the output's row of x (a tip deflection is w_ie = sum_j phi_ij(l_i) delta_ij).
/// The same scales define the *scaled* norms in which learned gains are compared with the optimum
/// (K~ = diag(u_scale)^-1 K diag(x_scale), P~ = diag(x_scale) P diag(x_scale)): the raw entries of K
/// span many decades and the nearly uncontrollable high mode's entries are ill-determined.
#include <optional>
#include <string>

#include "flexarm/core/types.hpp"
#include "flexarm/core/zoh.hpp"
#include "flexarm/model/arm_model.hpp"
#include "flexarm/riccati/riccati.hpp"

namespace flexarm {

/// The output scales of Bryson's rule (maximum acceptable values).
struct LqrScales {
  double joint_angle{0.1 * 3.14159265358979323846 / 180.0};  ///< [rad]
  double joint_rate{0.01};                                    ///< [rad/s]
  double tip_deflection{1e-4};                                ///< [m]
  double tip_rate{1e-2};                                      ///< [m/s]
  double torque_fraction{0.1};                                ///< tau_max = fraction x the actuator limit
};

/// The cost of the modal LQR and the scales of its norms.
struct LqrWeights {
  Mat Q, R;        ///< continuous-time weights, 2nq x 2nq and 2 x 2
  Vec x_scale;     ///< per state: joint angle / rate scale, or the modal amplitude giving the tip scale
  Vec u_scale;     ///< per torque
};
/// Bryson's rule on joint angles and rates, tip deflections and their rates, and torques.
LqrWeights vibration_weights(const ArmModel& model, const LqrScales& scales);
/// Q = I on the joint angles and rates (deflections unweighted), R = I; the scales as vibration's.
LqrWeights paper_weights(const ArmModel& model, const LqrScales& scales);

/// A designed gain and everything needed to judge it.
struct ArmLqr {
  RiccatiStatus status{RiccatiStatus::kNumericalFailure};
  std::string message;
  LqrWeights weights;  ///< the cost it was designed for
  double T{0.0};       ///< sample (hold) period [s]
  bool hold_integrated{true};  ///< Qd, Rd, Sd integrated over the hold (else Q T, R T, 0)
  Vec x_lin;       ///< expansion point [q_lin; 0]
  Mat A, B;        ///< continuous linearisation
  SampledLqr sampled;  ///< Ad, Bd and the hold-integrated Qd, Rd, Sd
  Mat K, P;        ///< DARE solution (u = -K dx)
  double spectral_radius{NAN};  ///< of Ad - Bd K
  bool ok() const { return status == RiccatiStatus::kOk; }
};

/// The model's sampled linearisation (no gain).
/// hold_integrated false: the stage cost of the samples, Qd = Q T, Rd = R T, Sd = 0 (what a learner
/// can compute from sampled data).
ArmLqr sample_arm(const ArmModel& model, const InertiaTerms& terms, const Eigen::Ref<const Vec>& q_lin,
                  const LqrWeights& w, double T, bool hold_integrated = true);
/// sample_arm + the DARE.
ArmLqr design_arm_lqr(const ArmModel& model, const InertiaTerms& terms, const Eigen::Ref<const Vec>& q_lin,
                      const LqrWeights& w, double T, bool hold_integrated = true);
/// The DARE of a sampled model (Ad, Bd, Qd, Rd, Sd): X, K and the status of the riccati area.
RiccatiResult solve_sampled_lqr(const SampledLqr& s);

/// Spectral radius of a square matrix.
double spectral_radius(const Mat& A);
/// The cost of gain K on the sampled model from x0 ~ (0, Sigma): trace(P_K Sigma), P_K the value of
/// K (Stein equation); nullopt when K does not stabilise Ad - Bd K.
std::optional<double> gain_cost(const SampledLqr& s, const Mat& K, const Mat& Sigma);
/// The value P_K of gain K (nullopt when not stabilising).
std::optional<Mat> gain_value(const SampledLqr& s, const Mat& K);
/// ||K - K_ref||_F / ||K_ref||_F in the scaled coordinates of w (x_scale, u_scale).
double scaled_gain_error(const Mat& K, const Mat& K_ref, const LqrWeights& w);
/// ||P - P_ref||_F / ||P_ref||_F in the scaled coordinates of w.
double scaled_value_error(const Mat& P, const Mat& P_ref, const LqrWeights& w);

}  // namespace flexarm
