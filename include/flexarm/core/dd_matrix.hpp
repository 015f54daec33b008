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

/// A double-double matrix over the storage M: Mat, or a fixed-capacity matrix (SmallDdStorage) for small
/// problems, where the heap allocations of some sixty temporaries would cost more than the arithmetic.
template <class M>
struct BasicDdMat {
  M hi, lo;  ///< the value is hi + lo; lo is about eps |hi| after normalisation
  BasicDdMat() = default;
  explicit BasicDdMat(M h) : hi(std::move(h)), lo(M::Zero(hi.rows(), hi.cols())) {}
  BasicDdMat(M h, M l) : hi(std::move(h)), lo(std::move(l)) {}
  Eigen::Index rows() const { return hi.rows(); }
  Eigen::Index cols() const { return hi.cols(); }
  /// hi + lo rounded to double.
  M value() const { return hi + lo; }
  BasicDdMat transpose() const { return {hi.transpose(), lo.transpose()}; }
};

/// Up to 16 x 16 without the heap (the arm's LQR and learning problems). Measured, the certified residual
/// of CAREX 4.2 (bench machine, loaded): n = 4 1.7 µs instead of 3.5 µs on Mat, n = 12 7.7 µs instead of
/// 11.8 µs (x87 long double, what it replaces: 0.9 µs and 20 µs).
using SmallDdStorage = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, 16, 16>;
using DdMat = BasicDdMat<Mat>;
using SmallDdMat = BasicDdMat<SmallDdStorage>;

/// a + b and a - b, hi and lo renormalised (TwoSum on the his, the los added).
template <class M>
BasicDdMat<M> operator+(const BasicDdMat<M>& a, const BasicDdMat<M>& b);
template <class M>
BasicDdMat<M> operator-(const BasicDdMat<M>& a, const BasicDdMat<M>& b);

/// A B (A: r x k, B: k x c) to about 2^-66 |A| |B| (the file comment says how).
template <class M>
BasicDdMat<M> exact_product(const M& A, const M& B);
/// A (Bhi + Blo) and (Ahi + Alo) (Bhi + Blo): the his' product exact, the cross terms in double (they are
/// eps of the product, so their rounding is eps^2 of it); lo lo is dropped.
template <class M>
BasicDdMat<M> exact_product(const M& A, const BasicDdMat<M>& B);
template <class M>
BasicDdMat<M> exact_product(const BasicDdMat<M>& A, const BasicDdMat<M>& B);

/// V = W^-1 F for a symmetric nonsingular W (both double-double): a solve with the LDLT of W.hi and one
/// refinement step on F - W V1 evaluated with exact_product, so that W V - F is about 2^-66 ||W|| ||V||
/// (a double solve's is eps ||W|| ||V||).
template <class M>
BasicDdMat<M> solve_symmetric(const BasicDdMat<M>& W, const BasicDdMat<M>& F);

// Instantiated for Mat and SmallDdStorage in src/core/dd_matrix.cpp.
#define FLEXARM_DD_MATRIX_DECLARE(M)                                                               \
  extern template BasicDdMat<M> operator+(const BasicDdMat<M>&, const BasicDdMat<M>&);             \
  extern template BasicDdMat<M> operator-(const BasicDdMat<M>&, const BasicDdMat<M>&);             \
  extern template BasicDdMat<M> exact_product(const M&, const M&);                                 \
  extern template BasicDdMat<M> exact_product(const M&, const BasicDdMat<M>&);                     \
  extern template BasicDdMat<M> exact_product(const BasicDdMat<M>&, const BasicDdMat<M>&);         \
  extern template BasicDdMat<M> solve_symmetric(const BasicDdMat<M>&, const BasicDdMat<M>&);
FLEXARM_DD_MATRIX_DECLARE(Mat)
FLEXARM_DD_MATRIX_DECLARE(SmallDdStorage)
#undef FLEXARM_DD_MATRIX_DECLARE

}  // namespace flexarm
