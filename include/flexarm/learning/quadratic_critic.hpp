#pragma once
/// @file Quadratic critic V(x) = x^T P x = W^T psi(x) with the Kronecker basis
/// psi(x) = [x_i x_j, i <= j] (n(n+1)/2 terms), and the maps between W and P.
#include "flexarm/core/types.hpp"

namespace flexarm {

/// Number of basis functions for a state of dimension n.
inline int quadratic_basis_size(int n) { return n * (n + 1) / 2; }

/// psi(x) into out (size n(n+1)/2), ordered (0,0), (0,1), ..., (0,n-1), (1,1), ...
void quadratic_basis(const Eigen::Ref<const Vec>& x, Eigen::Ref<Vec> out);

/// P from W: P_ii = W_ii, P_ij = P_ji = W_ij / 2.
Mat weights_to_matrix(const Vec& W, int n);

/// W from a symmetric P (the inverse of weights_to_matrix).
Vec matrix_to_weights(const Mat& P);

}  // namespace flexarm
