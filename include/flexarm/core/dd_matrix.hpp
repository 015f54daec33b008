#pragma once
/// @file A matrix carried as the unevaluated sum hi + lo of two double matrices ("double-double"), and
/// the products, sums and solves that keep about 2^-66 of relative accuracy on it: what the certified
/// Riccati residual needs (it cancels terms of size ||A|| ||X|| down to eps of them, so it must be
/// evaluated well beyond double) at the speed of double products.
///
/// The product uses the error-free splitting of Ozaki, Ogita, Oishi and Rump (Numer. Algorithms 59, 2012)
/// for its leading part only: each row of A and each column of B keeps a leading slice of at most
/// 53 - beta bits aligned to its largest entry, beta = ceil((53 + log2 k) / 2) for an inner dimension k,
/// so that the product of the two slices is exact in double whatever the order of its sums (Eigen's
/// kernel, FMA or not). A B = A1 B1 + A1 (B - B1) + (A - A1) B: the last two terms are 2^-(53 - beta) of
/// the first, so computing them in double costs 2^-(106 - beta) k of the terms (2^-73 for k = 12, 2^-67
/// for k = 200, relative to each row's and column's largest entries), for three double products instead
/// of the full scheme's six or more. The three are summed with error-free transformations (TwoSum).
/// Measured against __float128 in tests/unit/dd_matrix_test.cpp.
#include "flexarm/core/types.hpp"

namespace flexarm {

struct DdMat {
  Mat hi, lo;  ///< the value is hi + lo; lo is about eps |hi| after normalisation
  DdMat() = default;
  explicit DdMat(Mat h) : hi(std::move(h)), lo(Mat::Zero(hi.rows(), hi.cols())) {}
  DdMat(Mat h, Mat l) : hi(std::move(h)), lo(std::move(l)) {}
  Eigen::Index rows() const { return hi.rows(); }
  Eigen::Index cols() const { return hi.cols(); }
  /// hi + lo rounded to double.
  Mat value() const { return hi + lo; }
  DdMat transpose() const { return {hi.transpose(), lo.transpose()}; }
};

/// a + b and a - b, hi and lo renormalised (TwoSum on the his, the los added).
DdMat operator+(const DdMat& a, const DdMat& b);
DdMat operator-(const DdMat& a, const DdMat& b);

/// A B (A: r x k, B: k x c) to about 2^-66 |A| |B| (the file comment says how).
DdMat exact_product(const Mat& A, const Mat& B);
/// A (Bhi + Blo) and (Ahi + Alo) (Bhi + Blo): the his' product exact, the cross terms in double (they are
/// eps of the product, so their rounding is eps^2 of it); lo lo is dropped.
DdMat exact_product(const Mat& A, const DdMat& B);
DdMat exact_product(const DdMat& A, const DdMat& B);

/// V = W^-1 F for a symmetric nonsingular W (both double-double): a solve with the LDLT of W.hi and one
/// refinement step on F - W V1 evaluated with exact_product, so that W V - F is about 2^-66 ||W|| ||V||
/// (a double solve's is eps ||W|| ||V||).
DdMat solve_symmetric(const DdMat& W, const DdMat& F);

}  // namespace flexarm
