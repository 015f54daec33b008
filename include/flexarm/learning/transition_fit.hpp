#pragma once
/// @file Least-squares (or instrumental-variable) identification of a sampled linear model
///   x_{k+1} = Ad x_k + Bd u_k + c  (+ e_k)
/// from transitions, accumulated as normal equations so that a sliding window costs O(1) per sample
/// and a fit O((n + m + 1)^3): the regressor is z = [x; u; 1], the instrument zeta (z itself for least
/// squares), and the fit solves (sum zeta z^T) Theta^T = sum zeta x_{k+1}^T with unit-diagonal column
/// scaling; an ill-conditioned window is refused with its condition number.
#include <deque>
#include <string>

#include "flexarm/core/types.hpp"

namespace flexarm {

/// Sums of one stretch of transitions.
struct TransitionSums {
  Mat ZZ;  ///< sum zeta z^T, p x p (p = n + m + 1)
  Mat ZY;  ///< sum zeta x_{k+1}^T, p x n
  long count{0};
  void resize(int n, int m);
  void add(const Eigen::Ref<const Vec>& z, const Eigen::Ref<const Vec>& zeta, const Eigen::Ref<const Vec>& x_next);
  TransitionSums& operator+=(const TransitionSums& o);
};

struct TransitionFit {
  bool ok{false};
  std::string reason;
  Mat Ad, Bd;
  Vec c;
  double condition{0.0};  ///< the regression's: sqrt of the scaled normal matrix's (1-norm estimate)
  long samples{0};
};
/// @param max_condition refusal threshold on the regression's (not the normal matrix's) condition.
TransitionFit fit_transitions(const TransitionSums& s, int n, int m, double max_condition = 1e7);

/// A sliding window of blocks of transitions: add() samples, close_block() at each update time; the
/// window holds the last `blocks` closed blocks.
class TransitionWindow {
 public:
  TransitionWindow(int n, int m, int blocks);
  void add(const Eigen::Ref<const Vec>& z, const Eigen::Ref<const Vec>& zeta, const Eigen::Ref<const Vec>& x_next) {
    open_.add(z, zeta, x_next);
  }
  void close_block();
  bool full() const { return static_cast<int>(closed_.size()) == blocks_; }
  void clear();
  /// Sum over the closed blocks [first, last).
  TransitionSums sum(int first, int last) const;
  int blocks() const { return static_cast<int>(closed_.size()); }

 private:
  int n_, m_, blocks_;
  TransitionSums open_;
  std::deque<TransitionSums> closed_;
};

}  // namespace flexarm
