#pragma once
/// @file Subspace identification (PO-MOESP, Verhaegen 1994) of a discrete-time state-space model
///   x(t+1) = A x(t) + B u(t),  y(t) = C x(t) + D u(t),   t = 0 .. N-1 samples (rows of u, y).
/// Block Hankel matrices of s block rows; the LQ factorisation of [U_f; U_p; Y_p; Y_f] (QR of its
/// transpose, Eigen's Householder); the SVD of the block L32 gives the extended observability matrix
/// and the singular values that show the order; A and C from its shift invariance; B, D and x(0) by
/// linear least squares on the output (which is linear in them once A and C are fixed).
#include <vector>

#include "flexarm/core/types.hpp"

namespace flexarm {

struct StateSpaceModel {
  Mat A, B, C, D;
  Vec x0;
};

struct SubspaceResult {
  StateSpaceModel model;
  Vec singular_values;  ///< of the L32 block, descending: the order report
  int block_rows{0};
};

/// u: N x m inputs, y: N x p outputs; order n < block_rows * p.
/// @throws InputError for sizes the method cannot take (too few samples for the block rows, order).
SubspaceResult po_moesp(const Mat& u, const Mat& y, int order, int block_rows);

/// Free-run simulation y(t) = C x(t) + D u(t) from x(0) = model.x0 (N x p).
Mat simulate(const StateSpaceModel& model, const Mat& u);

/// x(0) minimising ||y - simulate(model with x0, u)|| (linear least squares).
Vec fit_initial_state(const StateSpaceModel& model, const Mat& u, const Mat& y);

/// FIT % = 100 (1 - ||y - yhat|| / ||y - mean(y)||) and VAF % = 100 (1 - var(y - yhat) / var(y)), per
/// output column.
Vec fit_percent(const Mat& y, const Mat& yhat);
Vec vaf_percent(const Mat& y, const Mat& yhat);

}  // namespace flexarm
