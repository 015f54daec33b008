#include "flexarm/learning/transition_fit.hpp"

#include <cmath>

#include <Eigen/LU>
#include <fmt/format.h>

#include "flexarm/core/error.hpp"

namespace flexarm {

void TransitionSums::resize(int n, int m) {
  ZZ = Mat::Zero(n + m + 1, n + m + 1);
  ZY = Mat::Zero(n + m + 1, n);
  count = 0;
}

void TransitionSums::add(const Eigen::Ref<const Vec>& z, const Eigen::Ref<const Vec>& zeta,
                         const Eigen::Ref<const Vec>& x_next) {
  ZZ.noalias() += zeta * z.transpose();
  ZY.noalias() += zeta * x_next.transpose();
  ++count;
}

TransitionSums& TransitionSums::operator+=(const TransitionSums& o) {
  ZZ += o.ZZ;
  ZY += o.ZY;
  count += o.count;
  return *this;
}

TransitionFit fit_transitions(const TransitionSums& s, int n, int m, double max_condition) {
  TransitionFit f;
  const int p = n + m + 1;
  FLEXARM_CHECK(s.ZZ.rows() == p && s.ZY.cols() == n, "fit_transitions: dimensions");
  f.samples = s.count;
  if (s.count < 2 * p) {
    f.reason = fmt::format("{} transitions for {} regressors", s.count, p);
    return f;
  }
  if (!s.ZZ.allFinite() || !s.ZY.allFinite()) {
    f.reason = "non-finite data";
    return f;
  }
  // Scale so that the normal matrix has a unit diagonal (|.| for instruments): the condition then
  // speaks of the excitation, not of the units.
  Vec d = s.ZZ.diagonal().cwiseAbs().cwiseSqrt();
  for (int i = 0; i < p; ++i) d(i) = d(i) > 0 ? d(i) : 1.0;
  const Mat Gs = d.cwiseInverse().asDiagonal() * s.ZZ * d.cwiseInverse().asDiagonal();
  // LU with partial pivoting; the condition from LAPACK-style 1-norm estimation (rcond), not an SVD:
  // a fit costs O(p^3) with a small constant (measured in bench_modal).
  const Eigen::PartialPivLU<Mat> lu(Gs);
  const double rc = lu.rcond();
  f.condition = rc > 0 ? std::sqrt(1.0 / rc) : INFINITY;
  if (!(f.condition <= max_condition)) {
    f.reason = fmt::format("the regression's condition {:.3g} exceeds {:.3g}: not enough excitation", f.condition,
                           max_condition);
    return f;
  }
  const Mat Theta_t = d.cwiseInverse().asDiagonal() * lu.solve(d.cwiseInverse().asDiagonal() * s.ZY);  // p x n
  const Mat Theta = Theta_t.transpose();
  f.Ad = Theta.leftCols(n);
  f.Bd = Theta.middleCols(n, m);
  f.c = Theta.col(n + m);
  f.ok = f.Ad.allFinite() && f.Bd.allFinite();
  if (!f.ok) f.reason = "non-finite estimate";
  return f;
}

TransitionWindow::TransitionWindow(int n, int m, int blocks) : n_(n), m_(m), blocks_(blocks) {
  FLEXARM_CHECK(blocks >= 2, "TransitionWindow: at least two blocks (split halves)");
  open_.resize(n, m);
}

void TransitionWindow::close_block() {
  closed_.push_back(open_);
  if (static_cast<int>(closed_.size()) > blocks_) closed_.pop_front();
  open_.resize(n_, m_);
}

void TransitionWindow::clear() {
  closed_.clear();
  open_.resize(n_, m_);
}

TransitionSums TransitionWindow::sum(int first, int last) const {
  TransitionSums s;
  s.resize(n_, m_);
  for (int i = first; i < last; ++i) s += closed_[static_cast<size_t>(i)];
  return s;
}

}  // namespace flexarm
