#pragma once
/// @file Evaluation of the arm dynamics: inertia matrix, Christoffel bias forces, forward dynamics,
/// the exact state Jacobian and the linearisation. Pinocchio-style: an immutable ArmModel and
/// InertiaTerms, a mutable ArmWorkspace (one per thread), nothing allocated per call.
#include <Eigen/Cholesky>

#include "flexarm/model/arm_model.hpp"

namespace flexarm {

/// Mutable buffers for one thread of evaluation.
class ArmWorkspace {
 public:
  explicit ArmWorkspace(const ArmModel& model);
  Mat B;                   ///< inertia matrix at the last evaluation
  Eigen::LLT<Mat> llt;     ///< its Cholesky factor
  Vec h, rhs, qdd;         ///< bias forces, right-hand side, accelerations
  std::vector<Vec> grad;   ///< gradient of each alpha_m
  std::vector<double> alpha, xq, yq, gq;  ///< alpha_m, x_m.qd, y_m.qd, grad_m.qd
  Mat tmp_nn;              ///< scratch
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

/// Exact Jacobian d[qd; qdd]/d[q; qd] (2nq x 2nq) at fixed torque, using the state left in ws by
/// forward_dynamics() at the same (q, qd).
void state_jacobian(const ArmModel& model, const InertiaTerms& terms, const Eigen::Ref<const Vec>& q,
                    const Eigen::Ref<const Vec>& qd, ArmWorkspace& ws, Eigen::Ref<Mat> J);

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

}  // namespace flexarm
