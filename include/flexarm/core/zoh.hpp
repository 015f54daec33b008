#pragma once
/// @file Zero-order-hold sampling of a linear system, with the running cost integrated over the hold
/// (the learners, the modal LQR design and the tuning's sampled-loop check all use it).
#include "flexarm/core/types.hpp"

namespace flexarm {

/// Zero-order-hold sampling of x' = A x + B u at period dt: (Ad, Bd) from one block exponential.
void zoh_discretize(const Mat& A, const Mat& B, double dt, Mat& Ad, Mat& Bd);

/// The zero-order-hold sampling of x' = A x + B u *and* of the running cost integrated over one hold,
///   int_0^dt (x^T Q x + u^T R u) dt = x_k^T Qd x_k + 2 x_k^T Sd u_k + u_k^T Rd u_k,
/// by Van Loan's block exponential (1978): with Z = [A B; 0 0] and W = diag(Q, R),
/// expm([-Z^T W; 0 Z] dt) = [F11 F12; 0 F22], F22 = expm(Z dt) = [Ad Bd; 0 I], [Qd Sd; Sd^T Rd] = F22^T F12.
struct SampledLqr {
  Mat Ad, Bd, Qd, Rd, Sd;
};
SampledLqr zoh_discretize_with_cost(const Mat& A, const Mat& B, const Mat& Q, const Mat& R, double dt);

}  // namespace flexarm
