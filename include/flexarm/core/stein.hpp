#pragma once
/// @file Small dense discrete Lyapunov (Stein) equation, P = Q + gamma A^T P A, by the Kronecker form.
/// O(n^6): meant for the learning problems (n <= 12). The Riccati area brings Bartels–Stewart.
#include <optional>

#include "flexarm/core/types.hpp"

namespace flexarm {

/// Solves P = Q + gamma A^T P A for symmetric P; nullopt if (I - gamma A^T (x) A^T) is singular
/// (gamma A has eigenvalues with product 1, e.g. a non-stabilising gain).
std::optional<Mat> solve_stein(const Mat& A, const Mat& Q, double gamma = 1.0);

}  // namespace flexarm
