#pragma once
/// @file Evaluation of the arm dynamics: inertia matrix, Christoffel bias forces, forward dynamics,
/// the exact state Jacobian and the linearisation. Pinocchio-style: an immutable ArmModel and
/// InertiaTerms, a mutable ArmWorkspace (one per thread), nothing allocated per call.
#include "flexarm/core/spd_factor.hpp"
#include "flexarm/model/arm_model.hpp"

namespace flexarm {

/// Mutable buffers for one thread of evaluation.
class ArmWorkspace {
 public:
  explicit ArmWorkspace(const ArmModel& model);
  Mat B;                   ///< inertia matrix at the last evaluation
  SpdFactor llt;           ///< its Cholesky factor
  Vec h, g, rhs, qdd;      ///< bias forces, gradient scratch, right-hand side, accelerations
  std::vector<Vec> grad;   ///< gradient of each alpha_m
  std::vector<double> alpha, xq, yq, gq;  ///< alpha_m, x_m.qd, y_m.qd, grad_m.qd
  Mat tmp_nn;              ///< scratch
  SpdFactor llt_dd;        ///< factor of the deflection block B_dd (joint_space_dynamics)
  Mat X_dt;                ///< B_dd^-1 B_dt (joint_space_dynamics)
};

/// B(q), nq x nq, symmetric positive definite for physical parameters and small deflections.
void mass_matrix(const InertiaTerms& terms, const Eigen::Ref<const Vec>& q, Mat& B);

/// dB/dq_k (exact).
void mass_matrix_derivative(const InertiaTerms& terms, const Eigen::Ref<const Vec>& q, int k, Mat& dB);

/// h(q, qd) = C(q, qd) qd from the Christoffel symbols of B (exact, no differencing).
void bias_forces(const InertiaTerms& terms, const Eigen::Ref<const Vec>& q, const Eigen::Ref<const Vec>& qd,
                 ArmWorkspace& ws, Vec& h);

/// The Christoffel matrix C(q, qd) with C_ij = sum_k Gamma_ijk qd_k; Bdot - 2C is skew-symmetric.
void coriolis_matrix(const InertiaTerms& terms, const Eigen::Ref<const Vec>& q, const Eigen::Ref<const Vec>& qd,
                     Mat& C);

/// Forward dynamics qdd = B^{-1}([tau; 0] - h - K q - D qd); leaves B, its factor and h in ws.
/// @return false if B is not positive definite (deflections far outside the model's validity).
bool forward_dynamics(const ArmModel& model, const InertiaTerms& terms, const Eigen::Ref<const Vec>& q,
                      const Eigen::Ref<const Vec>& qd, const Vec2& tau, ArmWorkspace& ws);

/// The same with the diagonals of K and D given (a model whose stiffness and damping are scaled: the
/// grey-box fit's analytic derivatives).
bool forward_dynamics(const InertiaTerms& terms, const Eigen::Ref<const Vec>& k, const Eigen::Ref<const Vec>& d,
                      const Eigen::Ref<const Vec>& q, const Eigen::Ref<const Vec>& qd, const Vec2& tau, ArmWorkspace& ws);

/// Exact Jacobian d[qd; qdd]/d[q; qd] (2nq x 2nq) at fixed torque, using the state left in ws by
/// forward_dynamics() at the same (q, qd).
void state_jacobian(const ArmModel& model, const InertiaTerms& terms, const Eigen::Ref<const Vec>& q,
                    const Eigen::Ref<const Vec>& qd, ArmWorkspace& ws, Eigen::Ref<Mat> J);
/// The same with the diagonals of K and D given, after forward_dynamics() with the same ones.
void state_jacobian(const InertiaTerms& terms, const Eigen::Ref<const Vec>& k, const Eigen::Ref<const Vec>& d,
                    const Eigen::Ref<const Vec>& q, const Eigen::Ref<const Vec>& qd, ArmWorkspace& ws, Eigen::Ref<Mat> J);

/// Linear state-space model x' = A dx + Bu du about (q, qd, tau), x = [q; qd], u = [tau1; tau2].
struct Linearization {
  Mat A;   ///< 2nq x 2nq
  Mat Bu;  ///< 2nq x 2
  Vec x0;  ///< expansion point
  Vec xdot0;  ///< f(x0, u0) (zero at an equilibrium)
};
Linearization linearize(const ArmModel& model, const InertiaTerms& terms, const Eigen::Ref<const Vec>& q,
                        const Eigen::Ref<const Vec>& qd, const Vec2& tau);

/// 1/2 qd^T B(q) qd + 1/2 q^T K q [J].
double mechanical_energy(const ArmModel& model, const InertiaTerms& terms, const Eigen::Ref<const Vec>& q,
                         const Eigen::Ref<const Vec>& qd);

/// Natural frequencies [Hz] of the assembled arm with both joints locked at configuration q:
/// generalised eigenvalues of (K_dd, B_dd(q)).
Vec locked_joint_frequencies_hz(const ArmModel& model, const InertiaTerms& terms, const Eigen::Ref<const Vec>& q);

/// The joint rows of the model with the deflection accelerations eliminated (exact, not the rigid part):
///   M(q) thetadd + N(q, qd) = tau,  M = B_tt - B_td B_dd^-1 B_dt,  N = n_t - B_td B_dd^-1 n_d,
/// n = h + K q + D qd. M is the inertia the joints really see (1/(B^-1)_ii on the diagonal): a torque
/// tau = M (thetadd_d + u) + N gives thetadd = thetadd_d + u exactly on this model.
struct JointSpaceDynamics {
  Mat2 M;
  Vec2 N;
};
JointSpaceDynamics joint_space_dynamics(const ArmModel& model, const InertiaTerms& terms,
                                        const Eigen::Ref<const Vec>& q, const Eigen::Ref<const Vec>& qd,
                                        ArmWorkspace& ws);

/// The rigid part: the joint rows of the model evaluated with zero deflections and deflection rates,
/// M = B_tt(theta), N = h_t(theta, thetadot) + D_tt thetadot (the arm as if its links were rigid).
JointSpaceDynamics rigid_joint_dynamics(const ArmModel& model, const InertiaTerms& terms,
                                        const Eigen::Ref<const Vec>& q, const Eigen::Ref<const Vec>& qd,
                                        ArmWorkspace& ws);

/// The inertia terms restricted to the joint coordinates: mass_matrix and coriolis_matrix of these at
/// (theta, thetadot) are the joint blocks B_tt, C_tt of the full ones at (theta, 0), (thetadot, 0), the
/// arm as if its links were rigid, on 2 x 2 matrices (the Slotine–Li regressor evaluates them at every
/// sample). Exact: the linear parts b_c, b_s are zero on the joint entries, so with zero deflections the
/// term values and the joint part of their gradients depend on theta alone.
InertiaTerms rigid_joint_terms(const InertiaTerms& terms);

/// Which joint-space model a linearising controller inverts.
enum class Inversion { kJointRows, kRigid };
/// joint_space_dynamics or rigid_joint_dynamics.
JointSpaceDynamics inverse_model(Inversion which, const ArmModel& model, const InertiaTerms& terms,
                                 const Eigen::Ref<const Vec>& q, const Eigen::Ref<const Vec>& qd, ArmWorkspace& ws);

}  // namespace flexarm
