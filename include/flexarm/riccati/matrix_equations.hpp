#pragma once
/// @file The linear matrix equations the Riccati solvers, the learners and the modal LQR need.
#include <optional>

#include "flexarm/core/types.hpp"

namespace flexarm {

/// A^T X + X A + C = 0 by Bartels–Stewart (real Schur + LAPACK dtrsyl); nullopt if singular.
std::optional<Mat> solve_lyapunov(const Mat& A, const Mat& C);
/// A^T X A - X + C = 0 by Smith's doubling (A must be Schur stable); nullopt if it does not converge.
std::optional<Mat> solve_stein_doubling(const Mat& A, const Mat& C);
/// P = Q + gamma A^T P A for symmetric P by the Kronecker form, O(n^6): for the learning problems
/// (n <= 12); nullopt if (I - gamma A^T (x) A^T) is singular (gamma A has eigenvalues with product 1,
/// e.g. a non-stabilising gain).
std::optional<Mat> solve_stein(const Mat& A, const Mat& Q, double gamma = 1.0);

}  // namespace flexarm
