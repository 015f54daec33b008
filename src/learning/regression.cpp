#include "flexarm/learning/regression.hpp"

#include <limits>

#include <Eigen/SVD>
#include <fmt/format.h>

namespace flexarm {

namespace {

template <class Svd>
void solve_scaled(const Mat& Phis, const Vec& y, double rank_tol, Regression& r) {
  const auto cols = Phis.cols();
  Svd svd(Phis, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Vec& sv = svd.singularValues();
  for (Eigen::Index j = 0; j < cols; ++j) r.rank += sv(j) > rank_tol * sv(0) ? 1 : 0;
  r.condition = sv(cols - 1) > 0 ? sv(0) / sv(cols - 1) : std::numeric_limits<double>::infinity();
  if (r.rank < cols) {
    r.reason = fmt::format("regression rank {} < {} unknowns (condition {:.3g}): not enough excitation", r.rank,
                           cols, r.condition);
    return;
  }
  r.w = svd.solve(y);
  r.ok = true;
}

}  // namespace

Regression solve_regression(const Mat& Phi, const Vec& y, double rank_tol, bool large) {
  Regression r;
  const auto cols = Phi.cols();
  if (Phi.rows() < cols) {
    r.reason = fmt::format("{} samples for {} unknowns", Phi.rows(), cols);
    return r;
  }
  if (!Phi.allFinite() || !y.allFinite()) {
    r.reason = "non-finite data";
    return r;
  }
  // Unit-norm columns, so that rank and condition speak of the excitation, not of the units.
  Vec scale = Phi.colwise().norm().transpose();
  for (Eigen::Index j = 0; j < cols; ++j) scale(j) = scale(j) > 0 ? scale(j) : 1.0;
  const Mat Phis = Phi * scale.cwiseInverse().asDiagonal();
  if (large) {
    solve_scaled<Eigen::BDCSVD<Mat>>(Phis, y, rank_tol, r);
  } else {
    solve_scaled<Eigen::JacobiSVD<Mat>>(Phis, y, rank_tol, r);
  }
  if (r.ok) r.w = scale.cwiseInverse().asDiagonal() * r.w;
  return r;
}

}  // namespace flexarm
