#pragma once
/// @file The least-squares regression every learner solves: Phi w = y with unit-norm column scaling
/// (so that rank and condition speak of the excitation, not of the units) and an SVD. A regression of
/// numerical rank below the number of unknowns is refused with a message, never solved.
#include <string>

#include "flexarm/core/types.hpp"

namespace flexarm {

struct Regression {
  bool ok{false};
  std::string reason;  ///< why not ok
  Vec w;
  int rank{0};          ///< numerical rank at relative threshold rank_tol
  double condition{0};  ///< of the column-scaled matrix
};

/// @param large Eigen's divide-and-conquer SVD (for thousands of rows; the same rank test) instead of Jacobi's.
Regression solve_regression(const Mat& Phi, const Vec& y, double rank_tol, bool large = false);

}  // namespace flexarm
