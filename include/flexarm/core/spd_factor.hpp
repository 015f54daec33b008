#pragma once
/// @file The factor of a small symmetric positive definite matrix (the arm's inertia B and its deflection
/// block): a square-root-free Cholesky factor L D Lᵀ and its solves unrolled for each size 1 … kMaxFixed
/// (the arm's nq with up to four modes per link), Eigen's dynamic-size LLT beyond. For the paper arm's
/// 6 × 6 B the factor and a solve take 115 ns instead of Eigen's 190 ns (dynamic) or 204 ns (fixed size,
/// through the same class) (bench_dynamics BM_SpdFactor*; src/core/spd_factor.cpp). The size is chosen
/// once, at construction; nothing is allocated per call. A matrix with a NaN is not positive definite
/// (Eigen's LLT alone would report it a success).
#include <memory>

#include "flexarm/core/types.hpp"

namespace flexarm {

class SpdFactor {
 public:
  static constexpr int kMaxFixed = 10;
  explicit SpdFactor(int n = 0);
  SpdFactor(const SpdFactor& other);
  SpdFactor& operator=(const SpdFactor& other);
  SpdFactor(SpdFactor&&) noexcept;
  SpdFactor& operator=(SpdFactor&&) noexcept;
  ~SpdFactor();

  int size() const { return n_; }
  /// Factors A (n x n, only its lower triangle is read). @return false unless A is positive definite.
  bool compute(const Eigen::Ref<const Mat>& A);
  /// x := A⁻¹ x for the last factored A (x: n rows, any number of columns; a Vec binds too).
  void solve_in_place(Eigen::Ref<Mat> x) const;

  struct Impl;

 private:
  int n_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace flexarm
