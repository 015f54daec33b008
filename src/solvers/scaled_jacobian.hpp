#pragma once
// Private to the Ceres adapters: the Jacobian of a least-squares fit at its solution, column-scaled
// (parameters differ by orders of magnitude, so a rank test on the raw Jacobian would test units) and
// analysed by QR and SVD — the rank test, the weakest directions and the covariance of both fits.
#include "flexarm/core/types.hpp"

namespace flexarm::solvers {

struct ScaledJacobian {
  Vec scale;             ///< column norms of J (floored at 1e-300)
  Vec singular;          ///< singular values of J diag(scale)^-1, descending
  Mat V;                 ///< its right singular vectors (scaled coordinates)
  double condition{0.0};  ///< largest / smallest singular value

  /// Directions with a singular value at or below tol times the largest.
  int deficiency(double tol) const;
  /// sigma^2 (J^T J)^-1 in the original coordinates (meaningful only when deficiency(tol) == 0).
  Mat covariance(double sigma) const;
};

/// J must have at least as many rows as columns.
ScaledJacobian analyse_jacobian(const Mat& J);

}  // namespace flexarm::solvers
