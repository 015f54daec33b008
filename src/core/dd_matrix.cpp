// Double-double matrices: Ozaki's error-free splitting for the product, TwoSum for the sums
// (include/flexarm/core/dd_matrix.hpp says why and how accurate).
#include "flexarm/core/dd_matrix.hpp"

#include <cfloat>
#include <cmath>

#include <Eigen/Cholesky>

// TwoSum and the slices' fl(fl(m + sigma) - sigma) need IEEE double arithmetic as written: no
// reassociation and no wider intermediate precision (products are exact, so FMA contraction is harmless).
#if defined(__FAST_MATH__)
#error "core/dd_matrix.cpp must not be compiled with -ffast-math (it would undo the error-free transformations)"
#endif
#if defined(FLT_EVAL_METHOD) && FLT_EVAL_METHOD != 0
#error "core/dd_matrix.cpp needs double arithmetic evaluated in double (FLT_EVAL_METHOD 0, e.g. SSE2, not x87)"
#endif

namespace flexarm {

namespace {

/// hi + lo + t with TwoSum on hi (Knuth's, no branch: the loop vectorises), element by element.
template <class M>
void accumulate(M& hi, M& lo, const M& t) {
  double* h = hi.data();
  double* l = lo.data();
  const double* x = t.data();
  for (Eigen::Index i = 0, n = hi.size(); i < n; ++i) {
    const double s = h[i] + x[i], bb = s - h[i];
    l[i] += (h[i] - (s - bb)) + (x[i] - bb);
    h[i] = s;
  }
}

/// (hi, lo) renormalised so that lo is the rounding error of hi (FastTwoSum: |hi| >= |lo|).
template <class M>
void renormalise(M& hi, M& lo) {
  double* h = hi.data();
  double* l = lo.data();
  for (Eigen::Index i = 0, n = hi.size(); i < n; ++i) {
    const double s = h[i] + l[i];
    l[i] -= s - h[i];
    h[i] = s;
  }
}

/// beta = ceil((53 + log2 k) / 2): slices of 53 - beta bits whose products summed over k terms stay exact.
int split_bits(Eigen::Index k) {
  return static_cast<int>(std::ceil((53.0 + std::log2(static_cast<double>(std::max<Eigen::Index>(k, 1)))) / 2.0));
}

/// 2^(e + beta) with e the exponent of mu (mu < 2^e), 0 for a zero (or non-finite) mu.
double slice_shift(double mu, int beta) {
  if (!(mu > 0) || !std::isfinite(mu)) return 0.0;
  int e = 0;
  std::frexp(mu, &e);
  return std::ldexp(1.0, e + beta);
}

/// The leading slice of each row (by_rows) or column of M: the bits from 2^e down to 2^(e - (53 - beta)),
/// e the exponent of the row's (column's) largest entry, as fl(fl(m + sigma) - sigma) with
/// sigma = 2^(e + beta): exact, and at most 53 - beta significant bits on a common scale per row (column).
/// ((m + sigma) - sigma is not simplified to m: IEEE arithmetic, checked at the top of this file.)
template <class Mx>
Mx leading_slice(const Mx& M, int beta, bool by_rows) {
  Mx out(M.rows(), M.cols());
  if (by_rows) {
    for (Eigen::Index i = 0; i < M.rows(); ++i) {
      const double sigma = slice_shift(M.row(i).cwiseAbs().maxCoeff(), beta);
      for (Eigen::Index j = 0; j < M.cols(); ++j) out(i, j) = (M(i, j) + sigma) - sigma;
    }
  } else {
    for (Eigen::Index j = 0; j < M.cols(); ++j) {
      const double sigma = slice_shift(M.col(j).cwiseAbs().maxCoeff(), beta);
      for (Eigen::Index i = 0; i < M.rows(); ++i) out(i, j) = (M(i, j) + sigma) - sigma;
    }
  }
  return out;
}

}  // namespace

template <class M>
BasicDdMat<M> operator+(const BasicDdMat<M>& a, const BasicDdMat<M>& b) {
  BasicDdMat<M> s(a.hi, a.lo + b.lo);
  accumulate(s.hi, s.lo, b.hi);
  renormalise(s.hi, s.lo);
  return s;
}

template <class M>
BasicDdMat<M> operator-(const BasicDdMat<M>& a, const BasicDdMat<M>& b) {
  return a + BasicDdMat<M>(-b.hi, -b.lo);
}

template <class M>
BasicDdMat<M> exact_product(const M& A, const M& B) {
  const int beta = split_bits(A.cols());
  const M A1 = leading_slice(A, beta, true), B1 = leading_slice(B, beta, false);
  // A B = A1 B1 + A1 (B - B1) + (A - A1) B: the first exact, the other two are 2^-(53 - beta) of it, so
  // their rounding in double is 2^-(106 - beta) of A B's terms.
  BasicDdMat<M> P(M(A1 * B1), M::Zero(A.rows(), B.cols()));
  const M B2 = B - B1;
  M t = A1 * B2;
  accumulate(P.hi, P.lo, t);
  const M A2 = A - A1;
  t.noalias() = A2 * B;
  accumulate(P.hi, P.lo, t);
  renormalise(P.hi, P.lo);
  return P;
}

template <class M>
BasicDdMat<M> exact_product(const M& A, const BasicDdMat<M>& B) {
  BasicDdMat<M> P = exact_product(A, B.hi);
  if (!B.lo.isZero(0.0)) P.lo.noalias() += A * B.lo;
  return P;
}

template <class M>
BasicDdMat<M> exact_product(const BasicDdMat<M>& A, const BasicDdMat<M>& B) {
  BasicDdMat<M> P = exact_product(A.hi, B.hi);
  if (!B.lo.isZero(0.0)) P.lo.noalias() += A.hi * B.lo;
  if (!A.lo.isZero(0.0)) P.lo.noalias() += A.lo * B.hi;
  return P;
}

template <class M>
BasicDdMat<M> solve_symmetric(const BasicDdMat<M>& W, const BasicDdMat<M>& F) {
  const Eigen::LDLT<M> f(W.hi);
  const M V1 = f.solve(F.hi);
  BasicDdMat<M> WV = exact_product(W.hi, V1);
  if (!W.lo.isZero(0.0)) WV.lo.noalias() += W.lo * V1;
  const BasicDdMat<M> r = F - WV;
  return {V1, M(f.solve(r.value()))};
}

#define FLEXARM_DD_MATRIX_INSTANTIATE(M)                                                     \
  template BasicDdMat<M> operator+(const BasicDdMat<M>&, const BasicDdMat<M>&);              \
  template BasicDdMat<M> operator-(const BasicDdMat<M>&, const BasicDdMat<M>&);              \
  template BasicDdMat<M> exact_product(const M&, const M&);                                  \
  template BasicDdMat<M> exact_product(const M&, const BasicDdMat<M>&);                      \
  template BasicDdMat<M> exact_product(const BasicDdMat<M>&, const BasicDdMat<M>&);          \
  template BasicDdMat<M> solve_symmetric(const BasicDdMat<M>&, const BasicDdMat<M>&);
FLEXARM_DD_MATRIX_INSTANTIATE(Mat)
FLEXARM_DD_MATRIX_INSTANTIATE(SmallDdStorage)

}  // namespace flexarm
